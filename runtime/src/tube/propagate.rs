//! A tube integrated along a given feedback law, with Ω from a bounder.
//!
//! Given `(v_ref, K)` constant on each interval of length `T/N`, the tube ODE
//! ([`super::ode`]) is integrated step by step from `E(s₀, Q₀)`. Each step
//! needs the bound Ω over every tube the step passes through, which the
//! step itself produces, so it is taken as a predictor–corrector: bound the
//! tube at the step's start, integrate, bound the tube at the end, and
//! re-integrate with the larger of both bounds per row; both tubes are first
//! inflated by `(1 + β)`, which covers the tubes between the two ends. If
//! the corrected end leaves the inflated end it was bounded on, it is
//! bounded in turn and the step corrected again. The end's bounds are the
//! next step's start bounds when they cover its inflated start (`CARRY`).
//! λ and κ are given per interval (a solution of (14)) or follow the weighted
//! trace rule, which minimises the weighted trace of Q̇ at each instant:
//! `λ = √(tr(W B Q_w Bᵀ)/tr(W Q))`, `κ = √(tr(W Ω)/tr(W Q))` with a
//! diagonal weight W.
//!
//! Given the plan's nodes (`anchors`), the centre is moved back onto the
//! plan at each interval start and the shape grown to cover the move
//! ([`anchored`]).
//!
//! This is the tube of Theorem 1 for a fixed law: the initial guess of the
//! robust OCP and the object a Monte Carlo check of the tube's invariance
//! runs against.

use super::bounder::{BoundError, Bounder, Maximisers};
use super::ode::{TubeLayout, TubeOde};
use super::packed::{pack, unpack};
use crate::Model;
use crate::ocp::Bound;
use crate::rk4::{Rk4, Rk4Work};

/// A feedback law `µ(t, s) = v_ref + K (s − q(t))` on one interval.
#[derive(Clone, Debug, PartialEq)]
pub struct IntervalFeedback {
    /// The reference control (NQ).
    pub v_ref: Vec<f64>,
    /// The gain K (NQ × NS, row-major, unscaled).
    pub gain: Vec<f64>,
}

/// A tube sampled after every integrator step, with the data it used.
#[derive(Clone, Debug, PartialEq)]
pub struct Tube {
    /// Times (s), from 0.
    pub t: Vec<f64>,
    /// Centres q.
    pub q: Vec<Vec<f64>>,
    /// Shapes Q (NS × NS, row-major).
    pub shape: Vec<Vec<f64>>,
    /// Per step (one fewer than the samples): Ω_n, Ω_c, λ, κ.
    pub omega_n: Vec<Vec<f64>>,
    /// Per step: Ω_c of each constraint piece.
    pub omega_c: Vec<Vec<f64>>,
    /// Per step: λ.
    pub lambda: Vec<f64>,
    /// Per step: κ.
    pub kappa: Vec<f64>,
    /// `Q_w` (NW × NW) of the disturbance it contains.
    pub disturbance: Vec<f64>,
    /// RK4 steps per sample interval it was integrated with.
    pub substeps: usize,
    /// The centre's moves back onto the plan, one per interval start after
    /// the first (empty without anchors).
    pub moves: Vec<Move>,
    /// The largest, over the steps, of [`containment`] of the corrected
    /// end of a step in the predicted one that its Ω was computed on: ≤ 1
    /// means every Ω holds for the tube it produced.
    pub containment: f64,
}

impl Tube {
    /// Ω_c at sample j: per piece, the larger of the steps that end and
    /// start there (the rows at a sample bound both steps' interiors).
    pub fn omega_c_at(&self, j: usize) -> Vec<f64> {
        let last = self.omega_c.len() - 1;
        let (before, after) = (
            &self.omega_c[j.saturating_sub(1).min(last)],
            &self.omega_c[j.min(last)],
        );
        before.iter().zip(after).map(|(a, b)| a.max(*b)).collect()
    }
}

/// A move of the tube's centre onto the plan at an interval start
/// ([`anchored`]): the sample there holds the moved tube.
#[derive(Clone, Debug, PartialEq)]
pub struct Move {
    /// The interval that starts there.
    pub interval: usize,
    /// `anchor − q`.
    pub offset: Vec<f64>,
    /// The shape before the move, at the end of the interval before (NS × NS).
    pub shape: Vec<f64>,
}

/// How [`propagate`] integrates and bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct Propagation {
    /// The bounder of the remainders.
    pub bounder: Bounder,
    /// `Q_w` (NW × NW).
    pub disturbance: Vec<f64>,
    /// Time of each interval (s).
    pub interval_time: f64,
    /// Samples per interval (the OCP's RK4 steps).
    pub steps_per_interval: usize,
    /// RK4 steps per sample interval: the closed loop of a strong
    /// feedback can be too fast for one.
    pub substeps: usize,
    /// β: tubes are inflated to `(1 + β) Q` before they are bounded.
    pub inflation: f64,
    /// The diagonal weight W of the trace rule (NS).
    pub trace_weights: Vec<f64>,
    /// Bounds of λ and κ: the trace rule's λ grows like `1/√tr Q` on a
    /// small tube, and a bounded rate keeps the explicit steps accurate.
    pub lambda: Bound,
    /// Bounds of κ.
    pub kappa: Bound,
    /// λ and κ per interval; `None`: the trace rule.
    pub rates: Option<Vec<(f64, f64)>>,
    /// The plan's node states (N + 1), to which the centre is moved back
    /// at every interval start ([`anchored`]); `None`: the centre runs on.
    pub anchors: Option<Vec<Vec<f64>>>,
}

/// Integrates the tube from `E(s0, Q0)` along `law`; `Err` if it diverges
/// (no longer finite and positive definite) or the bounder refuses it.
pub fn propagate<M: Model>(
    model: &M,
    settings: &Propagation,
    s0: &[f64],
    q0: &[f64],
    law: &[IntervalFeedback],
) -> Result<Tube, PropagationError> {
    let l = TubeLayout::of(model);
    let n = l.ns;
    if let Some(anchors) = &settings.anchors
        && (anchors.len() != law.len() + 1 || anchors.iter().any(|a| a.len() != n))
    {
        return Err(PropagationError::Anchors {
            expected: (law.len() + 1, n),
        });
    }
    let ones = vec![1.0; n];
    let mut ode = TubeOde::new(model, &settings.disturbance, &ones);
    let dt = settings.interval_time / settings.steps_per_interval as f64;
    let rk4 = Rk4 {
        steps: settings.substeps,
        h: dt / settings.substeps as f64,
    };
    let mut work = Rk4Work::with_dims(l.nx(), l.np());
    let mut x = s0.to_vec();
    x.resize(l.nx(), 0.0);
    pack(n, q0, &mut x[n..]);
    let mut tube = Tube {
        t: vec![0.0],
        q: vec![s0.to_vec()],
        shape: vec![q0.to_vec()],
        omega_n: Vec::new(),
        omega_c: Vec::new(),
        lambda: Vec::new(),
        kappa: Vec::new(),
        disturbance: settings.disturbance.clone(),
        substeps: settings.substeps,
        moves: Vec::new(),
        containment: 0.0,
    };
    let mut p = vec![0.0; l.np()];
    let mut next = vec![0.0; l.nx()];
    let mut full = vec![0.0; n * n];
    // The bounds of the last step's end, when they cover this step's start.
    let mut carried: Option<(Vec<f64>, Vec<f64>)> = None;
    // Each bound's search starts where the last one found its maxima.
    let mut memory = Maximisers::default();
    let end_inflation = (1.0 + settings.inflation) * (1.0 + CARRY) - 1.0;
    for (k, interval) in law.iter().enumerate() {
        if let Some(anchor) = settings
            .anchors
            .as_ref()
            .and_then(|a| a.get(k))
            .filter(|_| k > 0)
        {
            unpack(n, &x[n..], &mut full);
            let shape = anchored(&x[..n], &full, anchor, &settings.trace_weights);
            tube.moves.push(Move {
                interval: k,
                offset: anchor.iter().zip(&x[..n]).map(|(a, q)| a - q).collect(),
                shape: full.clone(),
            });
            x[..n].copy_from_slice(anchor);
            pack(n, &shape, &mut x[n..]);
            *tube.q.last_mut().expect("a sample") = anchor.clone();
            *tube.shape.last_mut().expect("a sample") = shape;
            carried = None;
        }
        p[..l.nv].copy_from_slice(&interval.v_ref);
        p[l.gain(0, 0)..l.lambda()].copy_from_slice(&interval.gain);
        for j in 0..settings.steps_per_interval {
            unpack(n, &x[n..], &mut full);
            let t = ((k * settings.steps_per_interval + j) as f64) * dt;
            let start = match carried.take() {
                Some(bounds) if !lost(&x[..n], &full) => bounds,
                _ => inflated_bounds(
                    model,
                    settings,
                    (&x[..n], &full),
                    settings.inflation,
                    t,
                    &mut memory,
                )?,
            };
            // Predictor with the start's bound, corrector with the larger of
            // the start's and the predicted end's.
            step(
                model, settings, k, &mut ode, &rk4, &mut work, &x, &mut p, &start.0, &mut next,
            );
            // Corrected again (at most CORRECTIONS times) while the end
            // leaves the inflated tube its bound was computed on.
            let mut bounds = start;
            let (mut lam, mut kap, mut contained) = (0.0, 0.0, f64::INFINITY);
            let mut last_end = None;
            for _ in 0..CORRECTIONS {
                unpack(n, &next[n..], &mut full);
                let predicted = full.clone();
                let end = inflated_bounds(
                    model,
                    settings,
                    (&next[..n], &full),
                    end_inflation,
                    t + dt,
                    &mut memory,
                )?;
                bounds = (max(&bounds.0, &end.0), max(&bounds.1, &end.1));
                (lam, kap) = step(
                    model, settings, k, &mut ode, &rk4, &mut work, &x, &mut p, &bounds.0, &mut next,
                );
                unpack(n, &next[n..], &mut full);
                contained = containment(&predicted, &full, settings.inflation);
                last_end = Some((predicted, end));
                if contained <= 1.0 {
                    break;
                }
            }
            // The corrector moves Q only (the centre's ODE has no Ω), so the
            // end's bounds cover the next start's inflated tube when the
            // corrected Q lies in (1 + CARRY) times the predicted one.
            if let Some((predicted, end)) = last_end
                && containment(&predicted, &full, CARRY) <= 1.0
            {
                carried = Some(end);
            }
            let omega = settings.bounder.omega(&bounds.0);
            tube.containment = tube.containment.max(contained);
            x.copy_from_slice(&next);
            unpack(n, &x[n..], &mut full);
            tube.t
                .push(((k * settings.steps_per_interval + j + 1) as f64) * dt);
            tube.q.push(x[..n].to_vec());
            tube.shape.push(full.clone());
            tube.omega_n.push(omega);
            tube.omega_c.push(bounds.1);
            tube.lambda.push(lam);
            tube.kappa.push(kap);
        }
    }
    let end = tube.t.len() - 1;
    if lost(&tube.q[end], &tube.shape[end]) {
        return Err(PropagationError::Diverged { t: tube.t[end] });
    }
    Ok(tube)
}

/// The shape of an ellipsoid centred at `anchor` that contains `E(q, Q)`:
/// `(1 + α) Q + (1 + 1/α) d dᵀ` with `d = anchor − q`, which holds
/// `E(0, Q) ⊕ [−d, d]` for every α > 0 (the Minkowski sum of two ellipsoids,
/// the segment a degenerate one); α = √(dᵀWd / tr(WQ)) minimises its
/// W-weighted trace. Moving the centre back onto the plan at each interval
/// start keeps a centre that integrates the model's own instability (the
/// centre runs open loop under v_ref, the plan was integrated on a coarser
/// grid) from drifting away over the whole horizon; the law restarts its
/// reference from the anchor, so the tube stays a tube of the law.
pub fn anchored(q: &[f64], shape: &[f64], anchor: &[f64], weights: &[f64]) -> Vec<f64> {
    let n = q.len();
    let d: Vec<f64> = anchor.iter().zip(q).map(|(a, b)| a - b).collect();
    if d.iter().all(|&di| di == 0.0) {
        return shape.to_vec();
    }
    // Any α > 0 is valid; where the weighted ratio is not (a zero weight
    // on the move, a zero trace), the unweighted one is.
    let ratio = |w: &dyn Fn(usize) -> f64| {
        let offset: f64 = (0..n).map(|i| w(i) * d[i] * d[i]).sum();
        let trace: f64 = (0..n).map(|i| w(i) * shape[i * n + i]).sum();
        (offset / trace).sqrt()
    };
    let alpha = Some(ratio(&|i| weights[i]))
        .filter(|a| a.is_finite() && *a > 0.0)
        .unwrap_or_else(|| ratio(&|_| 1.0));
    let mut out = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            out[i * n + j] = (1.0 + alpha) * shape[i * n + j] + (1.0 + 1.0 / alpha) * d[i] * d[j];
        }
    }
    out
}

/// A step's end is bounded on its predicted tube inflated by
/// `(1 + β)(1 + CARRY)`: the corrected end, a little larger than the
/// predicted one (its Ω is larger), then usually lies within `1 + CARRY`
/// of it, and the end's bounds serve as the next step's start bounds — one
/// bounder call per step instead of two, for bounds about `CARRY` larger
/// (a remainder grows like Q).
const CARRY: f64 = 0.02;

/// Corrector passes per step at most: the first suffices for a slowly
/// changing tube; a fast one (a strong feedback) may need more.
const CORRECTIONS: usize = 3;

/// One RK4 step of interval `k` from `x` with Ω from the row bounds `rows` and
/// λ, κ as the settings give them (written into `p`); returns (λ, κ).
#[allow(clippy::too_many_arguments)]
fn step<M: Model>(
    model: &M,
    settings: &Propagation,
    k: usize,
    ode: &mut TubeOde<'_, M>,
    rk4: &Rk4,
    work: &mut Rk4Work,
    x: &[f64],
    p: &mut [f64],
    rows: &[f64],
    next: &mut [f64],
) -> (f64, f64) {
    let l = ode.layout();
    let omega = settings.bounder.omega(rows);
    let (lam, kap) = match &settings.rates {
        Some(rates) => rates[k],
        None => trace_rule(model, settings, x, &omega),
    };
    p[l.lambda()] = lam;
    p[l.kappa()] = kap;
    ode.set_omega(&omega);
    rk4.integrate(ode, x, p, 1.0, next, None, work, |_, _, _| {});
    (lam, kap)
}

/// Why [`propagate`] gives no tube.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PropagationError {
    /// At time `t` (s) the tube's centre is not finite or its shape not
    /// finite and positive definite, which the tube ODE keeps it: the law
    /// does not hold the tube together (or the step is too long for it).
    #[error("the tube of the law diverges at t = {t:.3} s (Q not finite and positive definite)")]
    Diverged {
        /// The first time at which it is not finite.
        t: f64,
    },
    /// The bounder refused the tube it was given.
    #[error("the bounder failed on the tube: {0}")]
    Bound(#[from] BoundError),
    /// The anchors are not one state per node.
    #[error("the anchors must be {} states of length {}", .expected.0, .expected.1)]
    Anchors {
        /// Nodes and state length.
        expected: (usize, usize),
    },
}

/// Whether the tube `E(q, Q)` is lost: q not finite, or Q not finite and
/// positive definite.
fn lost(q: &[f64], shape: &[f64]) -> bool {
    let n = q.len();
    let finite = q.iter().chain(shape).all(|v| v.is_finite());
    !finite
        || nalgebra::DMatrix::from_row_slice(n, n, shape)
            .cholesky()
            .is_none()
}

/// Per-row bounds and Ω_c at `E(q, (1 + inflation) Q)`, the tube at time `t`.
fn inflated_bounds<M: Model>(
    model: &M,
    settings: &Propagation,
    (q, shape): (&[f64], &[f64]),
    inflation: f64,
    t: f64,
    memory: &mut Maximisers,
) -> Result<(Vec<f64>, Vec<f64>), PropagationError> {
    if lost(q, shape) {
        return Err(PropagationError::Diverged { t });
    }
    let grown: Vec<f64> = shape.iter().map(|v| v * (1.0 + inflation)).collect();
    let b = settings
        .bounder
        .bound_near(model, q, &grown, &settings.disturbance, memory)?;
    Ok((b.row_bounds, b.omega_c))
}

/// λ and κ of the weighted trace rule at tube state `x` (Q unscaled).
fn trace_rule<M: Model>(model: &M, settings: &Propagation, x: &[f64], omega: &[f64]) -> (f64, f64) {
    let (n, nw) = (model.ns(), model.nw());
    let w = &settings.trace_weights;
    let mut full = vec![0.0; n * n];
    unpack(n, &x[n..], &mut full);
    let mut b = vec![0.0; n * nw];
    model.jac_w(&x[..n], &vec![0.0; nw], &mut b);
    let qw = &settings.disturbance;
    let (mut tr_q, mut tr_b, mut tr_o) = (0.0, 0.0, 0.0);
    for i in 0..n {
        tr_q += w[i] * full[i * n + i];
        tr_o += w[i] * omega[i * n + i];
        for a in 0..nw {
            for c in 0..nw {
                tr_b += w[i] * b[i * nw + a] * qw[a * nw + c] * b[i * nw + c];
            }
        }
    }
    let (l, k) = (settings.lambda, settings.kappa);
    (
        (tr_b / tr_q).sqrt().clamp(l.0, l.1),
        (tr_o / tr_q).sqrt().clamp(k.0, k.1),
    )
}

fn max(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x.max(*y)).collect()
}

/// `λ_max(L⁻¹ Q L⁻ᵀ)` with `LLᵀ = (1 + β) P`: ≤ 1 iff `E(q, Q) ⊆ E(q, (1 + β) P)`
/// (same centre); ∞ if P is not positive definite.
pub fn containment(p: &[f64], q: &[f64], inflation: f64) -> f64 {
    let n = (p.len() as f64).sqrt() as usize;
    let p = nalgebra::DMatrix::from_row_slice(n, n, p) * (1.0 + inflation);
    let Some(c) = p.cholesky() else {
        return f64::INFINITY;
    };
    let l_inv = c
        .l()
        .try_inverse()
        .expect("a Cholesky factor is invertible");
    let m = &l_inv * nalgebra::DMatrix::from_row_slice(n, n, q) * l_inv.transpose();
    ((&m + m.transpose()) * 0.5).symmetric_eigenvalues().max()
}

#[cfg(test)]
mod tests {
    use super::anchored;
    use nalgebra::{DMatrix, DVector};
    use rand::{RngExt, SeedableRng};

    /// `E(q, Q)` lies in `E(anchor, anchored(…))`: the largest
    /// `(x − a)ᵀ P⁻¹ (x − a)` over the boundary of E(q, Q), searched by
    /// sampling and then by gradient ascent on the sphere from the best
    /// samples, is at most 1 — and reaches 1 to 10⁻³: the moved ellipsoid
    /// touches the old one, so no smaller scaling of it would hold it.
    #[test]
    fn the_moved_ellipsoid_contains_the_old_one() {
        let mut r = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let n = 3;
        for _ in 0..20 {
            let l = DMatrix::from_fn(n, n, |_, _| r.random_range(-1.0..1.0));
            let q_shape = &l * l.transpose() + DMatrix::identity(n, n) * 0.05;
            let q: Vec<f64> = (0..n).map(|_| r.random_range(-1.0..1.0)).collect();
            let scale = r.random_range(0.01..2.0);
            let anchor: Vec<f64> = q
                .iter()
                .map(|x| x + scale * r.random_range(-1.0..1.0))
                .collect();
            let weights: Vec<f64> = (0..n).map(|_| r.random_range(0.5..2.0)).collect();
            let p = anchored(&q, q_shape.as_slice(), &anchor, &weights);
            let p_inv = DMatrix::from_row_slice(n, n, &p).try_inverse().unwrap();
            let chol = q_shape.clone().cholesky().unwrap().l();
            let d = DVector::from_fn(n, |i, _| anchor[i] - q[i]);
            let value = |u: &DVector<f64>| {
                let e = &chol * u - &d;
                (e.transpose() * &p_inv * &e)[0]
            };
            let mut starts: Vec<(f64, DVector<f64>)> = (0..5000)
                .map(|_| {
                    let u = DVector::from_fn(n, |_, _| r.random_range(-1.0..1.0)).normalize();
                    (value(&u), u)
                })
                .collect();
            starts.sort_by(|a, b| b.0.total_cmp(&a.0));
            let mut worst: f64 = 0.0;
            for (_, mut u) in starts.into_iter().take(10) {
                for _ in 0..200 {
                    let grad = chol.transpose() * &p_inv * (&chol * &u - &d) * 2.0;
                    u = (&u + grad * 0.05).normalize();
                }
                worst = worst.max(value(&u));
            }
            assert!(worst <= 1.0 + 1e-12, "a point of E(q, Q) outside: {worst}");
            assert!(worst > 0.999, "the moved ellipsoid is loose: {worst}");
        }
    }
}
