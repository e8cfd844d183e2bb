//! Theorem 1 by Monte Carlo: the tube integrated along a feedback law along
//! the case study's nominal optimum contains every trajectory of the
//! nonlinear plant under that law for w(t) ∈ W — uniform in W and piecewise
//! constant at several switching rates, on the boundary of W, and a greedy
//! adversary that pushes the state outwards through the tube's boundary as
//! fast as W allows.

mod common;

use common::rng;
use nalgebra::{DMatrix, DVector};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use vitrum::Model;
use vitrum::ocp::{PathConstraints, solve_nominal};
use vitrum::scenario::Scenario;
use vitrum::sqp::{SqpSettings, SqpStatus};
use vitrum::tube::bounder::{Bounder, OptimisedSettings};
use vitrum::tube::lqr::{LqrWeights, lqr_gains};
use vitrum::tube::propagate::{FeedbackPiece, Propagation, Tube, propagate};
use vitrum_models::YoubotGlass;

/// Q_w = QW · I: a hundredth of the paper's, at which this fixed law's tube stays bounded.
const QW: f64 = 0.0025;

/// The case study's nominal optimum: its controls, T and its states after
/// every RK4 step.
fn nominal(m: &mut YoubotGlass) -> (Vec<Vec<f64>>, f64, Vec<Vec<f64>>) {
    let scenario =
        Scenario::from_toml_str(vitrum_models::YOUBOT_GLASS_SCENARIO, "youbot_glass.toml").unwrap();
    let mut spec = scenario.resolve(m).unwrap();
    spec.path_constraints = PathConstraints::Nodes;
    let sol = solve_nominal(m, spec, None, &SqpSettings::default(), 1, |_| {});
    assert_eq!(sol.status, SqpStatus::Solved, "{}", sol.message);
    (sol.node_v, sol.time, sol.fine.s)
}

/// How the disturbance of one run is drawn.
#[derive(Clone, Copy, Debug)]
enum Noise {
    /// Uniform in W, redrawn every `switch` tube steps.
    Uniform { switch: usize },
    /// On the boundary of W, redrawn every `switch` steps.
    Boundary { switch: usize },
    /// On the boundary of W, along `Q_w Bᵀ Q⁻¹ (s − q)`: the direction that
    /// increases `(s − q)ᵀ Q⁻¹ (s − q)` fastest.
    Greedy,
}

fn on_boundary(r: &mut ChaCha8Rng) -> [f64; 3] {
    loop {
        let v = [0, 1, 2].map(|_| r.random_range(-1.0..1.0));
        let norm = v.iter().map(|x: &f64| x * x).sum::<f64>().sqrt();
        if norm > 1e-3 && norm <= 1.0 {
            return v.map(|x| QW.sqrt() * x / norm);
        }
    }
}

fn in_ellipsoid(r: &mut ChaCha8Rng) -> [f64; 3] {
    loop {
        let v = [0, 1, 2].map(|_| r.random_range(-1.0..1.0));
        if v.iter().map(|x: &f64| x * x).sum::<f64>() <= 1.0 {
            return v.map(|x| QW.sqrt() * x);
        }
    }
}

/// Simulates the plant under the tube's law from a point of `E(s₀, Q₀)`
/// with RK4 at the tube's steps and returns the largest
/// `(s − q)ᵀ Q⁻¹ (s − q)` over the tube's samples.
fn worst_excursion(
    m: &YoubotGlass,
    tube: &Tube,
    law: &[FeedbackPiece],
    steps_per_piece: usize,
    noise: Noise,
    r: &mut ChaCha8Rng,
) -> f64 {
    let n = YoubotGlass::NS;
    let inverses: Vec<DMatrix<f64>> = tube
        .shape
        .iter()
        .map(|q| DMatrix::from_row_slice(n, n, q).try_inverse().unwrap())
        .collect();
    let mut s = tube.q[0].clone();
    let mut centre = tube.q[0].clone();
    let mut w = [0.0; 3];
    let mut worst: f64 = 0.0;
    for j in 0..tube.t.len() - 1 {
        let piece = &law[j / steps_per_piece];
        let e = DVector::from_iterator(n, s.iter().zip(&tube.q[j]).map(|(a, b)| a - b));
        w = match noise {
            Noise::Uniform { switch } if j % switch == 0 => in_ellipsoid(r),
            Noise::Boundary { switch } if j % switch == 0 => on_boundary(r),
            Noise::Greedy => {
                // B = [I; 0; 0]: Q_w Bᵀ Q⁻¹ e is Q_w times the θ rows of Q⁻¹e.
                let g = &inverses[j] * &e;
                let d = [g[0], g[1], g[2]];
                let norm = d.iter().map(|x| x * x).sum::<f64>().sqrt();
                if norm > 0.0 {
                    d.map(|x| QW.sqrt() * x / norm)
                } else {
                    on_boundary(r)
                }
            }
            _ => w,
        };
        let dt = tube.t[j + 1] - tube.t[j];
        // The plant and the tube's centre together, y = (s, q), so that the
        // feedback sees q at the same RK4 stages: with w = 0, s ≡ q.
        let rate = |y: &[f64]| -> Vec<f64> {
            let (x, q) = y.split_at(n);
            let (mut fs, mut fq) = (vec![0.0; n], vec![0.0; n]);
            m.dynamics(x, &w, &mut fs);
            m.dynamics(q, &[0.0; 3], &mut fq);
            for i in 0..3 {
                let fb: f64 = (0..n).map(|c| piece.gain[i * n + c] * (x[c] - q[c])).sum();
                fs[6 + i] += piece.v_ref[i] + fb;
                fq[6 + i] += piece.v_ref[i];
            }
            fs.extend(fq);
            fs
        };
        let add = |x: &[f64], k: &[f64], h: f64| -> Vec<f64> {
            x.iter().zip(k).map(|(a, b)| a + h * b).collect()
        };
        let y: Vec<f64> = s.iter().chain(&centre).copied().collect();
        let k1 = rate(&y);
        let k2 = rate(&add(&y, &k1, dt / 2.0));
        let k3 = rate(&add(&y, &k2, dt / 2.0));
        let k4 = rate(&add(&y, &k3, dt));
        let y: Vec<f64> = (0..2 * n)
            .map(|i| y[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
            .collect();
        s.copy_from_slice(&y[..n]);
        centre.copy_from_slice(&y[n..]);
        let q1 = &tube.q[j + 1];
        let e = DVector::from_iterator(n, s.iter().zip(q1).map(|(a, b)| a - b));
        worst = worst.max((e.transpose() * &inverses[j + 1] * &e)[0]);
    }
    worst
}

#[test]
fn the_tube_contains_every_simulated_trajectory() {
    let mut m = YoubotGlass::default();
    let (v, time, samples) = nominal(&mut m);
    let n = YoubotGlass::NS;
    let steps = 10;
    let s0 = samples[0].clone();
    let weights = LqrWeights {
        state: vec![100.0, 100.0, 100.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
        input: vec![1.0, 1.0, 1000.0],
        terminal: vec![100.0, 100.0, 100.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
    };
    let dt = time / (v.len() * steps) as f64;
    let gains = lqr_gains(&m, &samples, dt, steps, &weights);
    let law: Vec<FeedbackPiece> = v
        .iter()
        .zip(gains)
        .map(|(v, gain)| FeedbackPiece {
            v_ref: v.clone(),
            gain,
        })
        .collect();
    let settings = Propagation {
        bounder: Bounder::Optimised(OptimisedSettings::default()),
        disturbance: (0..9).map(|k| if k % 4 == 0 { QW } else { 0.0 }).collect(),
        piece_time: time / v.len() as f64,
        steps_per_piece: steps,
        inflation: 0.1,
        trace_weights: vec![1.0; n],
        lambda: (1e-3, 30.0),
        kappa: (1e-3, 30.0),
    };
    let q0: Vec<f64> = (0..n * n)
        .map(|k| if k % (n + 1) == 0 { 1e-6 } else { 0.0 })
        .collect();
    let largest = law
        .iter()
        .flat_map(|p| &p.gain)
        .fold(0.0f64, |a, b| a.max(b.abs()));
    eprintln!("largest gain {largest:.3}");
    let tube = propagate(&m, &settings, &s0, &q0, &law).unwrap();
    let semi_axes: Vec<f64> = (0..n)
        .map(|i| tube.shape.last().unwrap()[i * n + i].sqrt())
        .collect();
    eprintln!("terminal semi-axes {semi_axes:.3?}");
    let mut r = rng(11);
    let noises = [
        Noise::Uniform { switch: 1 },
        Noise::Uniform { switch: 5 },
        Noise::Uniform { switch: 25 },
        Noise::Boundary { switch: 1 },
        Noise::Boundary { switch: 10 },
        Noise::Greedy,
    ];
    let mut worst: f64 = 0.0;
    for (k, noise) in noises.iter().cycle().take(204).enumerate() {
        let e = worst_excursion(&m, &tube, &law, steps, *noise, &mut r);
        assert!(
            e <= 1.0,
            "run {k} ({noise:?}) leaves the tube: (s − q)ᵀQ⁻¹(s − q) = {e}"
        );
        worst = worst.max(e);
    }
    eprintln!("largest (s − q)ᵀQ⁻¹(s − q) over 204 runs: {worst:.3}");
    // The tube is not trivially large: the greedy adversary reaches a
    // sizeable part of it.
    assert!(
        worst > 0.05,
        "the tube is far larger than any trajectory: {worst}"
    );
}
