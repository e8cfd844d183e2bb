//! The nonlinearity bounder: an ellipsoid `E(0, Ω_n)` that contains the
//! linearisation remainder of the dynamics over a tube point, and scalars
//! `Ω_c` for the constraint pieces.
//!
//! # What a bound must satisfy
//!
//! At a tube point `E(q, Q)` with disturbance set `W = E(0, Q_w)`, let
//! `A = ∂f/∂s(q, 0)`, `B = ∂f/∂w(q, 0)` and
//! `r(s, w) = f(s, w) − f(q, 0) − A(s − q) − Bw`. [`Bounds::omega_n`] must
//! satisfy `r(s, w) ∈ E(0, Ω_n) = {x ∈ range Ω_n : xᵀΩ_n⁺x ≤ 1}` for every
//! `s ∈ E(q, Q)` and `w ∈ W`, and each [`Bounds::omega_c`] entry
//! `Ω_c ≥ |c(s) − c(q) − ∇c(q)ᵀ(s − q)|` for `s ∈ E(q, Q)` (constraints at
//! `w = 0`). Rows of f outside [`Model::hessian_rows`] are affine in `(s, w)`, so
//! their remainder and bound are 0.
//!
//! Everything is computed per component on a [`SmoothMap`] over a product
//! of ellipsoids (for the dynamics `z = (s, w)` over `E(q, Q) × W`; for the
//! constraints s over `E(q, Q)`), which keeps the bounders testable on
//! hand-written functions: bounds `bᵢ ≥ sup |rᵢ|` first, then `Ω_n` from the
//! box `|rᵢ| ≤ bᵢ` ([`Bounder::omega`]).
//!
//! # The three bounders
//!
//! - [`Bounder::Interval`] (certified): interval Hessians over the bounding
//!   box and a rigorous spectral bound of the quadratic form over the
//!   ellipsoids (see `interval.rs`); valid for the exact functions.
//! - [`Bounder::Optimised`]: each remainder maximised by local search
//!   from several starts, times a margin. Tight, not certified.
//! - [`Bounder::Paper`]: Algorithm 1 of the paper as printed, for
//!   comparison; not shown to be valid.

mod domain;
mod interval;
mod map;
mod optimised;
mod paper;
mod rigorous;
#[cfg(test)]
mod tests;

pub use interval::IntervalSettings;
pub use map::{ConstraintPieces, Dynamics, SmoothMap};
pub use optimised::OptimisedSettings;

use crate::Model;
use domain::Domain;
use serde::{Deserialize, Serialize};
use vitrum_scalar::Interval;

/// Most bisections [`IntervalSettings::splits`] may ask for (`2^20` boxes).
const MAX_SPLITS: u32 = 20;

/// A method of bounding the remainders. In scenario files:
/// `{ method = "interval", splits = 3 }` (or `"certified"`),
/// `{ method = "optimised", margin = 1.1 }`, `{ method = "paper" }`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "kebab-case")]
pub enum Bounder {
    /// Certified: interval Hessians and rigorous spectral bounds.
    #[serde(alias = "certified")]
    Interval(IntervalSettings),
    /// Local maximisation of each remainder times a margin; not certified.
    Optimised(OptimisedSettings),
    /// The paper's Algorithm 1 as printed; not shown to be valid.
    Paper,
}

impl Default for Bounder {
    /// The certified bounder without subdivision.
    fn default() -> Self {
        Bounder::Interval(IntervalSettings::default())
    }
}

/// What a bounder found at one tube point.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Bounds {
    /// The bounder used.
    pub bounder: Bounder,
    /// Per row of f (ns): `bᵢ ≥ sup |rᵢ|` (0 outside [`Model::hessian_rows`]).
    pub row_bounds: Vec<f64>,
    /// `Ω_n` (NS × NS, row-major, diagonal), from `row_bounds` by
    /// [`Bounder::omega`].
    pub omega_n: Vec<f64>,
    /// Per constraint piece ([`Model::piece_names`]): `Ω_c`.
    pub omega_c: Vec<f64>,
}

/// Where [`Bounder::Optimised`] found each remainder's maximum at the last
/// tube point it bounded, in the domain's unit coordinates (δ = Lν, each
/// block ‖νₐ‖ ≤ 1), so that a search at the next point of a tube starts
/// there: a tube moves little from one step to the next, and its
/// maximisers with it. A search with a remembered maximiser starts from it
/// and from the leading eigenvector of its quadratic part only (of sign
/// ±, whichever starts higher), not from random points. The other
/// bounders ignore it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Maximisers {
    dynamics: Vec<Option<Vec<f64>>>,
    pieces: Vec<Option<Vec<f64>>>,
}

/// Input a bounder cannot work with, or a bound that came out infinite.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BoundError {
    /// A vector or matrix of the wrong length.
    #[error("`{name}` has {got} entries, expected {expected}")]
    WrongSize {
        /// Which argument.
        name: &'static str,
        /// The length it must have.
        expected: usize,
        /// The length it has.
        got: usize,
    },
    /// A NaN or infinite entry.
    #[error("`{name}` has a non-finite entry at index {index}")]
    NotFinite {
        /// Which argument.
        name: &'static str,
        /// The entry (row-major for matrices).
        index: usize,
    },
    /// A shape matrix that is not symmetric (beyond rounding).
    #[error("`{name}` is not symmetric: entries ({row}, {col}) and ({col}, {row}) differ")]
    NotSymmetric {
        /// Which argument.
        name: &'static str,
        /// Row of the first differing pair.
        row: usize,
        /// Its column.
        col: usize,
    },
    /// A shape matrix that is not positive definite (Cholesky fails).
    #[error("`{name}` is not positive definite")]
    NotPositiveDefinite {
        /// Which argument.
        name: &'static str,
    },
    /// Settings out of range.
    #[error("invalid bounder settings: {0}")]
    InvalidSettings(&'static str),
    /// The bound is not finite (e.g. an interval Hessian is unbounded over
    /// the box).
    #[error("the bound of {what} {index} is not finite")]
    Unbounded {
        /// `"dynamics row"`, `"constraint piece"` or `"component"`.
        what: &'static str,
        /// Its index.
        index: usize,
    },
}

impl Bounder {
    /// The certified bounder with `splits` bisections of the box.
    pub fn interval(splits: u32) -> Self {
        Bounder::Interval(IntervalSettings { splits })
    }

    /// The optimised bounder with the default search and `margin` (1 gives
    /// the largest remainder the search finds).
    pub fn optimised(margin: f64) -> Self {
        Bounder::Optimised(OptimisedSettings {
            margin,
            ..OptimisedSettings::default()
        })
    }

    /// Whether the bound is proven for the exact functions.
    pub fn is_certified(&self) -> bool {
        matches!(self, Bounder::Interval(_))
    }

    /// A label for reports that says what the bound is worth.
    pub fn label(&self) -> &'static str {
        match self {
            Bounder::Interval(_) => "interval (certified)",
            Bounder::Optimised(_) => "optimised (not certified)",
            Bounder::Paper => "paper (not shown valid)",
        }
    }

    /// The bounds of `model` at the tube point `E(q, Q)` (Q row-major
    /// NS × NS) with disturbance set `E(0, Q_w)` (NW × NW).
    pub fn bound<M: Model>(
        &self,
        model: &M,
        q: &[f64],
        Q: &[f64],
        Q_w: &[f64],
    ) -> Result<Bounds, BoundError> {
        self.bound_near(model, q, Q, Q_w, &mut Maximisers::default())
    }

    /// [`Self::bound`] with the search started where `memory` says the
    /// maxima were at a nearby tube point; leaves this point's maximisers
    /// in it.
    pub fn bound_near<M: Model>(
        &self,
        model: &M,
        q: &[f64],
        Q: &[f64],
        Q_w: &[f64],
        memory: &mut Maximisers,
    ) -> Result<Bounds, BoundError> {
        let (ns, nw) = (model.ns(), model.nw());
        for (name, x, n) in [("q", q, ns), ("Q", Q, ns * ns), ("Q_w", Q_w, nw * nw)] {
            if x.len() != n {
                return Err(BoundError::WrongSize {
                    name,
                    expected: n,
                    got: x.len(),
                });
            }
        }
        let centre = [q, &vec![0.0; nw]].concat();
        let tube_and_w = Domain::new(("q", centre), &[("Q", Q), ("Q_w", Q_w)])?;
        let tube = Domain::new(("q", q.to_vec()), &[("Q", Q)])?;
        let rows = self.rows(
            &Dynamics(model),
            &tube_and_w,
            "dynamics row",
            model.hessian_rows(),
            &mut memory.dynamics,
        )?;
        let mut row_bounds = vec![0.0; ns];
        for (&i, b) in model.hessian_rows().iter().zip(rows) {
            row_bounds[i] = b;
        }
        let pieces: Vec<usize> = (0..model.piece_names().len()).collect();
        let omega_c = self.rows(
            &ConstraintPieces(model),
            &tube,
            "constraint piece",
            &pieces,
            &mut memory.pieces,
        )?;
        Ok(Bounds {
            bounder: *self,
            omega_n: self.omega(&row_bounds),
            row_bounds,
            omega_c,
        })
    }

    /// `bᵢ ≥ sup |gᵢ(z) − gᵢ(c) − ∇gᵢ(c)ᵀ(z − c)|` over
    /// `z − c ∈ E(0, P₁) × … × E(0, P_k)` for every component of g; the
    /// shapes are row-major and their dimensions add up to `g.dim()`.
    pub fn bound_map<G: SmoothMap>(
        &self,
        g: &G,
        centre: &[f64],
        shapes: &[&[f64]],
    ) -> Result<Vec<f64>, BoundError> {
        if centre.len() != g.dim() {
            return Err(BoundError::WrongSize {
                name: "centre",
                expected: g.dim(),
                got: centre.len(),
            });
        }
        let named: Vec<(&'static str, &[f64])> = shapes.iter().map(|s| ("shape", *s)).collect();
        let domain = Domain::new(("centre", centre.to_vec()), &named)?;
        let components: Vec<usize> = (0..g.rows()).collect();
        self.rows(g, &domain, "component", &components, &mut Vec::new())
    }

    /// `Ω = diag(cᵢ)` (row-major n × n) containing the box `|rᵢ| ≤ bᵢ`.
    ///
    /// The box lies in `E(0, diag(c))` iff its corners do (the maximum of the
    /// convex `Σ rᵢ²/cᵢ` over a box is at a corner), i.e. iff
    /// `Σ bᵢ²/cᵢ ≤ 1` over the nonzero bᵢ. Minimising the trace `Σ cᵢ` under
    /// that constraint (Lagrange: `1 = μ bᵢ²/cᵢ²`, so `cᵢ = √μ bᵢ`, and the
    /// constraint gives `√μ = Σⱼ bⱼ`) yields `cᵢ = bᵢ Σⱼ bⱼ`, trace `(Σ b)²`.
    /// The other standard choice, `m·diag(bᵢ²)` with m nonzero rows, has
    /// trace `m Σ bᵢ² ≥ (Σ b)²` (Cauchy–Schwarz). Both products are rounded
    /// up, so `Σ bᵢ²/cᵢ ≤ 1` holds exactly. Rows with `bᵢ = 0` get `cᵢ = 0`:
    /// their remainder is 0, in the range of Ω.
    ///
    /// [`Bounder::Paper`] uses the printed `diag(bᵢ²)`, which does not
    /// contain the box's corners once two bᵢ are nonzero.
    pub fn omega(&self, b: &[f64]) -> Vec<f64> {
        let n = b.len();
        let sum = b
            .iter()
            .fold(Interval::point(0.0), |s, &x| s + Interval::point(x));
        let mut omega = vec![0.0; n * n];
        for (i, &x) in b.iter().enumerate() {
            let x = Interval::point(x);
            omega[i * n + i] = match self {
                Bounder::Paper => x * x,
                _ => x * sum,
            }
            .hi();
        }
        omega
    }

    /// The bounds of the components `index` of g over `domain`.
    fn rows<G: SmoothMap>(
        &self,
        g: &G,
        domain: &Domain,
        what: &'static str,
        index: &[usize],
        memory: &mut Vec<Option<Vec<f64>>>,
    ) -> Result<Vec<f64>, BoundError> {
        let rows = match self {
            Bounder::Interval(s) => {
                if s.splits > MAX_SPLITS {
                    return Err(BoundError::InvalidSettings("splits must be at most 20"));
                }
                interval::bound_rows(g, domain, s)
            }
            Bounder::Optimised(s) => {
                if !(s.margin >= 1.0 && s.margin.is_finite()) {
                    return Err(BoundError::InvalidSettings("margin must be finite and ≥ 1"));
                }
                if !(s.min_gain >= 0.0 && s.min_gain.is_finite()) {
                    return Err(BoundError::InvalidSettings(
                        "min_gain must be finite and ≥ 0",
                    ));
                }
                if s.eigen_starts + s.random_starts == 0 {
                    return Err(BoundError::InvalidSettings("at least one start is needed"));
                }
                optimised::bound_rows(g, domain, s, memory)
            }
            Bounder::Paper => paper::bound_rows(g, domain),
        };
        match rows.iter().position(|b| !b.is_finite()) {
            Some(k) => Err(BoundError::Unbounded {
                what,
                index: index[k],
            }),
            None => Ok(rows),
        }
    }
}
