//! A tube's rows between its samples ([`vitrum::tube::between`]), on the
//! case study's robust tube: a tube of the same law integrated eight times
//! more finely, searched between its own samples by golden section for the
//! largest value of every row the OCP imposes, never exceeds the rows at the coarse
//! samples tightened by their rises — and without the rises it does, so the
//! rises are needed here and the check can fail. Both tubes follow the
//! law with the same λ, κ; the finer one's Ω, bounded on shorter steps, is
//! no larger, so it is a tube inside the coarse one to the integrators'
//! accuracy.

mod common;

use vitrum::Model;
use vitrum::tube::between::rise;
use vitrum::tube::propagate::{Propagation, Tube, propagate};
use vitrum_models::YoubotGlass;

/// How much finer the reference tube is.
const FINER: usize = 8;

/// Every row's centre part g and tube part e at centre q with shape Q:
/// `[+qᵢ, −qᵢ]` per state, then the pieces.
fn rows(model: &YoubotGlass, q: &[f64], shape: &[f64]) -> Vec<f64> {
    let (ns, nc) = (YoubotGlass::NS, model.piece_names().len());
    let w0 = [0.0; YoubotGlass::NW];
    let mut out = Vec::with_capacity(2 * ns + nc);
    for i in 0..ns {
        let root = shape[i * ns + i].max(0.0).sqrt();
        out.extend([q[i] + root, -q[i] + root]);
    }
    let mut c = vec![0.0; nc];
    let mut jac = vec![0.0; nc * ns];
    model.constraints(q, &w0, &mut c);
    model.constraint_jac(q, &w0, &mut jac);
    for (i, ci) in c.iter().enumerate() {
        let g = &jac[i * ns..(i + 1) * ns];
        let quad: f64 = (0..ns)
            .map(|a| g[a] * (0..ns).map(|b| shape[a * ns + b] * g[b]).sum::<f64>())
            .sum();
        out.push(ci + quad.max(0.0).sqrt());
    }
    out
}

/// The centre from `q` after `dt` under control `v` (one RK4 step: `dt` is
/// at most a fine step, 1 ms).
fn centre_after(model: &YoubotGlass, q: &[f64], v: &[f64], dt: f64) -> Vec<f64> {
    let ns = YoubotGlass::NS;
    let w0 = [0.0; YoubotGlass::NW];
    let rate = |x: &[f64]| {
        let mut out = vec![0.0; ns];
        model.dynamics(x, &w0, &mut out);
        for (o, vi) in out[ns - v.len()..].iter_mut().zip(v) {
            *o += vi;
        }
        out
    };
    let axpy =
        |a: f64, k: &[f64]| -> Vec<f64> { q.iter().zip(k).map(|(x, k)| x + a * k).collect() };
    let k1 = rate(q);
    let k2 = rate(&axpy(0.5 * dt, &k1));
    let k3 = rate(&axpy(0.5 * dt, &k2));
    let k4 = rate(&axpy(dt, &k3));
    (0..ns)
        .map(|i| q[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
        .collect()
}

/// The largest value of row r over the fine interval from sample f of
/// `fine`, by golden section on t (the centre integrated from the sample,
/// Q linear between the fine samples), started at the better end.
fn interval_max(model: &YoubotGlass, fine: &Tube, f: usize, v: &[f64], r: usize) -> f64 {
    let dt = fine.t[f + 1] - fine.t[f];
    let at = |t: f64| {
        let q = centre_after(model, &fine.q[f], v, t);
        let a = t / dt;
        let shape: Vec<f64> = (fine.shape[f].iter().zip(&fine.shape[f + 1]))
            .map(|(x, y)| (1.0 - a) * x + a * y)
            .collect();
        rows(model, &q, &shape)[r]
    };
    let (mut a, mut b) = (0.0, dt);
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    let mut best = at(a).max(at(b));
    for _ in 0..40 {
        let (x1, x2) = (b - ratio * (b - a), a + ratio * (b - a));
        let (v1, v2) = (at(x1), at(x2));
        best = best.max(v1).max(v2);
        if v1 > v2 {
            b = x2;
        } else {
            a = x1;
        }
    }
    best
}

#[test]
fn a_finer_tube_holds_the_rows_that_the_samples_hold_with_their_rises() {
    let (model, spec, settings, solved) = common::case_study_tube();
    let first = solved.tube.unwrap();
    let law = &solved.law;
    let steps = spec.steps_per_interval;
    // Both tubes with the first one's λ, κ per interval, so that they follow
    // one ODE and differ only by their steps (and Ω, bounded on each step:
    // no larger on the finer steps).
    let mean =
        |v: &[f64], k: usize| v[k * steps..(k + 1) * steps].iter().sum::<f64>() / steps as f64;
    let rates: Vec<(f64, f64)> = (0..spec.intervals)
        .map(|k| (mean(&first.lambda, k), mean(&first.kappa, k)))
        .collect();
    let tube_of = |steps_per_interval: usize, substeps: usize| {
        let propagation = Propagation {
            bounder: settings.bounder,
            disturbance: settings.disturbance.clone(),
            interval_time: solved.nominal.time / spec.intervals as f64,
            steps_per_interval,
            substeps,
            inflation: settings.inflation,
            trace_weights: settings.trace_weights.clone(),
            lambda: settings.lambda,
            kappa: settings.kappa,
            rates: Some(rates.clone()),
            anchors: None,
        };
        propagate(
            &model,
            &propagation,
            &first.q[0],
            &settings.initial_shape,
            law,
        )
        .unwrap()
    };
    let tube = tube_of(steps, settings.substeps);
    let fine = tube_of(FINER * steps, settings.substeps.div_ceil(FINER));
    let rises = rise(&model, &tube, law);
    assert!(
        tube.containment <= 1.0 && fine.containment <= 1.0,
        "both tubes hold their Ω"
    );
    assert_eq!(fine.q.len(), FINER * (tube.q.len() - 1) + 1);

    let (ns, nc) = (YoubotGlass::NS, model.piece_names().len());
    // Each row's unit of tolerance: 1 µrad (and its rates' and torques'
    // units) for a state, 1 mPa for a strain piece. The two tubes differ
    // by their integration (RK4 steps of T/1000 and T/1600: 0.84 and
    // 0.53 ms) and by Ω, bounded on steps of different lengths.
    let unit = |r: usize| if r < 2 * ns { 1e-6 } else { 1e-3 };
    let (mut worst_with, mut worst_without) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    let mut largest_rise: f64 = 0.0;
    // The rows the OCP imposes: bounded sides of states (θ̇ is unbounded
    // here), every piece.
    let bounds = spec.state_bounds();
    let imposed = |r: usize| {
        r >= 2 * ns || {
            let (lo, hi) = bounds[r / 2];
            if r.is_multiple_of(2) {
                hi.is_finite()
            } else {
                lo.is_finite()
            }
        }
    };
    let coarse: Vec<Vec<f64>> = (tube.q.iter().zip(&tube.shape))
        .map(|(q, s)| rows(&model, q, s))
        .collect();
    for j in 0..tube.q.len() - 1 {
        let v = &law[j / steps].v_ref;
        let rise_at = |sample: usize, r: usize| {
            if r < 2 * ns {
                rises.states[sample][r / 2]
            } else {
                rises.pieces[sample][r - 2 * ns]
            }
        };
        for r in (0..2 * ns + nc).filter(|&r| imposed(r)) {
            let ends = coarse[j][r].max(coarse[j + 1][r]);
            let tightened =
                (coarse[j][r] + rise_at(j, r)).max(coarse[j + 1][r] + rise_at(j + 1, r));
            largest_rise = largest_rise.max(rise_at(j, r) / unit(r));
            let top = (FINER * j..FINER * (j + 1))
                .map(|f| interval_max(&model, &fine, f, v, r))
                .fold(f64::NEG_INFINITY, f64::max);
            worst_with = worst_with.max((top - tightened) / unit(r));
            worst_without = worst_without.max((top - ends) / unit(r));
        }
    }
    eprintln!(
        "largest rise {largest_rise:.1} units; the finer tube's largest row above the samples: \
         {worst_without:.1} units without the rises, {worst_with:.2} with them"
    );
    assert!(
        worst_with <= 1.0,
        "{worst_with} units above the tightened samples"
    );
    assert!(
        worst_without > 100.0,
        "the rises do not matter on this tube ({worst_without} units)"
    );
    // Not far above what the finer tube shows: it is a little smaller (Ω
    // bounded on shorter steps; 54 Pa of the strain's tube part where its
    // rise is largest), so it rises less than the tube the rises are for.
    assert!(
        largest_rise <= 2.0 * worst_without,
        "rises of {largest_rise} units where the finer tube shows {worst_without}"
    );
}
