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
    /// influence (the width is first order in the box's size).
    pub splits: u32,
}

/// `bᵢ ≥ sup |rᵢ|` over the domain for every component of g.
pub(super) fn bound_rows<G: SmoothMap>(
    g: &G,
    domain: &Domain,
    settings: &IntervalSettings,
) -> Vec<f64> {
    let mut worst = vec![0.0_f64; g.rows()];
    for b in subdivide(g, domain, settings.splits) {
        for (w, h) in worst.iter_mut().zip(interval_hessians(g, &b)) {
            *w = w.max(product_bound(
                &congruence(&domain.factor, &h),
                &domain.blocks,
            ));
        }
    }
    let half_t = Interval::point(0.5) * Interval::point(domain.inflation());
    worst
        .into_iter()
        .map(|w| (Interval::point(w) * half_t).hi())
        .collect()
}

/// `∇²gᵢ` on [`Interval`] over the box `z`, one matrix per component.
pub(super) fn interval_hessians<G: SmoothMap>(g: &G, z: &[Interval]) -> Vec<DMatrix<Interval>> {
    let n = g.dim();
    let mut out = vec![Interval::point(0.0); g.rows() * n * n];
    g.hessians(z, &mut out);
    out.chunks_exact(n * n)
        .map(|h| DMatrix::from_row_slice(n, n, h))
        .collect()
}

/// The domain's bounding box, bisected `splits` times (see
/// [`IntervalSettings::splits`]).
fn subdivide<G: SmoothMap>(g: &G, domain: &Domain, splits: u32) -> Vec<Vec<Interval>> {
    let whole = domain.bounding_box();
    if splits == 0 {
        return vec![whole];
    }
    let mut influence = influences(g, domain, &whole);
    let mut boxes = vec![whole];
    for _ in 0..splits {
        let j = (0..influence.len())
            .max_by(|&a, &b| influence[a].total_cmp(&influence[b]))
            .unwrap_or(0);
        influence[j] *= 0.5;
        boxes = boxes
            .into_iter()
            .flat_map(|b| {
                let m = b[j].mid();
                let (mut lo, mut hi) = (b.clone(), b);
                lo[j] = Interval::new(lo[j].lo(), m);
                hi[j] = Interval::new(m, hi[j].hi());
                [lo, hi]
            })
            .collect();
    }
    boxes
}

/// Per coordinate j: the width of `Lᵀ𝐇L` (Frobenius norm of the radius,
/// summed over the components) with only `zⱼ` spread over its box interval.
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
                .sum()
        })
        .collect()
}
