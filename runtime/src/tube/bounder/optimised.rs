//! The optimised bounder: each remainder maximised over the domain by
//! projected gradient ascent from several deterministic starts, times a
//! margin. Tight, but a local search: it is not a certified bound.
//!
//! With `δ = Lν` (each block `‖νₐ‖ ≤ 1`) the objective for component i
//! and sign σ = ±1 is `φ(ν) = σ rᵢ(Lν)`,
//! `rᵢ(δ) = gᵢ(c + δ) − gᵢ(c) − ∇gᵢ(c)ᵀδ`, with gradient
//! `∇φ = σ Lᵀ(∇gᵢ(c + δ) − ∇gᵢ(c))` from the map's Jacobian. r is a
//! difference of O(|g|) numbers, so it is accurate to about `1e-15·|g|`,
//! far below the remainders of interest.
//!
//! Starts: for `A = Lᵀ∇²gᵢ(c)L` (the remainder's quadratic part is
//! `½σνᵀAν`), its eigenvectors of largest `σλ` and their negatives (the
//! cubic and higher terms are odd or even, so both signs are tried), and
//! seeded random points on the boundary (every block on its unit sphere).
//! A search with a remembered maximiser ([`Maximisers`](super::Maximisers))
//! starts from it and from the leading eigenvector only, in the sign
//! where φ starts higher.

use super::domain::Domain;
use super::map::SmoothMap;
use super::rigorous::symmetric_eigen;
use nalgebra::{DMatrix, Dyn, SymmetricEigen};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Settings of [`Bounder::Optimised`](super::Bounder::Optimised).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OptimisedSettings {
    /// The bound is `margin ×` the largest remainder found (≥ 1). The
    /// search finds a local maximum; the margin covers a shortfall of that
    /// size, nothing proves it is enough.
    pub margin: f64,
    /// Starts at eigenvectors of the point Hessian per component and sign
    /// (each also negated), without a remembered maximiser; with one, the
    /// leading eigenvector (if this is ≥ 1).
    pub eigen_starts: usize,
    /// Seeded random boundary starts per component and sign, without a
    /// remembered maximiser (none with one).
    pub random_starts: usize,
    /// Ascent steps per start.
    pub iterations: usize,
    /// An ascent stops at a step that raises φ by no more than this
    /// fraction of φ. Nothing bounds what later steps would still add;
    /// bench/README.md ("Remembered maximisers") measures what it costs.
    pub min_gain: f64,
    /// Seed of the random starts.
    pub seed: u64,
}

/// The default search: close to a wider one (3 eigenvector and 6 random
/// starts, 60 steps) at a fraction of its cost, on random tubes and on the
/// case study's robust tube (bench/README.md, "Robust tube MPC on the case
/// study" and "Remembered maximisers").
impl Default for OptimisedSettings {
    fn default() -> Self {
        OptimisedSettings {
            margin: 1.1,
            eigen_starts: 2,
            random_starts: 2,
            iterations: 20,
            min_gain: 1e-6,
            seed: 0,
        }
    }
}

/// Step halvings tried before an ascent step counts as failed.
const HALVINGS: usize = 30;
/// An ascent stops when a step moves ν by less than this.
const MIN_MOVE: f64 = 1e-10;

/// `margin × max |rᵢ|` found over the domain for every component of g; a
/// component that is the negation of an earlier one
/// ([`SmoothMap::negation`]) takes that one's bound. (The interval
/// bounders evaluate every component's Hessian at once, so they gain
/// nothing from it.)
///
/// `memory` holds, per component and sign (index `2i` for +, `2i + 1` for
/// −), where the last search found the maximum in the unit coordinates ν.
/// A remembered maximiser replaces the random starts and all eigenvector
/// starts but the leading one, of which only the sign with the larger φ is
/// ascended ([`Maximisers`](super::Maximisers)); the maximisers found here
/// replace the memory.
pub(super) fn bound_rows<G: SmoothMap>(
    g: &G,
    domain: &Domain,
    settings: &OptimisedSettings,
    memory: &mut Vec<Option<Vec<f64>>>,
) -> Vec<f64> {
    let n = domain.dim();
    memory.resize(2 * g.rows(), None);
    let mut hessians = vec![0.0; g.rows() * n * n];
    g.hessians(&domain.centre, &mut hessians);
    // Rows in parallel: each has its own seeds, so the bound does not depend
    // on the threads.
    let searched: Vec<[(f64, Option<Vec<f64>>); 2]> = (0..g.rows())
        .into_par_iter()
        .map(|i| {
            if g.negation(i).is_some() {
                return [(0.0, None), (0.0, None)];
            }
            let mut search = Remainder::new(g, domain);
            let h = DMatrix::from_row_slice(n, n, &hessians[i * n * n..][..n * n]);
            let a = domain.factor.transpose() * h * &domain.factor;
            let eig = symmetric_eigen(&a);
            [1.0, -1.0].map(|sign| {
                let slot = 2 * i + usize::from(sign < 0.0);
                let remembered = memory[slot].as_ref().filter(|nu| nu.len() == n);
                let starts = match remembered {
                    Some(nu) => warm_starts(
                        &mut search,
                        i,
                        sign,
                        (eig.as_ref(), settings.eigen_starts),
                        nu,
                    ),
                    None => cold_starts(domain, settings, slot, sign, eig.as_ref()),
                };
                let curvature = eig.as_ref().map_or(0.0, |e| e.eigenvalues.amax());
                let step = if curvature > 0.0 {
                    1.0 / curvature
                } else {
                    1.0
                };
                starts
                    .into_iter()
                    .map(|s| {
                        search.ascend(i, sign, s, step, (settings.iterations, settings.min_gain))
                    })
                    .fold((0.0, None), |best, (phi, nu)| {
                        if phi > best.0 { (phi, Some(nu)) } else { best }
                    })
            })
        })
        .collect();
    for (i, signs) in searched.iter().enumerate() {
        for (k, (_, nu)) in signs.iter().enumerate() {
            if nu.is_some() {
                memory[2 * i + k] = nu.clone();
            }
        }
    }
    let bound = |i: usize| settings.margin * searched[i][0].0.max(searched[i][1].0);
    (0..g.rows())
        .map(|i| bound(g.negation(i).unwrap_or(i)))
        .collect()
}

/// The starts of a search without memory for component i and sign σ
/// (`slot = 2i + [σ < 0]` seeds the random ones): the eigenvectors of the
/// largest `σλ` of the quadratic part and their negatives, then random
/// boundary points.
fn cold_starts(
    domain: &Domain,
    settings: &OptimisedSettings,
    slot: usize,
    sign: f64,
    eig: Option<&SymmetricEigen<f64, Dyn>>,
) -> Vec<Vec<f64>> {
    let mut starts = Vec::new();
    for v in leading(eig, sign, settings.eigen_starts) {
        let minus: Vec<f64> = v.iter().map(|x| -x).collect();
        starts.push(domain.to_boundary(&v));
        starts.push(domain.to_boundary(&minus));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed ^ slot as u64);
    for _ in 0..settings.random_starts {
        let v: Vec<f64> = (0..domain.dim()).map(|_| normal(&mut rng)).collect();
        starts.push(domain.to_boundary(&v));
    }
    starts
}

/// The starts of a search from a remembered maximiser: it, and (if
/// `eigen_starts ≥ 1`) the leading eigenvector of the quadratic part in
/// the direction (±) where φ is larger.
fn warm_starts<G: SmoothMap>(
    search: &mut Remainder<'_, G>,
    i: usize,
    sign: f64,
    (eig, eigen_starts): (Option<&SymmetricEigen<f64, Dyn>>, usize),
    remembered: &[f64],
) -> Vec<Vec<f64>> {
    let mut starts = vec![remembered.to_vec()];
    for v in leading(eig, sign, eigen_starts.min(1)) {
        let minus: Vec<f64> = v.iter().map(|x| -x).collect();
        let (a, b) = (
            search.domain.to_boundary(&v),
            search.domain.to_boundary(&minus),
        );
        let higher = search.phi(i, sign, &a) >= search.phi(i, sign, &b);
        starts.push(if higher { a } else { b });
    }
    starts
}

/// The `count` eigenvectors of the largest `sign · λ`.
fn leading(eig: Option<&SymmetricEigen<f64, Dyn>>, sign: f64, count: usize) -> Vec<Vec<f64>> {
    let Some(eig) = eig else {
        return Vec::new();
    };
    let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    order.sort_by(|&p, &q| (sign * eig.eigenvalues[q]).total_cmp(&(sign * eig.eigenvalues[p])));
    (order.iter().take(count))
        .map(|&k| eig.eigenvectors.column(k).iter().copied().collect())
        .collect()
}

/// A standard normal variate (Box–Muller).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let unit = |r: &mut ChaCha8Rng| ((r.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let (a, b) = (unit(rng), unit(rng));
    (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
}

/// The remainders of g around the domain's centre, with the buffers one
/// evaluation needs.
struct Remainder<'a, G> {
    g: &'a G,
    domain: &'a Domain,
    /// `g(c)`.
    value0: Vec<f64>,
    /// `∂g/∂z(c)`.
    jacobian0: Vec<f64>,
    z: Vec<f64>,
    value: Vec<f64>,
    jacobian: Vec<f64>,
}

impl<'a, G: SmoothMap> Remainder<'a, G> {
    fn new(g: &'a G, domain: &'a Domain) -> Self {
        let (n, m) = (g.dim(), g.rows());
        let mut value0 = vec![0.0; m];
        let mut jacobian0 = vec![0.0; m * n];
        g.value(&domain.centre, &mut value0);
        g.jacobian(&domain.centre, &mut jacobian0);
        Remainder {
            g,
            domain,
            value0,
            jacobian0,
            z: vec![0.0; n],
            value: vec![0.0; m],
            jacobian: vec![0.0; m * n],
        }
    }

    /// `φ(ν) = σ rᵢ(Lν)`, leaving the point `Lν` in `self.z`.
    fn phi(&mut self, i: usize, sign: f64, nu: &[f64]) -> f64 {
        let n = self.domain.dim();
        self.domain.point(nu, &mut self.z);
        self.g.value(&self.z, &mut self.value);
        let j0 = &self.jacobian0[i * n..][..n];
        let linear: f64 = (0..n)
            .map(|k| j0[k] * (self.z[k] - self.domain.centre[k]))
            .sum();
        sign * (self.value[i] - self.value0[i] - linear)
    }

    /// The gradient of φ in ν at the point of the last [`Self::phi`]. The
    /// Jacobian costs several values, so the ascent asks for it only at
    /// the points it accepts.
    fn gradient(&mut self, i: usize, sign: f64) -> Vec<f64> {
        let n = self.domain.dim();
        self.g.jacobian(&self.z, &mut self.jacobian);
        let j0 = &self.jacobian0[i * n..][..n];
        let dj: Vec<f64> = (0..n)
            .map(|k| sign * (self.jacobian[i * n + k] - j0[k]))
            .collect();
        let l = &self.domain.factor;
        (0..n)
            .map(|a| (a..n).map(|k| l[(k, a)] * dj[k]).sum())
            .collect()
    }

    /// Projected gradient ascent of `φ` from `nu`, with initial step `step`
    /// (the inverse curvature of the quadratic part), doubled after every
    /// accepted step and halved until a step increases φ; returns the
    /// largest φ reached and where.
    fn ascend(
        &mut self,
        i: usize,
        sign: f64,
        mut nu: Vec<f64>,
        mut step: f64,
        (iterations, min_gain): (usize, f64),
    ) -> (f64, Vec<f64>) {
        let mut phi = self.phi(i, sign, &nu);
        let mut grad = self.gradient(i, sign);
        for _ in 0..iterations {
            let mut accepted = None;
            for _ in 0..HALVINGS {
                let mut trial: Vec<f64> = nu.iter().zip(&grad).map(|(x, g)| x + step * g).collect();
                self.domain.project(&mut trial);
                let p = self.phi(i, sign, &trial);
                if p > phi {
                    accepted = Some((trial, p));
                    break;
                }
                step *= 0.5;
            }
            let Some((trial, p)) = accepted else {
                break;
            };
            let moved = trial
                .iter()
                .zip(&nu)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt();
            let gain = p - phi;
            (nu, phi) = (trial, p);
            if moved < MIN_MOVE || gain <= min_gain * phi.abs() {
                break;
            }
            grad = self.gradient(i, sign);
            step *= 2.0;
        }
        (phi, nu)
    }
}
