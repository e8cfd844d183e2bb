//! The nonlinearity bounders on the youBot: tightness, then time per call.
//!
//! Tubes: at every node of the case study's nominal optimum (solved here,
//! 11 nodes from t = 0 to T*), `Q = D C D` with seeded random semi-axes
//! `√Qⱼⱼ` in 0.13–0.19 rad (θ), 0.4–0.8 rad/s (θ̇), 0.5–1.1 N·m (u) and a
//! seeded random correlation C; `Q_w = 0.25 I`.
//!
//! Tightness: per acceleration row, the certified bound (without and with
//! subdivision) and the paper's over the optimised maximiser without margin
//! (the best lower bound of the supremum at hand), and the same ratios'
//! range over the eight constraint pieces. Then the optimised bounder's
//! default search against a wider one (more starts and steps) over four
//! tubes per node: the smallest ratio of their bounds and the time per
//! call. Then criterion times one call of each bounder (dynamics and
//! constraints together) at the middle node.
//!
//! `cargo bench -p vitrum-models --bench bounder` (about 2 min).

#![allow(non_snake_case)]

use criterion::Criterion;
use nalgebra::DMatrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::time::Duration;
use vitrum::Model;
use vitrum::ocp::solve_nominal;
use vitrum::scenario::Scenario;
use vitrum::sqp::SqpSettings;
use vitrum::tube::bounder::{Bounder, Bounds, OptimisedSettings};
use vitrum_models::YoubotGlass;

type M = YoubotGlass;
const NS: usize = M::NS;
/// `Q_w = 0.25 I`.
const QW: [f64; 9] = [0.25, 0.0, 0.0, 0.0, 0.25, 0.0, 0.0, 0.0, 0.25];
/// Subdivisions shown beside the undivided certified bound.
const SPLITS: [u32; 2] = [3, 6];

/// The nominal optimum's node states.
fn nodes(m: &mut M) -> Vec<Vec<f64>> {
    let scenario =
        Scenario::from_toml_str(vitrum_models::YOUBOT_GLASS_SCENARIO, "youbot_glass.toml")
            .expect("built-in scenario");
    let spec = scenario.resolve(m).expect("built-in scenario resolves");
    let solution = solve_nominal(m, spec, None, &SqpSettings::default(), 1, |_| {});
    solution.expect("the built-in scenario is valid").node_s
}

/// A tube shape of the case study's size (row-major NS × NS).
fn shape(r: &mut ChaCha8Rng) -> Vec<f64> {
    let d: Vec<f64> = (0..NS)
        .map(|j| match j / 3 {
            0 => r.random_range(0.13..0.19),
            1 => r.random_range(0.4..0.8),
            _ => r.random_range(0.5..1.1),
        })
        .collect();
    let g = DMatrix::from_fn(NS, NS, |_, _| r.random_range(-1.0..1.0));
    let c: DMatrix<f64> = &g * g.transpose() + DMatrix::identity(NS, NS) * 0.05;
    DMatrix::from_fn(NS, NS, |i, j| {
        d[i] * d[j] * c[(i, j)] / (c[(i, i)] * c[(j, j)]).sqrt()
    })
    .as_slice()
    .to_vec()
}

/// `min–max` of `a / b` over the constraint pieces.
fn piece_range(a: &Bounds, b: &Bounds) -> String {
    let ratios: Vec<f64> = a
        .omega_c
        .iter()
        .zip(&b.omega_c)
        .map(|(x, y)| x / y)
        .collect();
    let lo = ratios.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = ratios.iter().copied().fold(0.0, f64::max);
    format!("{lo:.3}–{hi:.3}")
}

fn tightness(m: &M, tubes: &[(Vec<f64>, Vec<f64>)]) {
    println!(
        "node | row | optimised max | interval/opt | {} | paper/opt | pieces: interval/opt | pieces: paper/opt",
        SPLITS.map(|s| format!("splits {s}/opt")).join(" | ")
    );
    for (k, (q, Q)) in tubes.iter().enumerate() {
        let bound = |b: Bounder| b.bound(m, q, Q, &QW).expect("valid tube");
        let found = bound(Bounder::optimised(1.0));
        let certified = bound(Bounder::interval(0));
        let split = SPLITS.map(|s| bound(Bounder::interval(s)));
        let paper = bound(Bounder::Paper);
        for &i in m.hessian_rows() {
            let opt = found.row_bounds[i];
            let splits: Vec<String> = split
                .iter()
                .map(|b| format!("{:.1}", b.row_bounds[i] / opt))
                .collect();
            let pieces = if i == m.hessian_rows()[0] {
                [piece_range(&certified, &found), piece_range(&paper, &found)]
            } else {
                [String::new(), String::new()]
            };
            println!(
                "{k} | {i} | {opt:.4} | {:.1} | {} | {:.3} | {} | {}",
                certified.row_bounds[i] / opt,
                splits.join(" | "),
                paper.row_bounds[i] / opt,
                pieces[0],
                pieces[1]
            );
        }
    }
}

/// The default search of the optimised bounder against the wider one
/// (3 eigenvector and 6 random starts, 60 steps) on `tubes`.
fn search_width(m: &M, tubes: &[(Vec<f64>, Vec<f64>)]) {
    let wide = OptimisedSettings {
        eigen_starts: 3,
        random_starts: 6,
        iterations: 60,
        min_gain: 0.0,
        ..OptimisedSettings::default()
    };
    let timed = |settings: OptimisedSettings| {
        let clock = std::time::Instant::now();
        let bounds: Vec<Bounds> = tubes
            .iter()
            .map(|(q, Q)| {
                Bounder::Optimised(settings)
                    .bound(m, q, Q, &QW)
                    .expect("valid tube")
            })
            .collect();
        (
            bounds,
            1e3 * clock.elapsed().as_secs_f64() / tubes.len() as f64,
        )
    };
    let (wide_bounds, wide_ms) = timed(wide);
    let (bounds, ms) = timed(OptimisedSettings::default());
    let smallest = bounds
        .iter()
        .zip(&wide_bounds)
        .flat_map(|(a, b)| {
            let rows = a.row_bounds.iter().zip(&b.row_bounds);
            rows.chain(a.omega_c.iter().zip(&b.omega_c))
                .filter(|(_, y)| **y > 0.0)
                .map(|(x, y)| x / y)
                .collect::<Vec<_>>()
        })
        .fold(f64::INFINITY, f64::min);
    println!(
        "optimised search over {} tubes: default {ms:.1} ms/call, wide {wide_ms:.1} ms/call; smallest bound default/wide {smallest:.6}",
        tubes.len()
    );
}

fn main() {
    let mut m = M::default();
    let nodes = nodes(&mut m);
    let mut r = ChaCha8Rng::seed_from_u64(0xB0_0DE2);
    let tubes: Vec<(Vec<f64>, Vec<f64>)> = nodes.into_iter().map(|q| (q, shape(&mut r))).collect();
    tightness(&m, &tubes);
    let four: Vec<(Vec<f64>, Vec<f64>)> = (tubes.iter())
        .flat_map(|(q, _)| {
            (0..4)
                .map(|_| (q.clone(), shape(&mut r)))
                .collect::<Vec<_>>()
        })
        .collect();
    search_width(&m, &four);

    let mut c = Criterion::default()
        .configure_from_args()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .sample_size(10)
        .without_plots();
    let (q, Q) = &tubes[tubes.len() / 2];
    let mut g = c.benchmark_group("bounder_youbot");
    let methods = [
        ("interval", Bounder::interval(0)),
        ("interval_splits_3", Bounder::interval(3)),
        ("interval_splits_6", Bounder::interval(6)),
        (
            "optimised",
            Bounder::Optimised(OptimisedSettings::default()),
        ),
        ("paper", Bounder::Paper),
    ];
    for (name, b) in methods {
        g.bench_function(name, |bench| {
            bench.iter(|| black_box(b.bound(&m, black_box(q), black_box(Q), &QW)))
        });
    }
    g.finish();
    c.final_summary();
}
