//! Monte Carlo of a tube's feedback law on the nonlinear plant: the check
//! of Theorem 1 that does not trust the bounder.
//!
//! One run simulates the plant `ṡ = f(s, w) + G µ(t, s)` under the tube's
//! law `µ = v_ref + K(s − q(t))` together with the tube's centre q, by RK4
//! at the tube's own substeps (so that the feedback sees q at the same
//! stages; with w = 0, s ≡ q), from the centre of `E(s₀, Q(0))`. It records
//! the largest `(s − q)ᵀ Q⁻¹ (s − q)` at the tube's samples (> 1: the run
//! left the tube) and the largest violation of a path constraint at every
//! substep (strain pieces as a fraction of their bound; θ, θ̇, u and v
//! bounds in their units; > 0: violated).

use super::propagate::{FeedbackPiece, Tube};
use crate::Model;
use crate::ocp::{Bound, OcpSpec, piece_scales};
use nalgebra::{DMatrix, DVector};
use rand::{Rng, RngExt};

/// How the disturbance of one run is drawn, always in `W = E(0, Q_w)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Noise {
    /// Uniform in W, redrawn every `switch` tube samples.
    Uniform {
        /// Samples between draws.
        switch: usize,
    },
    /// On the boundary of W, redrawn every `switch` samples.
    Boundary {
        /// Samples between draws.
        switch: usize,
    },
    /// On the boundary of W, maximising the rate of `(s − q)ᵀ Q⁻¹ (s − q)`:
    /// `w ∝ Q_w Bᵀ Q⁻¹ (s − q)`, B = ∂f/∂w.
    Greedy,
    /// On the boundary of W, maximising the rate of the largest scaled
    /// strain piece c: `w ∝ Q_w Bᵀ ∇c` (random on the boundary for a model
    /// without pieces).
    GreedyStrain,
}

impl Noise {
    /// The kinds a campaign cycles through: three switching rates of uniform
    /// noise, two on the boundary, both adversaries.
    pub const CAMPAIGN: [Noise; 7] = [
        Noise::Uniform { switch: 1 },
        Noise::Uniform { switch: 5 },
        Noise::Uniform { switch: 25 },
        Noise::Boundary { switch: 1 },
        Noise::Boundary { switch: 10 },
        Noise::Greedy,
        Noise::GreedyStrain,
    ];
}

/// The worst of one run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunWorst {
    /// Largest `(s − q)ᵀ Q⁻¹ (s − q)` at the samples (≤ 1: inside).
    pub excursion: f64,
    /// Largest path-constraint violation at the substeps (≤ 0: none).
    pub violation: f64,
}

impl RunWorst {
    /// Before any sample.
    pub const NONE: RunWorst = RunWorst {
        excursion: 0.0,
        violation: f64::NEG_INFINITY,
    };

    /// The worse of both, entry by entry.
    pub fn max(self, other: RunWorst) -> RunWorst {
        RunWorst {
            excursion: self.excursion.max(other.excursion),
            violation: self.violation.max(other.violation),
        }
    }
}

/// A tube with its law and the problem it was solved for.
pub struct Plant<'a, M: Model> {
    model: &'a M,
    spec: &'a OcpSpec,
    tube: &'a Tube,
    law: &'a [FeedbackPiece],
    substeps: usize,
    /// Cholesky factor of Q_w (NW × NW) and Q_w itself.
    w_factor: DMatrix<f64>,
    w_shape: DMatrix<f64>,
    inverses: Vec<DMatrix<f64>>,
    scale: Vec<f64>,
    bounds: Vec<Bound>,
}

impl<'a, M: Model> Plant<'a, M> {
    /// For `tube` (sampled `spec.steps_per_piece` times per piece, RK4 at
    /// `substeps` per sample) under `law`, with W = E(0, disturbance).
    /// `None` if Q_w or a sample's Q is not positive definite.
    pub fn new(
        model: &'a M,
        spec: &'a OcpSpec,
        tube: &'a Tube,
        law: &'a [FeedbackPiece],
        substeps: usize,
        disturbance: &[f64],
    ) -> Option<Self> {
        let (n, nw) = (M::NS, M::NW);
        let w_shape = DMatrix::from_row_slice(nw, nw, disturbance);
        let w_factor = w_shape.clone().cholesky()?.unpack();
        let inverses = tube
            .shape
            .iter()
            .map(|q| {
                DMatrix::from_row_slice(n, n, q)
                    .cholesky()
                    .map(|c| c.inverse())
            })
            .collect::<Option<Vec<_>>>()?;
        Some(Plant {
            model,
            spec,
            tube,
            law,
            substeps,
            w_factor,
            w_shape,
            inverses,
            scale: piece_scales(model),
            bounds: spec.state_bounds(),
        })
    }

    /// `Q_w g / √(gᵀ Q_w g)`: the point of W's boundary furthest along g
    /// (a random boundary point if g = 0).
    fn along(&self, g: &[f64], r: &mut impl Rng) -> Vec<f64> {
        let g = DVector::from_column_slice(g);
        let qg = &self.w_shape * &g;
        let norm = g.dot(&qg).max(0.0).sqrt();
        if norm > 0.0 {
            (qg / norm).as_slice().to_vec()
        } else {
            self.draw(r, true)
        }
    }

    /// A point of W: uniform, or on its boundary.
    fn draw(&self, r: &mut impl Rng, boundary: bool) -> Vec<f64> {
        let nw = M::NW;
        loop {
            let u = DVector::from_fn(nw, |_, _| r.random_range(-1.0..1.0));
            let norm = u.norm();
            if norm > 1e-3 && norm <= 1.0 {
                let u = if boundary { u / norm } else { u };
                return (&self.w_factor * u).as_slice().to_vec();
            }
        }
    }

    /// `Bᵀ g` at state s, B = ∂f/∂w (NS × NW).
    fn through_b(&self, s: &[f64], g: &[f64]) -> Vec<f64> {
        let (n, nw) = (M::NS, M::NW);
        let mut b = vec![0.0; n * nw];
        self.model.jac_w(s, &vec![0.0; nw], &mut b);
        (0..nw)
            .map(|a| (0..n).map(|i| b[i * nw + a] * g[i]).sum())
            .collect()
    }

    /// The largest path-constraint violation at state s with control v.
    fn violation(&self, s: &[f64], v: &[f64], c: &mut [f64]) -> f64 {
        self.model.constraints(s, &vec![0.0; M::NW], c);
        let mut worst = (0..c.len())
            .map(|k| c[k] * self.scale[k])
            .fold(f64::NEG_INFINITY, f64::max);
        for (i, &(lo, hi)) in self.bounds.iter().enumerate() {
            worst = worst.max(s[i] - hi).max(lo - s[i]);
        }
        for (i, &(lo, hi)) in self.spec.v.iter().enumerate() {
            worst = worst.max(v[i] - hi).max(lo - v[i]);
        }
        worst
    }

    /// One run under `noise`.
    pub fn run(&self, noise: Noise, r: &mut impl Rng) -> RunWorst {
        let (n, nq, nw) = (M::NS, M::NQ, M::NW);
        let (m, tube) = (self.model, self.tube);
        let steps = self.spec.steps_per_piece;
        let mut y: Vec<f64> = tube.q[0].iter().chain(&tube.q[0]).copied().collect();
        let mut w = vec![0.0; nw];
        let mut worst = RunWorst::NONE;
        let nc = self.scale.len();
        let (mut c, mut cjac) = (vec![0.0; nc], vec![0.0; nc * n]);
        let w0 = vec![0.0; nw];
        for j in 0..tube.t.len() - 1 {
            let piece = &self.law[j / steps];
            w = match noise {
                Noise::Uniform { switch } if j % switch == 0 => self.draw(r, false),
                Noise::Boundary { switch } if j % switch == 0 => self.draw(r, true),
                Noise::Greedy => {
                    let e = DVector::from_iterator(n, (0..n).map(|i| y[i] - y[n + i]));
                    let g = &self.inverses[j] * e;
                    self.along(&self.through_b(&y[..n], g.as_slice()), r)
                }
                Noise::GreedyStrain => {
                    m.constraints(&y[..n], &w0, &mut c);
                    m.constraint_jac(&y[..n], &w0, &mut cjac);
                    let most = (0..nc)
                        .max_by(|&a, &b| (c[a] * self.scale[a]).total_cmp(&(c[b] * self.scale[b])));
                    match most {
                        Some(k) => {
                            self.along(&self.through_b(&y[..n], &cjac[k * n..(k + 1) * n]), r)
                        }
                        // A model without pieces: a random boundary point.
                        None => self.draw(r, true),
                    }
                }
                _ => w,
            };
            let control = |x: &[f64], q: &[f64]| -> Vec<f64> {
                (0..nq)
                    .map(|i| {
                        let row = &piece.gain[i * n..(i + 1) * n];
                        piece.v_ref[i] + (0..n).map(|c| row[c] * (x[c] - q[c])).sum::<f64>()
                    })
                    .collect()
            };
            let rate = |y: &[f64]| -> Vec<f64> {
                let (x, q) = y.split_at(n);
                let (mut fs, mut fq) = (vec![0.0; n], vec![0.0; n]);
                m.dynamics(x, &w, &mut fs);
                m.dynamics(q, &w0, &mut fq);
                for (i, v) in control(x, q).into_iter().enumerate() {
                    fs[n - nq + i] += v;
                    fq[n - nq + i] += piece.v_ref[i];
                }
                fs.extend(fq);
                fs
            };
            let add = |x: &[f64], k: &[f64], h: f64| -> Vec<f64> {
                x.iter().zip(k).map(|(a, b)| a + h * b).collect()
            };
            let dt = (tube.t[j + 1] - tube.t[j]) / self.substeps as f64;
            for _ in 0..self.substeps {
                let k1 = rate(&y);
                let k2 = rate(&add(&y, &k1, dt / 2.0));
                let k3 = rate(&add(&y, &k2, dt / 2.0));
                let k4 = rate(&add(&y, &k3, dt));
                for i in 0..2 * n {
                    y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
                let v = control(&y[..n], &y[n..]);
                worst.violation = worst.violation.max(self.violation(&y[..n], &v, &mut c));
            }
            let e = DVector::from_iterator(n, (0..n).map(|i| y[i] - tube.q[j + 1][i]));
            worst.excursion = worst.excursion.max(e.dot(&(&self.inverses[j + 1] * &e)));
        }
        worst
    }
}
