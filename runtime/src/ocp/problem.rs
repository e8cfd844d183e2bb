//! The nominal time-optimal OCP (7), as the solver sees it.
//!
//! `min T` over `s(·), v(·), T` subject to `ṡ = f(s, 0) + G v`, `s(0) = s₀`,
//! `s(T) = s_T`, bounds on θ, u, v and T, and the model's smooth constraint
//! pieces `c(s) ≤ 0`.

use super::check::{self, SpecError};

/// Where the path constraints — the model's pieces `c(s) ≤ 0` and the
/// bounds of θ, θ̇, u — are imposed. The bounds always hold at the nodes,
/// where the states are variables.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum PathConstraints {
    /// At the shooting nodes only (the solution may leave them between the
    /// nodes, which the between-node check reports).
    #[default]
    Nodes,
    /// At the nodes and after every integrator step inside each interval:
    /// the pieces and every finite bound of θ, θ̇ and u.
    Steps,
    /// The pieces not imposed (the bounds at the nodes only).
    Off,
}

/// A closed interval `[lo, hi]`.
pub type Bound = (f64, f64);

/// A fully resolved nominal OCP for a model with `NQ` coordinates — or,
/// for explicit dynamics, with states x and `NQ` inputs: then `theta`
/// bounds x and `theta_dot` is empty ([`state_parts`](crate::state_parts)).
///
/// Built and checked by [`OcpSpec::builder`] (or from a scenario file by
/// [`Scenario::resolve`](crate::scenario::Scenario::resolve));
/// [`solve_nominal`](super::solve_nominal) checks it again
/// ([`OcpSpec::validate`]), so a spec written field by field is checked too.
#[derive(Clone, Debug, PartialEq)]
pub struct OcpSpec {
    /// Initial state s₀ = (θ, θ̇, u) (NS entries); `None` leaves a component
    /// free within its bounds.
    pub initial: Vec<Option<f64>>,
    /// Final state s_T (NS entries; `None`: free).
    pub target: Vec<Option<f64>>,
    /// Bounds of each θᵢ (NQ).
    pub theta: Vec<Bound>,
    /// Bounds of each θ̇ᵢ (NQ; `(-inf, inf)` for none).
    pub theta_dot: Vec<Bound>,
    /// Bounds of each uᵢ (NQ).
    pub u: Vec<Bound>,
    /// Bounds of each vᵢ = u̇ᵢ (NQ).
    pub v: Vec<Bound>,
    /// Bounds of the final time T (s).
    pub time: Bound,
    /// Number N of control intervals (v is constant on each).
    pub intervals: usize,
    /// RK4 steps per interval.
    pub steps_per_interval: usize,
    /// Where `c(s) ≤ 0` is imposed.
    pub path_constraints: PathConstraints,
    /// Initial guess of T (s).
    pub initial_time: f64,
    /// Constant tightenings of the path constraints (`None`: none).
    pub backoffs: Option<Backoffs>,
}

/// Constant tightenings of the path constraints, per sample — the nodes
/// and the end of every RK4 step, `intervals · steps_per_interval + 1` in all:
/// what a tube around the nominal trajectory needs (the zero-order robust
/// scheme, [`crate::tube::zero_order`]). Where path constraints are imposed
/// (as [`PathConstraints`] says), at sample j a piece becomes
/// `c(s) + pieces[j] ≤ 0` and a bound `[lo, hi]` of sᵢ becomes
/// `[lo + states[j][i], hi − states[j][i]]`; the bounds of v on interval k
/// narrow by `inputs[k]` on each side.
#[derive(Clone, Debug, PartialEq)]
pub struct Backoffs {
    /// Per sample, per constraint piece (the piece's units).
    pub pieces: Vec<Vec<f64>>,
    /// Per sample, per state component.
    pub states: Vec<Vec<f64>>,
    /// Per interval, per input.
    pub inputs: Vec<Vec<f64>>,
}

impl OcpSpec {
    /// The default bounds of the final time T (s).
    pub const DEFAULT_TIME: Bound = (0.05, 10.0);
    /// The paper's number N of intervals.
    pub const DEFAULT_INTERVALS: usize = 10;
    /// The paper's RK4 steps per interval.
    pub const DEFAULT_STEPS_PER_INTERVAL: usize = 10;

    /// The default guess of T: 1 s, clamped into the bounds `time`.
    pub fn default_initial_time((lo, hi): Bound) -> f64 {
        1.0_f64.max(lo).min(hi)
    }

    /// The bounds of each state component, in the order of s = (θ, θ̇, u).
    pub fn state_bounds(&self) -> Vec<Bound> {
        (self.theta.iter())
            .chain(&self.theta_dot)
            .chain(&self.u)
            .copied()
            .collect()
    }
}

/// A starting point of the solver for an [`OcpSpec`]: node states s₀…s_N,
/// controls v₀…v_{N−1} and T — for instance an earlier solution, to warm
/// start a solve.
#[derive(Clone, Debug, PartialEq)]
pub struct Guess {
    s: Vec<Vec<f64>>,
    v: Vec<Vec<f64>>,
    time: f64,
}

impl Guess {
    /// A guess for `spec` with `ns` states and `nq` controls per node;
    /// checks every length and value ([`Guess::fits`]).
    pub fn new(
        spec: &OcpSpec,
        ns: usize,
        nq: usize,
        s: Vec<Vec<f64>>,
        v: Vec<Vec<f64>>,
        time: f64,
    ) -> Result<Guess, SpecError> {
        let guess = Guess { s, v, time };
        guess.fits(spec, ns, nq)?;
        Ok(guess)
    }

    /// A guess whose fit is checked by the caller (with its own field
    /// names) before it is used.
    pub(crate) fn unchecked(s: Vec<Vec<f64>>, v: Vec<Vec<f64>>, time: f64) -> Guess {
        Guess { s, v, time }
    }

    /// `Ok` if the guess fits `spec` with `ns` states and `nq` controls per
    /// node: N + 1 finite states (`nodes.s`, as in `nominal.json`), N finite
    /// controls (`nodes.v`), T within its bounds; else the first problem.
    pub fn fits(&self, spec: &OcpSpec, ns: usize, nq: usize) -> Result<(), SpecError> {
        let mut found = Vec::new();
        let (nodes, intervals) = (spec.intervals + 1, spec.intervals);
        let states = ("rows (one per node)", "entries (one per state component)");
        let controls = ("rows (one per interval)", "entries (one per control)");
        check::rows(&mut found, "nodes.s", &self.s, (nodes, ns), states);
        check::rows(&mut found, "nodes.v", &self.v, (intervals, nq), controls);
        check::within(&mut found, "T".into(), (self.time, None), "time", spec.time);
        SpecError::first(found)
    }

    /// Node states s₀…s_N.
    pub fn s(&self) -> &[Vec<f64>] {
        &self.s
    }

    /// Controls v₀…v_{N−1}.
    pub fn v(&self) -> &[Vec<f64>] {
        &self.v
    }

    /// The final time T (s).
    pub fn time(&self) -> f64 {
        self.time
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> OcpSpec {
        OcpSpec {
            initial: vec![Some(0.0); 3],
            target: vec![Some(1.0); 3],
            theta: vec![(-1.0, 2.0)],
            theta_dot: vec![(f64::NEG_INFINITY, f64::INFINITY)],
            u: vec![(-1.0, 1.0)],
            v: vec![(-1.0, 1.0)],
            time: (0.1, 10.0),
            intervals: 2,
            steps_per_interval: 1,
            path_constraints: PathConstraints::Off,
            initial_time: 1.0,
            backoffs: None,
        }
    }

    #[test]
    fn a_guess_is_checked_against_its_problem() {
        let s = vec![vec![0.0; 3]; 3];
        let v = vec![vec![0.0; 1]; 2];
        assert!(Guess::new(&spec(), 3, 1, s.clone(), v.clone(), 1.0).is_ok());
        let err = Guess::new(&spec(), 3, 1, s[..2].to_vec(), v.clone(), 1.0).unwrap_err();
        assert_eq!(
            err.to_string(),
            "nodes.s: needs 3 rows (one per node), got 2"
        );
        let mut wide = v.clone();
        wide[1].push(0.0);
        let err = Guess::new(&spec(), 3, 1, s.clone(), wide, 1.0).unwrap_err();
        assert_eq!(
            err.to_string(),
            "nodes.v[1]: needs 1 entry (one per control), got 2"
        );
        let mut nan = s.clone();
        nan[2][1] = f64::NAN;
        let err = Guess::new(&spec(), 3, 1, nan, v.clone(), 1.0).unwrap_err();
        assert_eq!(
            err.to_string(),
            "nodes.s[2][1]: must be a finite number, got NaN"
        );
        let err = Guess::new(&spec(), 3, 1, s, v, 20.0).unwrap_err();
        assert_eq!(err.to_string(), "T: 20 is outside time = [0.1, 10]");
    }
}
