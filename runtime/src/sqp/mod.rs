//! Sequential quadratic programming for [`Nlp`](crate::nlp::Nlp)s, with QP
//! subproblems solved by Clarabel.

mod bfgs;
mod convexify;
mod filter;
mod layout;
mod point;
mod qp;
mod restoration;
mod solver;

pub use solver::solve;

/// How an SQP solve ended. A solve never panics on a bad problem: it returns
/// one of these, with a message in [`SqpResult::message`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SqpStatus {
    /// KKT residual below the tolerance.
    Solved,
    /// No step reduces the linearised constraint violation: the iterate is
    /// a stationary point of the violation (the problem is most likely
    /// infeasible from here).
    Infeasible,
    /// The iteration limit was reached.
    MaxIterations,
    /// NaN/∞ in the model, a failed QP, no step the filter accepts at a
    /// feasible point, or a restoration step that fails (or stalls just
    /// above the feasibility tolerance).
    NumericalError,
}

/// Where the QP Hessian comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HessianStrategy {
    /// The problem's exact element Hessians ([`Nlp::lagrangian_hessians`](crate::nlp::Nlp::lagrangian_hessians)),
    /// near feasibility convexified on the active rows' null space
    /// (`convexify.rs`), else eigenvalues mirrored to be ≥ `min_curvature`;
    /// falls back to BFGS if the problem has none.
    #[default]
    Exact,
    /// Damped BFGS per element.
    Bfgs,
}

/// Settings of [`solve`].
#[derive(Clone, Debug, PartialEq)]
pub struct SqpSettings {
    /// Stop when stationarity and complementarity (∞-norm) are below this …
    pub tolerance: f64,
    /// … and the largest constraint violation is below this.
    pub feasibility_tolerance: f64,
    /// Iteration limit.
    pub max_iterations: usize,
    /// Hessian of the QPs.
    pub hessian: HessianStrategy,
    /// Smallest eigenvalue of an exact Hessian block after mirroring.
    /// Mirroring acts only far from feasibility (see `local_violation`),
    /// where a floor keeps the steps moderate; the default takes the fewest
    /// iterations over the starts of `bench/multistart.sh`, without failures
    /// (bench/README.md, "Settings of the SQP and its QPs").
    pub min_curvature: f64,
    /// At or below this constraint violation (∞-norm) the exact Hessian is
    /// convexified on the null space of the expected active rows (the Newton
    /// step is kept, damped by δI where the curvature there is negative; see
    /// `convexify.rs`) rather than mirrored block by block. Far from
    /// feasibility the convexified Newton steps are huge and the filter cuts
    /// them; the default is chosen like `min_curvature` (bench/README.md).
    pub local_violation: f64,
    /// Initial BFGS blocks (and the first QP's Hessian) are this times the identity.
    pub initial_hessian: f64,
    /// Added to the diagonal of the QP Hessian (keeps variables outside all
    /// elements bounded).
    pub regularization: f64,
    /// ℓ₁ penalty ν of the elastic QP used when the linearised constraints
    /// are inconsistent … (ν bounds the multipliers, and so the next exact
    /// Hessian: a large ν lets both grow, bench/README.md.)
    pub elastic_penalty: f64,
    /// … or when a QP multiplier exceeds this.
    pub max_multiplier: f64,
    /// Smallest step length of the line search before giving up.
    pub min_step: f64,
}

impl Default for SqpSettings {
    fn default() -> Self {
        SqpSettings {
            tolerance: 1e-6,
            feasibility_tolerance: 1e-9,
            max_iterations: 3000,
            hessian: HessianStrategy::Exact,
            min_curvature: 1e-3,
            local_violation: 0.1,
            initial_hessian: 1.0,
            regularization: 1e-8,
            elastic_penalty: 100.0,
            max_multiplier: 1e4,
            min_step: 1e-10,
        }
    }
}

/// One line of the iteration log.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct IterationLog {
    /// Iteration number (0-based).
    pub iteration: usize,
    /// φ at the iterate.
    pub objective: f64,
    /// KKT residual at the iterate.
    pub kkt_residual: f64,
    /// Largest constraint violation at the iterate.
    pub constraint_violation: f64,
    /// ‖d‖∞ of the QP step.
    pub step: f64,
    /// Accepted step length (0 on the final line).
    pub alpha: f64,
    /// Interior-point iterations of the QP.
    pub qp_iterations: u32,
    /// δ added to the diagonal of the QP Hessian by the convexification
    /// (0: none, or mirrored blocks).
    pub delta: f64,
    /// Whether the step was a feasibility-restoration step (the filter
    /// accepted none of the QP step); `step` and `qp_iterations` are then its own.
    pub restoration: bool,
}

/// The outcome of [`solve`].
#[derive(Clone, Debug, PartialEq)]
pub struct SqpResult {
    /// How it ended.
    pub status: SqpStatus,
    /// The last iterate.
    pub x: Vec<f64>,
    /// φ there.
    pub objective: f64,
    /// Multipliers of `(g, h)` from the last QP.
    pub multipliers: Vec<f64>,
    /// Iterations taken.
    pub iterations: usize,
    /// KKT residual at `x`.
    pub kkt_residual: f64,
    /// Largest constraint violation at `x`.
    pub constraint_violation: f64,
    /// Why it stopped, when not solved.
    pub message: String,
}
