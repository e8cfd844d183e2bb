//! The certified bounder: interval Hessians over the domain's bounding box
//! and a rigorous bound of the quadratic form over the ellipsoids.
//!
//! For a component g of the map and `δ` in the domain (a product of
//! ellipsoids `E(0, Pₐ)`, `P = diag(Pₐ)`), Taylor's theorem with the
//! Lagrange remainder gives `r(δ) = g(c + δ) − g(c) − ∇g(c)ᵀδ = ½ δᵀ∇²g(ξ)δ`
//! for some ξ on the segment `[c, c + δ]`. The domain is convex, so ξ lies
//! in it and in its bounding box B; the generated Hessian evaluated on
//! [`Interval`] over B is an interval matrix 𝐇 containing `∇²g(ξ)`. With
//! `δ = Lν` (L the computed block Cholesky factor, each `‖νₐ‖² ≤ t`,
//! [`Domain::inflation`]), `|r| ≤ ½ t · sup |νᵀ(LᵀHL)ν|` over H ∈ 𝐇 and
//! unit blocks νₐ, bounded by [`product_bound`] of the enclosure of `Lᵀ𝐇L`
//! ([`congruence`]). Every step is an enclosure, so the bound holds for the
//! exact function.
//!
//! Subdivision: B split into sub-boxes Bₖ; ξ lies in one of them, so the
//! maximum over k of the per-box bounds is again a bound. Splitting helps
//! because the interval Hessian's width shrinks with the box (first order).

use super::domain::Domain;
use super::map::SmoothMap;
use super::rigorous::{congruence, product_bound};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use vitrum_scalar::Interval;

/// Settings of [`Bounder::Interval`](super::Bounder::Interval).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IntervalSettings {
    /// Bisections of the bounding box (`2^splits` sub-boxes). Each one halves
    /// every box along the coordinate of largest remaining influence: at the
    /// start, the interval Hessian's width (Frobenius norm of `|L|ᵀ𝐇_r|L|`,
    /// summed over the components) with that coordinate alone widened to
    /// its box interval; each bisection of a coordinate halves its
    /// influence (the width is first order in the box's size). Independently
    /// of `splits`, a box whose bound comes out unbounded is bisected
    /// further in the same way.
    pub splits: u32,
}

/// Further bisections of a box whose bound is not finite (an interval
/// denominator that contains 0 over it), beyond `splits`.
const REFINEMENTS: u32 = 12;

/// A sub-box with the influence of its coordinates and its depth.
struct Cell {
    interval: Vec<Interval>,
    influence: Vec<f64>,
    depth: u32,
}

impl Cell {
    /// The two halves along the coordinate of largest influence, whose
    /// influence halves.
    fn bisect(self) -> [Cell; 2] {
        let j = (0..self.influence.len())
            .max_by(|&a, &b| self.influence[a].total_cmp(&self.influence[b]))
            .unwrap_or(0);
        let mut influence = self.influence;
        influence[j] *= 0.5;
        let m = self.interval[j].mid();
        let (mut lo, mut hi) = (self.interval.clone(), self.interval);
        lo[j] = Interval::new(lo[j].lo(), m);
        hi[j] = Interval::new(m, hi[j].hi());
        [lo, hi].map(|interval| Cell {
            interval,
            influence: influence.clone(),
            depth: self.depth + 1,
        })
    }
}

/// `bᵢ ≥ sup |rᵢ|` over the domain for every component of g (`+∞` if a
/// sub-box stays unbounded after [`REFINEMENTS`] more bisections).
pub(super) fn bound_rows<G: SmoothMap>(
    g: &G,
    domain: &Domain,
    settings: &IntervalSettings,
) -> Vec<f64> {
    let worst = cover(g, domain, settings.splits, |_, h| {
        product_bound(&congruence(&domain.factor, h), &domain.blocks)
    });
    let half_t = Interval::point(0.5) * Interval::point(domain.inflation());
    worst
        .into_iter()
        .map(|w| (Interval::point(w) * half_t).hi())
        .collect()
}

/// `maxₖ bound(i, 𝐇ᵢ(Bₖ))` per component i over sub-boxes Bₖ covering the
/// domain's bounding box: `splits` bisections of every box, then
/// [`REFINEMENTS`] more of any box where a bound is not finite (`+∞` if it
/// stays so; NaN counts as `+∞`).
pub(super) fn cover<G: SmoothMap>(
    g: &G,
    domain: &Domain,
    splits: u32,
    mut bound: impl FnMut(usize, &DMatrix<Interval>) -> f64,
) -> Vec<f64> {
    let whole = domain.bounding_box();
    let mut influence = None;
    let mut influence_of = |whole: &[Interval]| {
        influence
            .get_or_insert_with(|| influences(g, domain, whole))
            .clone()
    };
    let mut queue = vec![Cell {
        influence: if splits > 0 {
            influence_of(&whole)
        } else {
            Vec::new()
        },
        interval: whole.clone(),
        depth: 0,
    }];
    let mut worst = vec![0.0_f64; g.rows()];
    while let Some(mut cell) = queue.pop() {
        if cell.depth < splits {
            queue.extend(cell.bisect());
            continue;
        }
        let bounds: Vec<f64> = interval_hessians(g, &cell.interval)
            .iter()
            .enumerate()
            .map(|(i, h)| bound(i, h))
            .map(|b| if b.is_nan() { f64::INFINITY } else { b })
            .collect();
        if bounds.iter().any(|b| b.is_infinite()) && cell.depth < splits + REFINEMENTS {
            if cell.influence.is_empty() {
                cell.influence = influence_of(&whole);
            }
            queue.extend(cell.bisect());
            continue;
        }
        for (w, b) in worst.iter_mut().zip(bounds) {
            *w = w.max(b);
        }
    }
    worst
}

/// `∇²gᵢ` on [`Interval`] over the box `z`, one matrix per component.
fn interval_hessians<G: SmoothMap>(g: &G, z: &[Interval]) -> Vec<DMatrix<Interval>> {
    let n = g.dim();
    let mut out = vec![Interval::point(0.0); g.rows() * n * n];
    g.hessians(z, &mut out);
    out.chunks_exact(n * n)
        .map(|h| DMatrix::from_row_slice(n, n, h))
        .collect()
}

/// Per coordinate j: the width of `Lᵀ𝐇L` (Frobenius norm of the radius,
/// summed over the components) with only `zⱼ` spread over its box interval;
/// `f64::MAX` where unbounded, so that halving still ranks it.
fn influences<G: SmoothMap>(g: &G, domain: &Domain, whole: &[Interval]) -> Vec<f64> {
    let centre: Vec<Interval> = domain.centre.iter().map(|&c| Interval::point(c)).collect();
    (0..whole.len())
        .map(|j| {
            let mut z = centre.clone();
            z[j] = whole[j];
            interval_hessians(g, &z)
                .iter()
                .map(|h| {
                    congruence(&domain.factor, h)
                        .iter()
                        .map(|x| (0.5 * x.width()).powi(2))
                        .sum::<f64>()
                        .sqrt()
                })
                .sum::<f64>()
        })
        .map(|x| if x.is_finite() { x } else { f64::MAX })
        .collect()
}
