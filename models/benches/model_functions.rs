//! Timing of the generated youBot functions (`vitrum_models::YoubotGlass`).
//!
//! On `f64`: `dynamics`, `dynamics` + `jac_s` (one call each — the work of
//! CasADi's `f_jac` in `bench/casadi/`), `jac_s`, `hessians`, `constraints`,
//! `constraint_jac`, `constraint_hessians`; on `Interval` (boxes of
//! half-width 0.05 around a state): `hessians`, `constraint_hessians`.
//!
//! Every iteration reads the next of `N_STATES` seeded random states within
//! the model's bounds (θ ∈ [−2.95,2.95]×[−1.13,1.57]×[−2.88,2.88],
//! θ̇ ∈ [−3,3]³, u ∈ [−10,10]²×[−1,1], w ∈ [−0.5,0.5]³), so no call sees the
//! input of the previous one; inputs and outputs pass through `black_box`.
//!
//! `cargo bench -p vitrum-models --bench model_functions` (about 30 s);
//! `bench/compare_casadi.sh` runs it beside the CasADi baseline.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;
use vitrum::{Interval, Model};
use vitrum_models::YoubotGlass;

type M = YoubotGlass;
const NS: usize = M::NS;
const NW: usize = M::NW;
const NZ: usize = NS + NW;
/// The youBot's strain pieces: σx and σy, |a| + |b| ≤ τ each, four sign
/// patterns each (checked against the model in `f64_functions`).
const NPIECES: usize = 8;
/// Its acceleration rows θ̈ (checked there too).
const NHESS: usize = 3 * NZ * NZ;

/// Number of distinct inputs the benchmarks cycle through.
const N_STATES: usize = 256;
/// Half-width of the interval boxes.
const RADIUS: f64 = 0.05;

/// Lower and upper bounds of `(s, w)`.
const LO: [f64; NZ] = [
    -2.95, -1.13, -2.88, -3.0, -3.0, -3.0, -10.0, -10.0, -1.0, -0.5, -0.5, -0.5,
];
const HI: [f64; NZ] = [
    2.95, 1.57, 2.88, 3.0, 3.0, 3.0, 10.0, 10.0, 1.0, 0.5, 0.5, 0.5,
];

/// SplitMix64: a fixed-seed generator, good enough to spread states.
struct SplitMix(u64);

impl SplitMix {
    fn next_unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `N_STATES` points `z = (s, w)`, uniform within the bounds.
fn points() -> Vec<[f64; NZ]> {
    let mut rng = SplitMix(0x0005_EED0_FB07);
    (0..N_STATES)
        .map(|_| core::array::from_fn(|i| LO[i] + (HI[i] - LO[i]) * rng.next_unit()))
        .collect()
}

/// The points as inputs on `S` (`s`, `w` split).
fn inputs<S: Copy>(pts: &[[f64; NZ]], to: impl Fn(f64) -> S) -> Vec<([S; NS], [S; NW])> {
    pts.iter()
        .map(|z| {
            (
                core::array::from_fn(|i| to(z[i])),
                core::array::from_fn(|i| to(z[NS + i])),
            )
        })
        .collect()
}

/// Benchmarks `call(s, w, out)` cycling through `ins`.
fn cycle<S: Copy, const N: usize>(
    c: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    ins: &[([S; NS], [S; NW])],
    zero: S,
    mut call: impl FnMut(&[S; NS], &[S; NW], &mut [S; N]),
) {
    let mut out = [zero; N];
    let mut k = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            let (s, w) = &ins[k];
            k = (k + 1) % ins.len();
            call(black_box(s), black_box(w), &mut out);
            black_box(&mut out);
        })
    });
}

fn f64_functions(c: &mut Criterion) {
    let m = M::default();
    assert_eq!(m.piece_names().len(), NPIECES);
    assert_eq!(m.hessian_rows().len() * NZ * NZ, NHESS);
    let ins = inputs(&points(), |x| x);
    let mut g = c.benchmark_group("youbot_f64");
    cycle::<f64, NS>(&mut g, "dynamics", &ins, 0.0, |s, w, out| {
        m.dynamics(s, w, out)
    });
    cycle::<f64, { NS + NS * NS }>(&mut g, "dynamics+jac_s", &ins, 0.0, |s, w, out| {
        let (f, a) = out.split_at_mut(NS);
        m.dynamics(s, w, f);
        m.jac_s(s, w, a);
    });
    cycle::<f64, { NS * NS }>(&mut g, "jac_s", &ins, 0.0, |s, w, out| m.jac_s(s, w, out));
    cycle::<f64, NHESS>(&mut g, "hessians", &ins, 0.0, |s, w, out| {
        m.hessians(s, w, out)
    });
    cycle::<f64, NPIECES>(&mut g, "constraints", &ins, 0.0, |s, w, out| {
        m.constraints(s, w, out)
    });
    cycle::<f64, { NPIECES * NS }>(&mut g, "constraint_jac", &ins, 0.0, |s, w, out| {
        m.constraint_jac(s, w, out)
    });
    cycle::<f64, { NPIECES * NZ * NZ }>(&mut g, "constraint_hessians", &ins, 0.0, |s, w, out| {
        m.constraint_hessians(s, w, out)
    });
    g.finish();
}

fn interval_functions(c: &mut Criterion) {
    let m = M::default();
    let ins = inputs(&points(), |x| Interval::new(x - RADIUS, x + RADIUS));
    let zero = Interval::point(0.0);
    let mut g = c.benchmark_group("youbot_interval");
    // 0.3–1 ms per call: fewer samples keep the group within its second.
    g.sample_size(20);
    cycle::<Interval, NHESS>(&mut g, "hessians", &ins, zero, |s, w, out| {
        m.hessians(s, w, out)
    });
    cycle::<Interval, { NPIECES * NZ * NZ }>(
        &mut g,
        "constraint_hessians",
        &ins,
        zero,
        |s, w, out| m.constraint_hessians(s, w, out),
    );
    g.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(1))
        .sample_size(50)
        .without_plots()
}

criterion_group! {
    name = benches;
    config = config();
    targets = f64_functions, interval_functions
}
criterion_main!(benches);
