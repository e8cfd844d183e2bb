//! A tube's rows between its samples.
//!
//! The robust OCP and the checks of a tube impose every row at the tube's
//! samples. Between two samples the centre moves on, and where it turns
//! fast (θ₃ reversing at its bound with |θ̈₃| ≈ 10³ rad/s² on the case
//! study) a row rises above its values at both samples: a state on the
//! tube's edge then crosses a bound that the samples hold.
//!
//! A row is `r(t) = g(q(t)) + e(t)`: g its centre part (`±qᵢ`, or a
//! constraint piece c), e its tube part (`√Qᵢᵢ`, or `√(∇cᵀQ∇c)`). Each
//! step is integrated again from its sample by RK4 in [`PARTS`] parts (or
//! in the tube's own substeps, if more), on the tube ODE with the step's
//! own data (its law, Ω_n, λ, κ), which gives q and Q at the parts' ends.
//! On each part g is the cubic Hermite of its values and rates
//! (`ġ = ∇g · q̇`) at the part's ends, whose maximum is found exactly. e is the square root of a quadratic form in Q, which
//! is close to linear in t on a part; the square root of a linear function
//! exceeds its chord by at most `(e₁ − e₀)²/(4(e₀ + e₁))`, so e is taken as
//! its chord plus that. The *rise* of a row over a step is
//! `max r − max(r(t_j), r(t_{j+1})) ≥ 0`, and each sample takes the larger
//! rise of the two steps it bounds: a row that holds at both samples of a
//! step, tightened by its rise, holds in between — to the accuracy of the
//! Hermite, of RK4 on the parts and of e's chord (which assumes the form
//! linear in t on a part; the gap is added at the parts' ends too, a small
//! excess). A point that is not finite makes the rise infinite.
//!
//! Q between the samples is not linear: where the tube contracts fast
//! (towards `Q_T`, at the end of the maneuver) a linear Q misses the rise
//! of a tube part by 10⁻⁴ of its row's range. The Hermite error on a part
//! of length Δ is `Δ⁴ max|g⁗|/384`: on the case study's sharpest turn
//! (|θ̈₃| ≈ 10³ rad/s² reversing within one 8 ms step) one part per step
//! leaves errors of about 10⁻⁴ rad, [`PARTS`] parts about 10⁻⁸.

use super::ode::{TubeLayout, TubeOde};
use super::packed::{pack, unpack};
use super::propagate::{IntervalFeedback, Tube};
use super::support::support;
use crate::Model;
use crate::rk4::{IntervalOde, NominalOde, Rk4, Rk4Work};

/// RK4 parts per step of the tube: 8 makes the Hermite error 8⁴ = 4096
/// times smaller than over the whole step.
pub const PARTS: usize = 8;

/// Per sample, how much each row rises between that sample and its
/// neighbours above its values at the samples (≥ 0; the rows' units).
#[derive(Clone, Debug, PartialEq)]
pub struct Rise {
    /// Per sample, per state: the larger of the rises of `qᵢ + √Qᵢᵢ` and
    /// `−qᵢ + √Qᵢᵢ` (the rows of both of its bounds).
    pub states: Vec<Vec<f64>>,
    /// Per sample, per constraint piece: the rise of `c(q) + √(∇cᵀQ∇c)`.
    pub pieces: Vec<Vec<f64>>,
}

/// The rise of every row of `tube` (the tube of `law`, the same number of
/// samples in each of its intervals) between its samples.
pub fn rise<M: Model>(model: &M, tube: &Tube, law: &[IntervalFeedback]) -> Rise {
    let (ns, nc) = (model.ns(), model.piece_names().len());
    let samples = tube.q.len();
    let mut rise = Rise {
        states: vec![vec![0.0; ns]; samples],
        pieces: vec![vec![0.0; nc]; samples],
    };
    let steps = (samples - 1) / law.len().max(1);
    assert_eq!(
        steps * law.len(),
        samples - 1,
        "one interval of the law per {steps} steps"
    );
    let mut along = TubeRows::new(model, &tube.disturbance);
    for j in 0..samples - 1 {
        let step = along.step_rise(tube, j, &law[j / steps]);
        for at in [j, j + 1] {
            for i in 0..ns {
                rise.states[at][i] = rise.states[at][i].max(step.states[i]);
            }
            for i in 0..nc {
                rise.pieces[at][i] = rise.pieces[at][i].max(step.pieces[i]);
            }
        }
    }
    rise
}

/// The rows along a tube: their parts at an instant, and the rise of a
/// step.
struct TubeRows<'m, M: Model> {
    model: &'m M,
    layout: TubeLayout,
    ode: TubeOde<'m, M>,
    centre: NominalOde<'m, M>,
    work: Rk4Work,
    w0: Vec<f64>,
    jac: Vec<f64>,
}

/// Every row at one instant, the states' rows as `[+qᵢ, −qᵢ]` pairs, then
/// the pieces.
struct RowsAt {
    /// Centre parts g.
    centre: Vec<f64>,
    /// Their rates ġ.
    rate: Vec<f64>,
    /// Tube parts e.
    tube: Vec<f64>,
}

/// The rise of one step, per state (larger of both bounds) and per piece.
struct StepRise {
    states: Vec<f64>,
    pieces: Vec<f64>,
}

impl<'m, M: Model> TubeRows<'m, M> {
    fn new(model: &'m M, disturbance: &[f64]) -> Self {
        let layout = TubeLayout::of(model);
        TubeRows {
            model,
            layout,
            ode: TubeOde::new(model, disturbance, &vec![1.0; model.ns()]),
            centre: NominalOde::new(model),
            work: Rk4Work::with_dims(layout.nx(), layout.np()),
            w0: vec![0.0; model.nw()],
            jac: vec![0.0; model.piece_names().len() * model.ns()],
        }
    }

    /// The rise of step j of `tube` under `interval`, its interval of the law.
    fn step_rise(&mut self, tube: &Tube, j: usize, interval: &IntervalFeedback) -> StepRise {
        let (l, ns, nc) = (self.layout, self.model.ns(), self.model.piece_names().len());
        let dt = tube.t[j + 1] - tube.t[j];
        let mut p = vec![0.0; l.np()];
        p[..l.nv].copy_from_slice(&interval.v_ref);
        p[l.gain(0, 0)..l.lambda()].copy_from_slice(&interval.gain);
        p[l.lambda()] = tube.lambda[j];
        p[l.kappa()] = tube.kappa[j];
        self.ode.set_omega(&tube.omega_n[j]);
        let mut x = tube.q[j].clone();
        x.resize(l.nx(), 0.0);
        pack(ns, &tube.shape[j], &mut x[ns..]);
        let parts = PARTS.max(tube.substeps);
        let rk4 = Rk4 {
            steps: parts,
            h: dt / parts as f64,
        };
        let mut points = vec![x.clone()];
        let mut end = vec![0.0; l.nx()];
        rk4.integrate(
            &mut self.ode,
            &x,
            &p,
            1.0,
            &mut end,
            None,
            &mut self.work,
            |_, x, _| points.push(x.to_vec()),
        );
        let at: Vec<RowsAt> = points
            .iter()
            .map(|x| self.rows_at(x, &interval.v_ref))
            .collect();
        let h = rk4.h;
        let value = |x: &RowsAt, r: usize| x.centre[r] + x.tube[r];
        let rise: Vec<f64> = (0..2 * ns + nc)
            .map(|r| {
                let ends = value(&at[0], r).max(value(&at[at.len() - 1], r));
                let tops: Vec<f64> = (at.windows(2))
                    .map(|w| part_max(&w[0], &w[1], r, h))
                    .collect();
                if !ends.is_finite() || tops.iter().any(|t| !t.is_finite()) {
                    return f64::INFINITY;
                }
                let top = tops.into_iter().fold(f64::NEG_INFINITY, f64::max);
                (top - ends).max(0.0)
            })
            .collect();
        StepRise {
            states: (0..ns).map(|i| rise[2 * i].max(rise[2 * i + 1])).collect(),
            pieces: rise[2 * ns..].to_vec(),
        }
    }

    /// The rows at tube point x = (q, Q packed) under control v.
    fn rows_at(&mut self, x: &[f64], v: &[f64]) -> RowsAt {
        let (ns, nc) = (self.model.ns(), self.model.piece_names().len());
        let q = &x[..ns];
        let mut shape = vec![0.0; ns * ns];
        unpack(ns, &x[ns..], &mut shape);
        let mut qdot = vec![0.0; ns];
        self.centre.rate(q, v, &mut qdot);
        let rows = 2 * ns + nc;
        let mut at = RowsAt {
            centre: Vec::with_capacity(rows),
            rate: Vec::with_capacity(rows),
            tube: Vec::with_capacity(rows),
        };
        for i in 0..ns {
            let root = shape[i * ns + i].max(0.0).sqrt();
            at.centre.extend([q[i], -q[i]]);
            at.rate.extend([qdot[i], -qdot[i]]);
            at.tube.extend([root, root]);
        }
        let mut c = vec![0.0; nc];
        self.model.constraints(q, &self.w0, &mut c);
        self.model.constraint_jac(q, &self.w0, &mut self.jac);
        for (i, ci) in c.iter().enumerate() {
            let g = &self.jac[i * ns..(i + 1) * ns];
            at.centre.push(*ci);
            at.rate.push(g.iter().zip(&qdot).map(|(g, d)| g * d).sum());
            at.tube.push(support(&shape, g));
        }
        at
    }
}

/// The largest value of row r over a part of length `dt` from `a` to `b`:
/// the cubic Hermite of its centre part plus its tube part (its chord
/// and the chord's largest gap to a square root).
fn part_max(a: &RowsAt, b: &RowsAt, r: usize, dt: f64) -> f64 {
    // Over s ∈ [0, 1], the Hermite of (g₀, g₁, d₀ = ġ₀dt, d₁ = ġ₁dt) is
    // g₀ + d₀s + βs² + αs³; the tube part adds e₀ + (e₁ − e₀)s.
    let (g0, g1) = (a.centre[r], b.centre[r]);
    let (d0, d1) = (a.rate[r] * dt, b.rate[r] * dt);
    let (e0, e1) = (a.tube[r], b.tube[r]);
    let c0 = g0 + e0;
    let c1 = d0 + (e1 - e0);
    let beta = 3.0 * (g1 - g0) - 2.0 * d0 - d1;
    let alpha = 2.0 * (g0 - g1) + d0 + d1;
    let p = |s: f64| c0 + s * (c1 + s * (beta + s * alpha));
    // p'(s) = 3αs² + 2βs + c₁.
    let inside = quadratic_roots(3.0 * alpha, 2.0 * beta, c1)
        .into_iter()
        .flatten()
        .filter(|s| *s > 0.0 && *s < 1.0);
    let gap = if e0 + e1 > 0.0 {
        (e1 - e0).powi(2) / (4.0 * (e0 + e1))
    } else {
        0.0
    };
    inside.map(p).fold(p(0.0).max(p(1.0)), f64::max) + gap
}

/// The real roots of `a s² + b s + c` (a linear one if a is negligible).
fn quadratic_roots(a: f64, b: f64, c: f64) -> [Option<f64>; 2] {
    let scale = a.abs().max(b.abs()).max(c.abs());
    if scale == 0.0 {
        return [None, None];
    }
    if a.abs() <= 1e-12 * scale {
        return [(b != 0.0).then(|| -c / b), None];
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return [None, None];
    }
    // The root of larger magnitude first, the other from the product c/a
    // (no cancellation).
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    let r1 = q / a;
    let r2 = if q != 0.0 { c / q } else { r1 };
    [Some(r1), Some(r2)]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(centre: f64, rate: f64, tube: f64) -> RowsAt {
        RowsAt {
            centre: vec![centre],
            rate: vec![rate],
            tube: vec![tube],
        }
    }

    /// The largest value over [0, 2] of `g(t) + e(t)`, by a dense grid.
    fn dense_max(g: impl Fn(f64) -> f64, e: impl Fn(f64) -> f64) -> f64 {
        (0..=200_000)
            .map(|k| 2.0 * k as f64 / 200_000.0)
            .map(|t| g(t) + e(t))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// A cubic is its own Hermite: with a constant tube part the part's
    /// maximum is the cubic's; with the square root of a linear function,
    /// it is above the true maximum by no more than the chord's gap.
    #[test]
    fn the_maximum_of_a_part_is_that_of_the_cubic_it_interpolates() {
        // g(t) = 1 + 2t − 1.5t² + 0.2t³ on [0, 2] (a maximum near 0.79).
        let g = |t: f64| 1.0 + 2.0 * t - 1.5 * t * t + 0.2 * t.powi(3);
        let dg = |t: f64| 2.0 - 3.0 * t + 0.6 * t * t;
        let at = |e: &dyn Fn(f64) -> f64, t: f64| rows(g(t), dg(t), e(t));

        let flat = |_: f64| 0.1;
        let found = part_max(&at(&flat, 0.0), &at(&flat, 2.0), 0, 2.0);
        let dense = dense_max(g, flat);
        assert!((found - dense).abs() < 1e-9, "{found} vs {dense}");
        assert!(found > (g(0.0) + 0.1).max(g(2.0) + 0.1) + 0.5);

        // e from 0.1 to 0.3, the square root of 0.01 + 0.04t.
        let root = |t: f64| (0.01 + 0.04 * t).sqrt();
        let found = part_max(&at(&root, 0.0), &at(&root, 2.0), 0, 2.0);
        let dense = dense_max(g, root);
        let gap = 0.2f64.powi(2) / (4.0 * 0.4);
        assert!(
            dense <= found && found <= dense + gap,
            "{found} vs {dense} (+{gap})"
        );
    }

    #[test]
    fn quadratic_roots_are_roots() {
        for (a, b, c) in [
            (1.0, -3.0, 2.0),
            (1e-9, 1.0, -0.5),
            (2.0, 1e8, 1.0),
            (1.0, 0.0, -4.0),
        ] {
            for s in quadratic_roots(a, b, c).into_iter().flatten() {
                let v = a * s * s + b * s + c;
                assert!(
                    v.abs() <= 1e-9 * (b * s).abs().max(c.abs()),
                    "{a} {b} {c}: {s} gives {v}"
                );
            }
        }
        assert_eq!(quadratic_roots(1.0, 0.0, 1.0), [None, None]);
    }
}
