//! Theorem 1 by Monte Carlo on the case study's robust solution (the
//! zero-order scheme on the built-in scenario's `[robust]` table): the
//! tube's feedback law `µ(t, s) = v_ref + K(s − q(t))` on the nonlinear
//! plant keeps every trajectory inside the tube and every path constraint
//! satisfied for w(t) ∈ W — uniform in W and piecewise constant at several
//! switching rates, on the boundary of W, and two greedy adversaries: one
//! pushes the state outwards through the tube's boundary as fast as W
//! allows, one pushes the most active strain piece up.

mod common;

use common::rng;
use nalgebra::{DMatrix, DVector};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use vitrum::Model;
use vitrum::ocp::{OcpSpec, piece_scales};
use vitrum::scenario::Scenario;
use vitrum::tube::propagate::{FeedbackPiece, Tube};
use vitrum::tube::zero_order::{ZeroOrderStatus, solve_zero_order};
use vitrum_models::YoubotGlass;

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
    /// On the boundary of W, along `Q_w Bᵀ ∇c` of the largest scaled
    /// strain piece c: the direction that raises it fastest.
    GreedyStrain,
}

/// A point of `E(0, Q_w)` for `Q_w = a² I`: on its boundary, or uniform.
fn draw(r: &mut ChaCha8Rng, a: f64, boundary: bool) -> [f64; 3] {
    loop {
        let v = [0, 1, 2].map(|_| r.random_range(-1.0..1.0));
        let norm = v.iter().map(|x: &f64| x * x).sum::<f64>().sqrt();
        if norm > 1e-3 && norm <= 1.0 {
            return v.map(|x| if boundary { a * x / norm } else { a * x });
        }
    }
}

/// `a` times the unit vector along d (a boundary point of W if d ≠ 0).
fn along(d: [f64; 3], a: f64, r: &mut ChaCha8Rng) -> [f64; 3] {
    let norm = d.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm > 0.0 {
        d.map(|x| a * x / norm)
    } else {
        draw(r, a, true)
    }
}

/// The worst of one run: tube excursion `(s − q)ᵀ Q⁻¹ (s − q)` at the
/// samples, and the largest violation of a path constraint at every RK4
/// substep (strain pieces as a fraction of τ; θ, u and v bounds in their
/// units).
#[derive(Clone, Copy, Debug)]
struct Worst {
    excursion: f64,
    violation: f64,
}

impl Worst {
    const NONE: Worst = Worst {
        excursion: 0.0,
        violation: f64::NEG_INFINITY,
    };
}

struct Case {
    model: YoubotGlass,
    spec: OcpSpec,
    tube: Tube,
    law: Vec<FeedbackPiece>,
    substeps: usize,
    amplitude: f64,
}

/// Simulates the plant and the tube's centre together, y = (s, q), by RK4
/// at the tube's own substeps, so that the feedback sees q at the same
/// stages (with w = 0, s ≡ q), from the centre of `E(s₀, εI)`.
fn run(case: &Case, noise: Noise, r: &mut ChaCha8Rng) -> Worst {
    let m = &case.model;
    let (n, tube, a) = (YoubotGlass::NS, &case.tube, case.amplitude);
    let steps = case.spec.steps_per_piece;
    let scale = piece_scales(m);
    let bounds = case.spec.state_bounds();
    let inverses: Vec<DMatrix<f64>> = tube
        .shape
        .iter()
        .map(|q| DMatrix::from_row_slice(n, n, q).try_inverse().unwrap())
        .collect();
    let mut y: Vec<f64> = tube.q[0].iter().chain(&tube.q[0]).copied().collect();
    let (mut w, mut worst) = ([0.0; 3], Worst::NONE);
    let (mut c, mut cjac) = (vec![0.0; scale.len()], vec![0.0; scale.len() * n]);
    let w0 = [0.0; 3];
    for j in 0..tube.t.len() - 1 {
        let piece = &case.law[j / steps];
        let e = DVector::from_iterator(n, (0..n).map(|i| y[i] - y[n + i]));
        w = match noise {
            Noise::Uniform { switch } if j % switch == 0 => draw(r, a, false),
            Noise::Boundary { switch } if j % switch == 0 => draw(r, a, true),
            // B = [I; 0; 0]: Bᵀ g is the θ rows of g.
            Noise::Greedy => {
                let g = &inverses[j] * &e;
                along([g[0], g[1], g[2]], a, r)
            }
            Noise::GreedyStrain => {
                m.constraints(&y[..n], &w0, &mut c);
                m.constraint_jac(&y[..n], &w0, &mut cjac);
                let k = (0..c.len())
                    .max_by(|&p, &q| (c[p] * scale[p]).total_cmp(&(c[q] * scale[q])))
                    .unwrap();
                along([cjac[k * n], cjac[k * n + 1], cjac[k * n + 2]], a, r)
            }
            _ => w,
        };
        let control = |x: &[f64], q: &[f64]| -> Vec<f64> {
            (0..3)
                .map(|i| {
                    let fb: f64 = (0..n).map(|c| piece.gain[i * n + c] * (x[c] - q[c])).sum();
                    piece.v_ref[i] + fb
                })
                .collect()
        };
        let rate = |y: &[f64]| -> Vec<f64> {
            let (x, q) = y.split_at(n);
            let (mut fs, mut fq) = (vec![0.0; n], vec![0.0; n]);
            m.dynamics(x, &w, &mut fs);
            m.dynamics(q, &[0.0; 3], &mut fq);
            let v = control(x, q);
            for i in 0..3 {
                fs[6 + i] += v[i];
                fq[6 + i] += piece.v_ref[i];
            }
            fs.extend(fq);
            fs
        };
        let add = |x: &[f64], k: &[f64], h: f64| -> Vec<f64> {
            x.iter().zip(k).map(|(a, b)| a + h * b).collect()
        };
        let dt = (tube.t[j + 1] - tube.t[j]) / case.substeps as f64;
        for _ in 0..case.substeps {
            let k1 = rate(&y);
            let k2 = rate(&add(&y, &k1, dt / 2.0));
            let k3 = rate(&add(&y, &k2, dt / 2.0));
            let k4 = rate(&add(&y, &k3, dt));
            for i in 0..2 * n {
                y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            let s = &y[..n];
            m.constraints(s, &w0, &mut c);
            let strain = (0..c.len())
                .map(|k| c[k] * scale[k])
                .fold(f64::MIN, f64::max);
            let mut v = strain;
            for (i, &(lo, hi)) in bounds.iter().enumerate() {
                v = v.max(s[i] - hi).max(lo - s[i]);
            }
            for (i, vi) in control(s, &y[n..]).into_iter().enumerate() {
                let (lo, hi) = case.spec.v[i];
                v = v.max(vi - hi).max(lo - vi);
            }
            worst.violation = worst.violation.max(v);
        }
        let e = DVector::from_iterator(n, (0..n).map(|i| y[i] - tube.q[j + 1][i]));
        worst.excursion = worst
            .excursion
            .max((e.transpose() * &inverses[j + 1] * &e)[0]);
    }
    worst
}

#[test]
fn the_robust_tube_contains_every_simulated_trajectory_and_keeps_every_constraint() {
    let mut model = YoubotGlass::default();
    let scenario =
        Scenario::from_toml_str(vitrum_models::YOUBOT_GLASS_SCENARIO, "youbot_glass.toml").unwrap();
    let (spec, settings) = scenario.resolve_robust(&mut model).unwrap();
    let result = solve_zero_order(&model, &spec, &settings, |it| eprintln!("{it:?}"));
    assert_eq!(result.status, ZeroOrderStatus::Solved, "{}", result.message);
    let qw = &settings.disturbance;
    assert!(
        qw[1] == 0.0 && qw[0] == qw[4] && qw[0] == qw[8],
        "this test draws W = E(0, a² I)"
    );
    let case = Case {
        model,
        spec,
        tube: result.tube.unwrap(),
        law: result.law,
        substeps: settings.substeps,
        amplitude: qw[0].sqrt(),
    };
    let mut r = rng(11);
    let noises = [
        Noise::Uniform { switch: 1 },
        Noise::Uniform { switch: 5 },
        Noise::Uniform { switch: 25 },
        Noise::Boundary { switch: 1 },
        Noise::Boundary { switch: 10 },
        Noise::Greedy,
        Noise::GreedyStrain,
    ];
    let mut worst = Worst::NONE;
    for (k, noise) in noises.iter().cycle().take(210).enumerate() {
        let w = run(&case, *noise, &mut r);
        assert!(
            w.excursion <= 1.0,
            "run {k} ({noise:?}) leaves the tube: (s − q)ᵀQ⁻¹(s − q) = {}",
            w.excursion
        );
        assert!(
            w.violation <= 0.0,
            "run {k} ({noise:?}) violates a path constraint by {}",
            w.violation
        );
        worst.excursion = worst.excursion.max(w.excursion);
        worst.violation = worst.violation.max(w.violation);
    }
    eprintln!("over 210 runs: largest (s − q)ᵀQ⁻¹(s − q) {worst:?}");
    // The tube is not trivially large: the adversaries reach a sizeable
    // part of it.
    assert!(
        worst.excursion > 0.05,
        "the tube is far larger than any trajectory: {}",
        worst.excursion
    );
}
