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

use super::domain::Domain;
use super::map::SmoothMap;
use super::rigorous::symmetric_eigen;
use nalgebra::DMatrix;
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
    /// (each also negated).
    pub eigen_starts: usize,
    /// Seeded random boundary starts per component and sign.
    pub random_starts: usize,
    /// Ascent steps per start.
    pub iterations: usize,
    /// Seed of the random starts.
    pub seed: u64,
}

/// The default search: on the youBot's tubes the wider search of
/// `models/benches/bounder.rs` (3 eigenvector and 6 random starts, 60
/// steps) finds the same maxima (bench/README.md).
impl Default for OptimisedSettings {
    fn default() -> Self {
        OptimisedSettings {
            margin: 1.1,
            eigen_starts: 2,
            random_starts: 2,
            iterations: 20,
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
pub(super) fn bound_rows<G: SmoothMap>(
    g: &G,
    domain: &Domain,
    settings: &OptimisedSettings,
) -> Vec<f64> {
    let n = domain.dim();
    let mut hessians = vec![0.0; g.rows() * n * n];
    g.hessians(&domain.centre, &mut hessians);
    // Rows in parallel: each has its own seeds, so the bound does not depend
    // on the threads.
    let searched: Vec<f64> = (0..g.rows())
        .into_par_iter()
        .map(|i| {
            if g.negation(i).is_some() {
                return 0.0;
            }
            let mut search = Remainder::new(g, domain);
            let h = DMatrix::from_row_slice(n, n, &hessians[i * n * n..][..n * n]);
            let a = domain.factor.transpose() * h * &domain.factor;
            let eig = symmetric_eigen(&a);
            let best = [1.0, -1.0]
                .into_iter()
                .map(|sign| {
                    let mut rng = ChaCha8Rng::seed_from_u64(
                        settings.seed ^ (2 * i as u64 + u64::from(sign < 0.0)),
                    );
                    let mut starts: Vec<Vec<f64>> = Vec::new();
                    if let Some(eig) = &eig {
                        let mut order: Vec<usize> = (0..n).collect();
                        order.sort_by(|&p, &q| {
                            (sign * eig.eigenvalues[q]).total_cmp(&(sign * eig.eigenvalues[p]))
                        });
                        for &k in order.iter().take(settings.eigen_starts) {
                            let v: Vec<f64> = eig.eigenvectors.column(k).iter().copied().collect();
                            starts.push(domain.to_boundary(&v));
                            starts.push(
                                domain.to_boundary(&v.iter().map(|x| -x).collect::<Vec<_>>()),
                            );
                        }
                    }
                    for _ in 0..settings.random_starts {
                        let v: Vec<f64> = (0..n).map(|_| normal(&mut rng)).collect();
                        starts.push(domain.to_boundary(&v));
                    }
                    let curvature = eig.as_ref().map_or(0.0, |e| e.eigenvalues.amax());
                    let step = if curvature > 0.0 {
                        1.0 / curvature
                    } else {
                        1.0
                    };
                    starts
                        .into_iter()
                        .map(|s| search.ascend(i, sign, s, step, settings.iterations))
                        .fold(0.0, f64::max)
                })
                .fold(0.0, f64::max);
            settings.margin * best
        })
        .collect();
    (0..g.rows())
        .map(|i| g.negation(i).map_or(searched[i], |j| searched[j]))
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
    /// largest φ reached.
    fn ascend(
        &mut self,
        i: usize,
        sign: f64,
        mut nu: Vec<f64>,
        mut step: f64,
        iterations: usize,
    ) -> f64 {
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
            let g = self.gradient(i, sign);
            let moved = trial
                .iter()
                .zip(&nu)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt();
            (nu, phi, grad) = (trial, p, g);
            step *= 2.0;
            if moved < MIN_MOVE {
                break;
            }
        }
        phi
    }
}
