//! The interface between generated model code and the solvers.

use vitrum_scalar::Scalar;

/// A name in a model's tables: borrowed from a compiled model's statics,
/// owned by a model read at run time (`Interpreted`, with the feature
/// `interpreter`).
pub type Name = std::borrow::Cow<'static, str>;

/// A model's parameters, addressable by name (so that scenarios can
/// override masses or lengths without recompiling).
pub trait Parameters: Clone + core::fmt::Debug {
    /// Parameter names, in spec order.
    fn names(&self) -> &[Name];
    /// The value of parameter `index`.
    fn get(&self, index: usize) -> f64;
    /// Sets parameter `index`.
    fn set(&mut self, index: usize, value: f64);

    /// The value of the parameter called `name`.
    fn by_name(&self, name: &str) -> Option<f64> {
        self.names()
            .iter()
            .position(|n| n == name)
            .map(|i| self.get(i))
    }

    /// Sets the parameter called `name`; `false` if there is none.
    fn set_by_name(&mut self, name: &str, value: f64) -> bool {
        match self.names().iter().position(|n| n == name) {
            Some(i) => {
                self.set(i, value);
                true
            }
            None => false,
        }
    }
}

/// A compiled model: `ṡ = f(s, w) + G v` with state `s = (θ, θ̇, u)`,
/// disturbance w, control `v = u̇` and `G = [0; 0; I]` — or, for explicit
/// dynamics ([`Model::mechanical`] false), `s = (x, u)` and `G = [0; I]`.
///
/// Every function writes into a caller-provided slice (a compiled model
/// does not allocate) and panics if a slice has the wrong length (a
/// programming error). The sizes and names are methods, not constants, so
/// that a model read at run time has them too. Matrices are
/// row-major. `z = (s, w)` is the variable of the Hessians. A model is
/// shared between threads (the bounder's rows, Monte Carlo runs), hence
/// `Sync`.
pub trait Model: Sync {
    /// The parameter struct generated from the spec.
    type Params: Parameters;
    /// The model's name in the spec.
    fn name(&self) -> &str;
    /// Number of inputs u and controls v = u̇: the coordinates n (θ ∈ Rⁿ)
    /// of a mechanism.
    fn nq(&self) -> usize;
    /// State dimension: `3n` (θ, θ̇, u), or `nx + nq` (x, u).
    fn ns(&self) -> usize;
    /// Disturbance dimension.
    fn nw(&self) -> usize;
    /// Whether the dynamics are derived from bodies: `s = (θ, θ̇, u)` with a
    /// mass matrix, bias, energies and points. `false` for explicit
    /// dynamics (`ẋ = f(x, u, w)` written in the spec): `s = (x, u)`, where
    /// an OCP's and a scenario's `theta` is x and `theta_dot` is empty, and
    /// Γ, h and the energies are zero ([`state_parts`]).
    fn mechanical(&self) -> bool;
    /// Rows of f with a nonzero Hessian (the acceleration rows).
    fn hessian_rows(&self) -> &[usize];
    /// Names of the smooth constraint pieces, in output order.
    fn piece_names(&self) -> &[Name];
    /// Names of the constraints as written (abs form), in output order.
    fn measure_names(&self) -> &[Name];
    /// For each constraint piece, the index of its constraint in
    /// [`Model::measure_names`] (a constraint's pieces are adjacent).
    fn piece_measures(&self) -> &[usize];
    /// For each constraint piece, an earlier piece whose negation it is up
    /// to a constant (an abs-sum's pieces of complementary signs), if any:
    /// both have the same linearisation remainder, negated.
    fn piece_negations(&self) -> &[Option<usize>];
    /// Names of the payloads.
    fn payload_names(&self) -> &[Name];
    /// Points of [`Model::points`].
    fn n_points(&self) -> usize;
    /// Every generated function's name and output length, in the order of
    /// the functions below.
    fn function_outputs(&self) -> &[(Name, usize)];

    /// The parameters in use.
    fn params(&self) -> &Self::Params;
    /// The parameters, to change them.
    fn params_mut(&mut self) -> &mut Self::Params;

    /// `f(s, w)` (ns): `(θ̇ + w, Γ⁻¹(h + u), 0)`.
    fn dynamics<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]);
    /// `∂f/∂s` (ns × ns).
    fn jac_s<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]);
    /// `∂f/∂w` (ns × nw).
    fn jac_w<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]);
    /// `∇²_z fᵢ` for `i` in [`Model::hessian_rows`] (blocks of (ns+nw)²).
    fn hessians<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]);
    /// Mass matrix Γ(θ) (nq × nq).
    fn mass_matrix<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]);
    /// Bias h(θ, θ̇) (nq): `Γ θ̈ = h + u`.
    fn bias<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]);
    /// `[Ek, Ep]`.
    fn energy<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]);
    /// World positions (3 × [`Model::n_points`]): every body's centre of gravity in
    /// declaration order, then every box payload's eight corners.
    fn points<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]);
    /// Smooth constraint pieces `c(s, w) ≤ 0`.
    fn constraints<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]);
    /// `∂c/∂s` (pieces × ns).
    fn constraint_jac<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]);
    /// `∇²_z c` for each piece (blocks of (ns+nw)²).
    fn constraint_hessians<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]);
    /// The constraints' quantities as written (e.g. σx with its `abs`).
    fn measures<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]);
    /// The bound of each measure (in [`Model::measure_names`] order).
    fn measure_bounds<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]);
    /// Per payload `[F, M]` (6): world frame, M about the clamp point.
    fn loads<S: Scalar>(&self, s: &[S], w: &[S], out: &mut [S]);
    /// Per payload, the integrands of `[F, M]` at body point r (6).
    fn load_integrands<S: Scalar>(&self, s: &[S], w: &[S], r: &[S], out: &mut [S]);

    /// The function called `name` (one of [`Model::function_outputs`]) at `(s, w)`
    /// into `out`; `r` is the payload point of `load_integrands` (ignored by
    /// the others). `false` if there is no such function.
    fn call<S: Scalar>(&self, name: &str, s: &[S], w: &[S], r: &[S], out: &mut [S]) -> bool;
}

/// Where the parts (θ, θ̇, u) of `model`'s state lie in s: `nq` entries
/// each for a mechanism; for explicit dynamics x (the first `ns − nq`), no
/// velocities, u.
pub fn state_parts<M: Model>(model: &M) -> [core::ops::Range<usize>; 3] {
    let (ns, nq) = (model.ns(), model.nq());
    let velocities = if model.mechanical() { nq } else { 0 };
    let u = ns - nq;
    [0..u - velocities, u - velocities..u, u..ns]
}

/// `x` as a fixed-size array (generated code uses this to check lengths once).
#[track_caller]
#[inline(always)]
pub fn array<S, const N: usize>(x: &[S]) -> &[S; N] {
    match x.try_into() {
        Ok(a) => a,
        Err(_) => panic!("expected a slice of length {N}, got {}", x.len()),
    }
}

/// `x` as a mutable fixed-size array.
#[track_caller]
#[inline(always)]
pub fn array_mut<S, const N: usize>(x: &mut [S]) -> &mut [S; N] {
    let len = x.len();
    match x.try_into() {
        Ok(a) => a,
        Err(_) => panic!("expected a slice of length {N}, got {len}"),
    }
}
