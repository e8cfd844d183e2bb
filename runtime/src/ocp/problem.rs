//! The nominal time-optimal OCP (7), as the solver sees it.
//!
//! `min T` over `s(·), v(·), T` subject to `ṡ = f(s, 0) + G v`, `s(0) = s₀`,
//! `s(T) = s_T`, bounds on θ, u, v and T, and the model's smooth constraint
//! pieces `c(s) ≤ 0`.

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
    /// At the nodes and after every integrator step inside each piece: the
    /// pieces and every finite bound of θ, θ̇ and u.
    Steps,
    /// The pieces not imposed (the bounds at the nodes only).
    Off,
}

/// A closed interval `[lo, hi]`.
pub type Bound = (f64, f64);

/// A fully resolved nominal OCP for a model with `NQ` coordinates.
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
    /// Number N of piecewise-constant control pieces.
    pub pieces: usize,
    /// RK4 steps per piece.
    pub steps_per_piece: usize,
    /// Where `c(s) ≤ 0` is imposed.
    pub path_constraints: PathConstraints,
    /// Initial guess of T (s).
    pub initial_time: f64,
    /// Constant tightenings of the path constraints (`None`: none).
    pub backoffs: Option<Backoffs>,
}

/// Constant tightenings of the path constraints, per sample — the nodes
/// and the end of every RK4 step, `pieces · steps_per_piece + 1` in all:
/// what a tube around the nominal trajectory needs (the zero-order robust
/// scheme, [`crate::tube::zero_order`]). Where path constraints are imposed
/// (as [`PathConstraints`] says), at sample j a piece becomes
/// `c(s) + pieces[j] ≤ 0` and a bound `[lo, hi]` of sᵢ becomes
/// `[lo + states[j][i], hi − states[j][i]]`; the bounds of v on piece k
/// narrow by `inputs[k]` on each side.
#[derive(Clone, Debug, PartialEq)]
pub struct Backoffs {
    /// Per sample, per constraint piece (the piece's units).
    pub pieces: Vec<Vec<f64>>,
    /// Per sample, per state component.
    pub states: Vec<Vec<f64>>,
    /// Per piece, per input.
    pub inputs: Vec<Vec<f64>>,
}

impl OcpSpec {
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

/// Why a [`Guess`] does not fit its problem.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GuessError {
    /// A list has the wrong length (`field` names it, as in `nominal.json`).
    #[error("{field} has {got} entries, the problem needs {expected}")]
    Length {
        /// `nodes.s`, `nodes.s[k]`, `nodes.v` or `nodes.v[k]`.
        field: String,
        /// Entries given.
        got: usize,
        /// Entries needed.
        expected: usize,
    },
    /// A value is NaN or infinite.
    #[error("{field} is not finite")]
    NotFinite {
        /// Where.
        field: String,
    },
    /// T is outside its bounds.
    #[error("T = {time} is outside its bounds [{lo}, {hi}]")]
    Time {
        /// The guess.
        time: f64,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
}

impl Guess {
    /// A guess for `spec` with `ns` states and `nq` controls per node;
    /// checks every length and value.
    pub fn new(
        spec: &OcpSpec,
        ns: usize,
        nq: usize,
        s: Vec<Vec<f64>>,
        v: Vec<Vec<f64>>,
        time: f64,
    ) -> Result<Guess, GuessError> {
        check_rows("nodes.s", &s, spec.pieces + 1, ns)?;
        check_rows("nodes.v", &v, spec.pieces, nq)?;
        let (lo, hi) = spec.time;
        if !time.is_finite() {
            return Err(GuessError::NotFinite { field: "T".into() });
        }
        if !(lo..=hi).contains(&time) {
            return Err(GuessError::Time { time, lo, hi });
        }
        Ok(Guess { s, v, time })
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

fn check_rows(field: &str, rows: &[Vec<f64>], n: usize, width: usize) -> Result<(), GuessError> {
    let length = |field: String, got, expected| GuessError::Length {
        field,
        got,
        expected,
    };
    if rows.len() != n {
        return Err(length(field.into(), rows.len(), n));
    }
    for (k, row) in rows.iter().enumerate() {
        if row.len() != width {
            return Err(length(format!("{field}[{k}]"), row.len(), width));
        }
        if let Some(i) = row.iter().position(|x| !x.is_finite()) {
            return Err(GuessError::NotFinite {
                field: format!("{field}[{k}][{i}]"),
            });
        }
    }
    Ok(())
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
            pieces: 2,
            steps_per_piece: 1,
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
            "nodes.s has 2 entries, the problem needs 3"
        );
        let mut wide = v.clone();
        wide[1].push(0.0);
        let err = Guess::new(&spec(), 3, 1, s.clone(), wide, 1.0).unwrap_err();
        assert_eq!(
            err.to_string(),
            "nodes.v[1] has 2 entries, the problem needs 1"
        );
        let mut nan = s.clone();
        nan[2][1] = f64::NAN;
        let err = Guess::new(&spec(), 3, 1, nan, v.clone(), 1.0).unwrap_err();
        assert_eq!(err.to_string(), "nodes.s[2][1] is not finite");
        let err = Guess::new(&spec(), 3, 1, s, v, 20.0).unwrap_err();
        assert_eq!(err.to_string(), "T = 20 is outside its bounds [0.1, 10]");
    }
}
