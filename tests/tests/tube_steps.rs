//! Every step of a propagated tube ([`vitrum::tube::propagate`]) uses a
//! bound Ω that covers the tube at the step's start inflated by `1 + β`, as
//! the predictor–corrector requires, also where the start's bounds are
//! carried over from the previous step's end: on the case study's robust
//! tube, each step's Ω_n and Ω_c are no smaller than those the bounder
//! gives afresh at the inflated start, by a search wider than its own
//! (3 eigenvector and 6 random starts, 60 steps) and without the maximisers
//! of the step before, from which the tube's own search starts
//! ([`vitrum::tube::bounder::Maximisers`]); up to the searches finding
//! slightly different local maxima.

mod common;

use vitrum::tube::bounder::{Bounder, OptimisedSettings};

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
    let mut worst: f64 = f64::NEG_INFINITY;
    // Step 0 starts from a fresh bound; the others may carry theirs.
    for j in 1..tube.omega_n.len() {
        let grown: Vec<f64> = (tube.shape[j].iter())
            .map(|v| v * (1.0 + settings.inflation))
            .collect();
        let fresh = wide
            .bound(&model, &tube.q[j], &grown, &settings.disturbance)
            .unwrap();
        // The used bound less the fresh one, relative to the fresh one.
        let short = |used: f64, fresh: f64| (fresh - used) / fresh.abs().max(1e-300);
        for i in 0..n {
            let k = i * n + i;
            if fresh.omega_n[k] > 0.0 {
                worst = worst.max(short(tube.omega_n[j][k], fresh.omega_n[k]));
            }
        }
        for (used, fresh) in tube.omega_c[j].iter().zip(&fresh.omega_c) {
            if *fresh > 0.0 {
                worst = worst.max(short(*used, *fresh));
            }
        }
    }
    // 0 where a step's start was bounded afresh and dominates a row.
    eprintln!("largest shortfall of a step's Ω against its start's: {worst:.2e} (relative)");
    assert!(
        worst <= 1e-3,
        "a step's Ω is {worst:.2e} short of its start's"
    );
}
