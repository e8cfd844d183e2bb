//! The checks every built-in model passes, one suite for all of them
//! (`vitrum_models::MODELS`), each against an independent reference: every
//! generated derivative against central differences of the function it
//! differentiates, the interval versions enclosing densely sampled points,
//! the emitted Rust against the same spec interpreted (`vitrum::Interpreted`); and for mechanisms Γ
//! symmetric positive definite, the gravity-holding torque at rest,
//! `Ek = ½ θ̇ᵀΓθ̇`, the power balance `d(Ek + Ep)/dt = θ̇ᵀu` and energy
//! conserved without torque. Explicit dynamics (`Model::mechanical` false)
//! have no mass matrix, energies or torques (zero by construction), so they
//! skip the mechanics. States are sampled in the box of the model's
//! scenario: its state bounds, |sᵢ| ≤ 3 where unbounded, |wᵢ| ≤ 0.5.

mod common;

use common::{central_difference, rng};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use vitrum::scenario::Scenario;
use vitrum::{Interpreted, Interval, Model, Parameters, Scalar};
use vitrum_models::{BuiltIn, MODELS, WithModel, with_model};

/// A check of one model, run on every built-in model by [`each_model`].
trait Check: Copy {
    fn run<M: Model + Clone + 'static>(self, model: &M, domain: &Domain);
}

/// Where a model's states and disturbances are sampled, and its sources.
struct Domain {
    /// `[lo, hi]` of each state component, then of each disturbance.
    ranges: Vec<(f64, f64)>,
    ns: usize,
    source: &'static BuiltIn,
}

impl Domain {
    /// The box of `source`'s scenario for `model` (its parameters set as
    /// the scenario says).
    fn of<M: Model>(source: &'static BuiltIn, model: &mut M) -> Domain {
        let scenario = Scenario::from_toml_str(source.scenario, source.scenario_file)
            .unwrap_or_else(|e| panic!("{}: {e}", source.scenario_file));
        let spec = scenario.resolve(model).expect("the scenario resolves");
        let finite = |(lo, hi): (f64, f64)| {
            if lo.is_finite() && hi.is_finite() {
                (lo, hi)
            } else {
                (-3.0, 3.0)
            }
        };
        let states = spec.state_bounds().into_iter().map(finite);
        let ranges = states.chain((0..model.nw()).map(|_| (-0.5, 0.5))).collect();
        Domain {
            ranges,
            ns: model.ns(),
            source,
        }
    }

    /// A random point z = (s, w) of the box.
    fn point(&self, r: &mut ChaCha8Rng) -> Vec<f64> {
        self.ranges
            .iter()
            .map(|&(lo, hi)| r.random_range(lo..hi))
            .collect()
    }

    /// `count` random points, seeded.
    fn points(&self, seed: u64, count: usize) -> Vec<Vec<f64>> {
        let mut r = rng(seed);
        (0..count).map(|_| self.point(&mut r)).collect()
    }
}

struct Each<C> {
    check: C,
    source: &'static BuiltIn,
}

impl<C: Check> WithModel for Each<C> {
    type Output = ();
    fn run<M: Model + Clone + 'static>(self, mut model: M) {
        let domain = Domain::of(self.source, &mut model);
        self.check.run(&model, &domain);
    }
}

/// Runs `check` on every built-in model.
fn each_model(check: impl Check) {
    for source in MODELS {
        with_model(source.name, Each { check, source }).expect("a built-in model");
    }
}

/// Runs `check` on every built-in mechanism (derived from bodies).
fn each_mechanism(check: impl Check) {
    #[derive(Clone, Copy)]
    struct IfMechanical<C>(C);
    impl<C: Check> Check for IfMechanical<C> {
        fn run<M: Model + Clone + 'static>(self, model: &M, domain: &Domain) {
            if model.mechanical() {
                self.0.run(model, domain);
            }
        }
    }
    each_model(IfMechanical(check));
}

/// A generated function `f(model, s, w, out)` as a map of z = (s, w) to a
/// fresh vector of `n`.
fn at<M: Model>(
    model: &M,
    f: fn(&M, &[f64], &[f64], &mut [f64]),
    n: usize,
) -> impl Fn(&[f64]) -> Vec<f64> + '_ {
    move |z: &[f64]| {
        let mut out = vec![0.0; n];
        f(model, &z[..model.ns()], &z[model.ns()..], &mut out);
        out
    }
}

/// Relative tolerance of the derivative checks.
const TOL: f64 = 1e-6;
/// Step of the central differences (error ~ h² f''' ≈ 1e-10 relative).
const H: f64 = 1e-5;

/// Asserts `analytic[i·cols + j − first] ≈ ∂value_i/∂z_j` for `j` in
/// `columns`, relative to the largest entry of row i (at least 1).
fn check_jacobian(
    name: &str,
    value: &dyn Fn(&[f64]) -> Vec<f64>,
    analytic: &[f64],
    columns: std::ops::Range<usize>,
    z: &[f64],
) {
    let cols = columns.len();
    let first = columns.start;
    for j in columns {
        let fd = central_difference(value, z, j, H);
        for (i, d) in fd.iter().enumerate() {
            let a = analytic[i * cols + (j - first)];
            let row_scale = (0..cols)
                .map(|k| analytic[i * cols + k].abs())
                .fold(1.0, f64::max);
            assert!(
                (a - d).abs() <= TOL * row_scale,
                "{name}[{i}][{j}] = {a:e}, finite difference {d:e} (row scale {row_scale:e}) at z = {z:?}"
            );
        }
    }
}

fn assert_symmetric(block: &[f64], n: usize) {
    for i in 0..n {
        for j in 0..i {
            assert_eq!(
                block[i * n + j],
                block[j * n + i],
                "Hessian not symmetric at ({i}, {j})"
            );
        }
    }
}

#[derive(Clone, Copy)]
struct MassMatrix;

impl Check for MassMatrix {
    fn run<M: Model + Clone + 'static>(self, m: &M, d: &Domain) {
        let nq = m.nq();
        for z in d.points(1, 1000) {
            let g = at(m, M::mass_matrix, nq * nq)(&z);
            let a = nalgebra::DMatrix::from_row_slice(nq, nq, &g);
            let name = d.source.name;
            assert!(
                (&a - a.transpose()).abs().max() <= 1e-15 * a.abs().max(),
                "{name}: Γ not symmetric at {z:?}"
            );
            let eig = a.symmetric_eigenvalues();
            assert!(
                eig.min() > 0.0,
                "{name}: Γ not positive definite at {z:?}: eigenvalues {eig:?}"
            );
        }
    }
}

#[test]
fn mass_matrices_are_symmetric_positive_definite() {
    each_mechanism(MassMatrix);
}

#[derive(Clone, Copy)]
struct GravityHolding;

impl Check for GravityHolding {
    fn run<M: Model + Clone + 'static>(self, m: &M, d: &Domain) {
        let nq = m.nq();
        for mut z in d.points(2, 200) {
            z[nq..2 * nq].fill(0.0);
            z[m.ns()..].fill(0.0);
            let h = at(m, M::bias, nq)(&z);
            for i in 0..nq {
                z[2 * nq + i] = -h[i];
            }
            let f = at(m, M::dynamics, m.ns())(&z);
            for (i, a) in f[nq..2 * nq].iter().enumerate() {
                assert!(
                    a.abs() < 1e-12,
                    "{}: θ̈{i} = {a} at rest under u = −h, s = {z:?}",
                    d.source.name
                );
            }
        }
    }
}

#[test]
fn the_gravity_holding_torque_keeps_every_arm_at_rest() {
    each_mechanism(GravityHolding);
}

#[derive(Clone, Copy)]
struct Energy;

impl Check for Energy {
    /// `E = Ek + Ep` along an RK4 trajectory (h = 5e-5 s, 1 s) from a
    /// random pose and rates with u = 0, w = 0: no work is done.
    fn run<M: Model + Clone + 'static>(self, m: &M, d: &Domain) {
        let (ns, nq) = (m.ns(), m.nq());
        let mut s = d.point(&mut rng(3))[..ns].to_vec();
        s[2 * nq..].fill(0.0);
        let w = vec![0.0; m.nw()];
        let energy = |s: &[f64]| {
            let mut e = [0.0; 2];
            m.energy(s, &w, &mut e);
            e[0] + e[1]
        };
        let rhs = |s: &[f64]| {
            let mut f = vec![0.0; ns];
            m.dynamics(s, &w, &mut f);
            f
        };
        let add = |a: &[f64], k: &[f64], h: f64| -> Vec<f64> {
            a.iter().zip(k).map(|(a, k)| a + h * k).collect()
        };
        let (e0, start) = (energy(&s), s.clone());
        let (steps, dt) = (20_000, 1.0 / 20_000.0);
        let mut worst: f64 = 0.0;
        for _ in 0..steps {
            let k1 = rhs(&s);
            let k2 = rhs(&add(&s, &k1, dt / 2.0));
            let k3 = rhs(&add(&s, &k2, dt / 2.0));
            let k4 = rhs(&add(&s, &k3, dt));
            for i in 0..ns {
                s[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            worst = worst.max(((energy(&s) - e0) / e0.abs().max(1.0)).abs());
        }
        let moved: f64 = (0..nq).map(|i| (s[i] - start[i]).abs()).sum();
        let name = d.source.name;
        assert!(moved > 0.5, "{name}: the arm should have moved");
        assert!(worst <= 1e-8, "{name}: relative energy drift {worst:e}");
    }
}

#[test]
fn energy_is_conserved_without_torque() {
    each_mechanism(Energy);
}

#[derive(Clone, Copy)]
struct PowerBalance;

impl Check for PowerBalance {
    /// At random states (w = 0): `Ek = ½ θ̇ᵀΓθ̇`, and the total energy
    /// changes along f at the rate of the torques' power, `θ̇ᵀu` (central
    /// difference of E(s + h f), h = 1e-6).
    fn run<M: Model + Clone + 'static>(self, m: &M, d: &Domain) {
        let nq = m.nq();
        for mut z in d.points(4, 100) {
            z[m.ns()..].fill(0.0);
            let gamma = at(m, M::mass_matrix, nq * nq)(&z);
            let qd = &z[nq..2 * nq];
            let kinetic: f64 = 0.5
                * (0..nq * nq)
                    .map(|k| qd[k / nq] * gamma[k] * qd[k % nq])
                    .sum::<f64>();
            let energy = at(m, M::energy, 2);
            let name = d.source.name;
            let e = energy(&z);
            assert!(
                (e[0] - kinetic).abs() <= 1e-10 * kinetic.max(1.0),
                "{name}: Ek = {} ≠ ½ θ̇ᵀΓθ̇ = {kinetic}",
                e[0]
            );
            let f = at(m, M::dynamics, m.ns())(&z);
            let total = |h: f64| {
                let moved: Vec<f64> = (z.iter().enumerate())
                    .map(|(i, x)| x + h * f.get(i).copied().unwrap_or(0.0))
                    .collect();
                energy(&moved).iter().sum::<f64>()
            };
            let h = 1e-6;
            let rate = (total(h) - total(-h)) / (2.0 * h);
            let power: f64 = (0..nq).map(|i| qd[i] * z[2 * nq + i]).sum();
            assert!(
                (rate - power).abs() <= 1e-6 * power.abs().max(1.0),
                "{name}: dE/dt = {rate}, θ̇ᵀu = {power}"
            );
        }
    }
}

#[test]
fn the_energy_changes_by_the_power_of_the_torques() {
    each_mechanism(PowerBalance);
}

#[derive(Clone, Copy)]
struct Jacobians;

impl Check for Jacobians {
    fn run<M: Model + Clone + 'static>(self, m: &M, d: &Domain) {
        let (ns, nw) = (m.ns(), m.nw());
        let f = at(m, M::dynamics, ns);
        for z in d.points(10, 100) {
            let js = at(m, M::jac_s, ns * ns)(&z);
            let jw = at(m, M::jac_w, ns * nw)(&z);
            check_jacobian("∂f/∂s", &f, &js, 0..ns, &z);
            check_jacobian("∂f/∂w", &f, &jw, ns..ns + nw, &z);
        }
    }
}

#[test]
fn jacobians_of_f_match_finite_differences() {
    each_model(Jacobians);
}

#[derive(Clone, Copy)]
struct Hessians;

impl Check for Hessians {
    /// The Hessian of each listed row of f against differences of its
    /// generated gradient; every row not listed has a constant gradient.
    fn run<M: Model + Clone + 'static>(self, m: &M, d: &Domain) {
        let (ns, nw, nz) = (m.ns(), m.nw(), m.ns() + m.nw());
        let rows = m.hessian_rows();
        let grad = |row: usize| {
            move |z: &[f64]| {
                let js = at(m, M::jac_s, ns * ns)(z);
                let jw = at(m, M::jac_w, ns * nw)(z);
                [&js[row * ns..(row + 1) * ns], &jw[row * nw..(row + 1) * nw]].concat()
            }
        };
        for z in d.points(11, 100) {
            let hess = at(m, M::hessians, rows.len() * nz * nz)(&z);
            for row in 0..ns {
                let name = format!("{}: ∇²f{row}", d.source.name);
                match rows.iter().position(|&r| r == row) {
                    Some(k) => {
                        let block = &hess[k * nz * nz..(k + 1) * nz * nz];
                        assert_symmetric(block, nz);
                        check_jacobian(&name, &grad(row), block, 0..nz, &z);
                    }
                    None => check_jacobian(&name, &grad(row), &vec![0.0; nz * nz], 0..nz, &z),
                }
            }
        }
    }
}

#[test]
fn hessians_of_f_match_finite_differences_of_its_jacobians() {
    each_model(Hessians);
}

#[derive(Clone, Copy)]
struct ConstraintDerivatives;

impl Check for ConstraintDerivatives {
    fn run<M: Model + Clone + 'static>(self, m: &M, d: &Domain) {
        let (ns, nz) = (m.ns(), m.ns() + m.nw());
        let np = m.piece_names().len();
        let c = at(m, M::constraints, np);
        for z in d.points(12, 100) {
            let jac = at(m, M::constraint_jac, np * ns)(&z);
            check_jacobian("∂c/∂s", &c, &jac, 0..ns, &z);
            let hess = at(m, M::constraint_hessians, np * nz * nz)(&z);
            for k in 0..np {
                let block = &hess[k * nz * nz..(k + 1) * nz * nz];
                assert_symmetric(block, nz);
                // The s-rows against ∂c/∂s; the w-rows against ∂²c/∂w∂z by
                // differencing c twice.
                let grad_s =
                    |z: &[f64]| at(m, M::constraint_jac, np * ns)(z)[k * ns..(k + 1) * ns].to_vec();
                let s_rows: Vec<f64> = (0..ns)
                    .flat_map(|i| block[i * nz..i * nz + nz].to_vec())
                    .collect();
                let name = format!("{}: ∇²{}", d.source.name, m.piece_names()[k]);
                check_jacobian(&name, &grad_s, &s_rows, 0..nz, &z);
                let ck = |z: &[f64]| vec![c(z)[k]];
                for i in ns..nz {
                    for j in 0..nz {
                        let dci = |z: &[f64]| central_difference(ck, z, i, 1e-4);
                        let fd = central_difference(dci, &z, j, 1e-4)[0];
                        let a = block[i * nz + j];
                        assert!(
                            (a - fd).abs() <= 1e-4 * a.abs().max(1.0),
                            "{name}: w-row [{i}][{j}]: {a} vs {fd}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn constraint_derivatives_match_finite_differences() {
    each_model(ConstraintDerivatives);
}

/// A constraint holds (`measure ≤ bound`) exactly where all its pieces
/// (those `Model::piece_measures` maps to it) are ≤ 0, at random points
/// away from the boundary (|measure − bound| above 1e-9 of the bound).
#[derive(Clone, Copy)]
struct PiecesOfConstraints;

impl Check for PiecesOfConstraints {
    fn run<M: Model + Clone + 'static>(self, m: &M, d: &Domain) {
        let (np, nm) = (m.piece_names().len(), m.measure_names().len());
        assert_eq!(m.piece_measures().len(), np, "{}", d.source.name);
        let mut held = vec![0usize; nm];
        for z in d.points(14, 2000) {
            let pieces = at(m, M::constraints, np)(&z);
            let measures = at(m, M::measures, nm)(&z);
            let bounds = at(m, M::measure_bounds, nm)(&z);
            for k in 0..nm {
                let gap = bounds[k] - measures[k];
                if gap.abs() <= 1e-9 * bounds[k].abs().max(1.0) {
                    continue;
                }
                let of_k = (m.piece_measures().iter().zip(&pieces)).filter(|(c, _)| **c == k);
                let pieces_hold = of_k.map(|(_, p)| *p).all(|p| p <= 0.0);
                assert_eq!(
                    pieces_hold,
                    gap > 0.0,
                    "{}: {} = {} against its bound {} at {z:?}",
                    d.source.name,
                    m.measure_names()[k],
                    measures[k],
                    bounds[k]
                );
                held[k] += usize::from(gap > 0.0);
            }
        }
        // Both sides of every constraint were sampled.
        assert!(
            held.iter().all(|&h| h > 0 && h < 2000),
            "{}: {held:?}",
            d.source.name
        );
    }
}

#[test]
fn each_constraint_holds_where_its_pieces_do() {
    each_model(PiecesOfConstraints);
}

/// Each piece that [`Model::piece_negations`] calls the negation of an
/// earlier one is, at 2000 points: the two add up to the same constant
/// everywhere, and belong to one constraint.
#[derive(Clone, Copy)]
struct NegatedPieces;

impl Check for NegatedPieces {
    fn run<M: Model + Clone + 'static>(self, m: &M, d: &Domain) {
        let np = m.piece_names().len();
        assert_eq!(m.piece_negations().len(), np, "{}", d.source.name);
        let pairs: Vec<(usize, usize)> = (m.piece_negations().iter().enumerate())
            .filter_map(|(i, j)| j.map(|j| (i, j)))
            .collect();
        for &(i, j) in &pairs {
            assert!(j < i && m.piece_measures()[i] == m.piece_measures()[j]);
        }
        let mut sums: Vec<Option<f64>> = vec![None; pairs.len()];
        for z in d.points(15, 2000) {
            let pieces = at(m, M::constraints, np)(&z);
            for (&(i, j), sum) in pairs.iter().zip(&mut sums) {
                let here = pieces[i] + pieces[j];
                let first = *sum.get_or_insert(here);
                let scale = pieces[i].abs().max(pieces[j].abs()).max(1.0);
                assert!(
                    (here - first).abs() <= 1e-9 * scale,
                    "{}: {} + {} = {here} at {z:?}, {first} elsewhere",
                    d.source.name,
                    m.piece_names()[i],
                    m.piece_names()[j]
                );
            }
        }
        eprintln!("{}: {} negated pieces of {np}", d.source.name, pairs.len());
        if d.source.name == "youbot-glass" {
            // σx and σy are each |a| + |b| ≤ τ: four pieces, two pairs.
            assert_eq!(pairs.len(), 4, "{pairs:?}");
        }
    }
}

#[test]
fn pieces_of_complementary_signs_are_negations() {
    each_model(NegatedPieces);
}

#[derive(Clone, Copy)]
struct Enclosures;

type Eval<M, S> = fn(&M, &[S], &[S], &mut [S]);

impl Enclosures {
    /// A random box of the domain: centre inside, half-widths up to
    /// `radius` of each coordinate's range.
    fn random_box(d: &Domain, r: &mut ChaCha8Rng, radius: f64) -> Vec<Interval> {
        (d.ranges.iter())
            .map(|&(lo, hi)| {
                let c = r.random_range(lo..hi);
                let h = r.random_range(0.0..radius) * (hi - lo);
                Interval::new(c - h, c + h)
            })
            .collect()
    }

    /// A point of the box, on its faces one time in four per coordinate.
    fn sample(r: &mut ChaCha8Rng, b: &[Interval]) -> Vec<f64> {
        b.iter()
            .map(|x| match r.random_range(0..8) {
                0 => x.lo(),
                1 => x.hi(),
                _ => r.random_range(x.lo()..=x.hi()),
            })
            .collect()
    }

    /// `points` samples in each of `boxes` boxes of `radius`; the number of
    /// point evaluations.
    #[allow(clippy::too_many_arguments)]
    fn check<M: Model>(
        m: &M,
        d: &Domain,
        name: &str,
        (fi, ff): (Eval<M, Interval>, Eval<M, f64>),
        n: usize,
        (boxes, points): (usize, usize),
        radius: f64,
    ) -> usize {
        let ns = d.ns;
        let mut r = rng(40 + n as u64);
        let mut enclosure = vec![Interval::point(0.0); n];
        let mut value = vec![0.0; n];
        for _ in 0..boxes {
            let b = Self::random_box(d, &mut r, radius);
            fi(m, &b[..ns], &b[ns..], &mut enclosure);
            for _ in 0..points {
                let z = Self::sample(&mut r, &b);
                ff(m, &z[..ns], &z[ns..], &mut value);
                for k in 0..n {
                    assert!(
                        enclosure[k].contains(value[k]),
                        "{}: {name}[{k}] = {} outside {:?} at z = {z:?} in box {b:?}",
                        d.source.name,
                        value[k],
                        enclosure[k]
                    );
                }
            }
        }
        boxes * points
    }
}

impl Check for Enclosures {
    fn run<M: Model + Clone + 'static>(self, m: &M, d: &Domain) {
        let (ns, nz) = (m.ns(), m.ns() + m.nw());
        let nh = m.hessian_rows().len() * nz * nz;
        let nc = m.piece_names().len();
        let mut total = 0;
        for radius in [0.002, 0.02, 0.1] {
            let dense = (100, 100);
            let check = |name: &str, f: (Eval<M, Interval>, Eval<M, f64>), n, counts| {
                Self::check(m, d, name, f, n, counts, radius)
            };
            total += check("dynamics", (M::dynamics, M::dynamics), ns, dense);
            total += check("jac_s", (M::jac_s, M::jac_s), ns * ns, dense);
            total += check("hessians", (M::hessians, M::hessians), nh, dense);
            total += check("constraints", (M::constraints, M::constraints), nc, dense);
            let nm = m.measure_names().len();
            total += check("measures", (M::measures, M::measures), nm, dense);
            let hessians: (Eval<M, _>, Eval<M, _>) =
                (M::constraint_hessians, M::constraint_hessians);
            total += check("constraint_hessians", hessians, nc * nz * nz, (20, 50));
        }
        assert!(total >= 100_000, "only {total} sampled points");
    }
}

#[test]
fn intervals_enclose_sampled_points() {
    each_model(Enclosures);
}

/// Every function of the interpreted spec and of the emitted code at
/// z = (s, w) (and the payload point r): equal.
fn compare<M: Model, S: Scalar>(m: &M, read: &Interpreted, z: &[S], r: &[S]) {
    let (s, w) = z.split_at(m.ns());
    for (name, len) in m.function_outputs() {
        let mut interpreted = vec![S::from_f64(0.0); *len];
        assert!(read.call(name, s, w, r, &mut interpreted), "no `{name}`");
        let mut generated = vec![S::from_f64(0.0); *len];
        assert!(m.call(name, s, w, r, &mut generated), "no `{name}`");
        assert_eq!(
            interpreted, generated,
            "`{name}` differs between tape and emitted code"
        );
    }
}

#[derive(Clone, Copy)]
struct InterpretedAgainstEmitted;

impl Check for InterpretedAgainstEmitted {
    /// Both run the same tape, so they agree to the bit, on `f64` and on
    /// intervals; a code-generation bug shows as a mismatch. The spec is
    /// read as `vitrum nominal --spec` reads it, and the scenario's
    /// parameters are copied by name.
    fn run<M: Model + Clone + 'static>(self, m: &M, d: &Domain) {
        let path = std::path::Path::new(d.source.spec_path);
        let mut read = Interpreted::from_file(path).unwrap_or_else(|e| panic!("{e}"));
        let names = m.params().names();
        assert_eq!(read.params().names(), names);
        for (i, name) in names.iter().enumerate() {
            assert!(read.params_mut().set_by_name(name, m.params().get(i)));
        }
        assert_eq!((read.name(), read.mechanical()), (m.name(), m.mechanical()));
        assert_eq!(
            [read.nq(), read.ns(), read.nw(), read.n_points()],
            [m.nq(), m.ns(), m.nw(), m.n_points()]
        );
        assert_eq!(read.hessian_rows(), m.hessian_rows());
        assert_eq!(read.piece_names(), m.piece_names());
        assert_eq!(read.measure_names(), m.measure_names());
        assert_eq!(read.piece_measures(), m.piece_measures());
        assert_eq!(read.piece_negations(), m.piece_negations());
        assert_eq!(read.payload_names(), m.payload_names());
        assert_eq!(read.function_outputs(), m.function_outputs());
        assert_eq!(
            m.function_outputs().len(),
            15,
            "every generated function is compared"
        );
        let r = [0.0001, 0.3, -0.02];
        for z in d.points(20, 200) {
            compare(m, &read, &z, &r);
        }
        let widen = |x: &f64| Interval::new(x - 0.01, x + 0.01);
        for z in d.points(21, 20) {
            let z: Vec<Interval> = z.iter().map(widen).collect();
            compare(m, &read, &z, &r.map(|x| widen(&x)));
        }
    }
}

#[test]
fn the_emitted_code_agrees_with_the_interpreted_spec() {
    each_model(InterpretedAgainstEmitted);
}
