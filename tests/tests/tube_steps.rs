//! Every step of a propagated tube ([`vitrum::tube::propagate`]) uses a
//! bound Ω that covers the tube at the step's start inflated by `1 + β`, as
//! the predictor–corrector requires, also where the start's bounds are
//! carried over from the previous step's end: on the case study's robust
//! tube, each step's Ω_n and Ω_c are no smaller than those the bounder
//! gives afresh at the inflated start, by a search wider than its own
//! (3 eigenvector and 6 random starts, 60 steps) and without the maximisers
//! of the step before, from which the tube's own search starts
//! ([`vitrum::tube::bounder::Maximisers`]); up to the searches finding
//! slightly different local maxima. The remembered searches themselves,
//! run along the tube's samples, find the wide search's bounds to 1 %
//! (a start from the remembered maximiser alone does not:
//! bench/README.md, "Remembered maximisers").

mod common;

use vitrum::tube::bounder::{Bounder, Bounds, Maximisers, OptimisedSettings};

#[test]
fn every_step_is_bounded_on_a_tube_that_covers_its_inflated_start() {
    let (model, _, settings, solved) = common::case_study_tube();
    let tube = solved.tube.unwrap();
    let n = tube.q[0].len();
    let Bounder::Optimised(own) = settings.bounder else {
        panic!("the case study's bounder is the optimised one");
    };
    let wide = Bounder::Optimised(OptimisedSettings {
        eigen_starts: 3,
        random_starts: 6,
        iterations: 60,
        min_gain: 0.0,
        ..own
    });
    // Ω_n's diagonal and Ω_c, for the step's Ω against a fresh one.
    let omega = |omega_n: &[f64], omega_c: &[f64]| -> Vec<f64> {
        let diagonal = (0..n).map(|i| omega_n[i * n + i]);
        diagonal.chain(omega_c.iter().copied()).collect()
    };
    // The row bounds and Ω_c, for one search against another.
    let rows = |b: &Bounds| -> Vec<f64> { [&b.row_bounds[..], &b.omega_c[..]].concat() };
    // The pairs (a, b) of two such lists where b > 0.
    let positive = |a: Vec<f64>, b: Vec<f64>| -> Vec<(f64, f64)> {
        a.into_iter().zip(b).filter(|(_, b)| *b > 0.0).collect()
    };
    let mut memory = Maximisers::default();
    let (mut short, mut remembered): (f64, f64) = (f64::NEG_INFINITY, f64::INFINITY);
    for j in 0..tube.q.len() {
        let grown: Vec<f64> = (tube.shape[j].iter())
            .map(|v| v * (1.0 + settings.inflation))
            .collect();
        let bound = |b: Bounder, memory: &mut Maximisers| {
            (b.bound_near(&model, &tube.q[j], &grown, &settings.disturbance, memory)).unwrap()
        };
        let fresh = bound(wide, &mut Maximisers::default());
        // Step j starts at sample j (the last sample starts none).
        if let (Some(omega_n), Some(omega_c)) = (tube.omega_n.get(j), tube.omega_c.get(j)) {
            let used = omega(omega_n, omega_c);
            for (used, fresh) in positive(used, omega(&fresh.omega_n, &fresh.omega_c)) {
                short = short.max((fresh - used) / fresh);
            }
        }
        let searched = bound(settings.bounder, &mut memory);
        for (found, fresh) in positive(rows(&searched), rows(&fresh)) {
            remembered = remembered.min(found / fresh);
        }
    }
    eprintln!(
        "largest shortfall of a step's Ω against its start's: {short:.2e} (relative); \
         remembered searches against the wide one: {remembered:.6} at worst"
    );
    assert!(
        short <= 1e-3,
        "a step's Ω is {short:.2e} short of its start's"
    );
    assert!(
        remembered >= 0.99,
        "a remembered search found {remembered:.4} of the wide search's bound"
    );
}
