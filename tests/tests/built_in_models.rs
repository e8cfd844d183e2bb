//! The generic checks every built-in model passes (`vitrum_models::NAMES`),
//! written once over `vitrum::Model`: each derivative against central
//! differences of the function it differentiates, the emitted code against
//! the tape interpreter of the same spec (bit for bit, on `f64` and on
//! intervals), interval evaluations enclosing the points of their box, and —
//! for mechanisms only — the mechanics: Γ symmetric positive definite,
//! `Ek = ½ θ̇ᵀΓθ̇` and the power balance `d(Ek + Ep)/dt = θ̇ᵀu`. Explicit
//! dynamics (`Model::MECHANICAL` false) have no mass matrix, energy or
//! inputs acting as forces (their Γ, h and energies are zero by
//! construction), so the mechanics are skipped for them.
//!
//! States are sampled uniformly in [−1, 1] per entry (seeded): derivatives
//! and enclosures hold everywhere, not only in an operating range (the
//! youBot-specific tests cover that).

mod common;

use common::{central_difference, rng, workspace_file};
use rand::RngExt;
use vitrum::{Interval, Model, Scalar};
use vitrum_codegen::Compiled;
use vitrum_models::{NAMES, SPEC_FILES, WithModel, with_model};

/// Sampled states per model and check.
const STATES: usize = 40;

/// Runs every check on `model`, `spec` its compiled spec file.
struct Checks<'a> {
    name: &'a str,
    spec: &'a Compiled,
}

impl WithModel for Checks<'_> {
    type Output = ();
    fn run<M: Model + Clone + 'static>(self, model: M) {
        derivatives_match_finite_differences(self.name, &model);
        emitted_code_matches_the_tape(self.name, &model, self.spec);
        intervals_enclose_their_points(self.name, &model);
        if M::MECHANICAL {
            mechanics_hold(self.name, &model);
        }
    }
}

#[test]
fn every_built_in_model_passes_the_generic_checks() {
    assert_eq!(NAMES.len(), SPEC_FILES.len());
    for (name, file) in NAMES.iter().zip(SPEC_FILES) {
        let path = workspace_file(&format!("models/{file}"));
        let src = std::fs::read_to_string(&path).expect("spec file");
        let spec = vitrum_codegen::compile_str(&src)
            .unwrap_or_else(|d| panic!("{}", d.render(&src, file)));
        with_model(name, Checks { name, spec: &spec }).expect("a built-in model");
    }
}

/// A generated function by name, on any scalar.
fn call<M: Model, S: Scalar>(m: &M, name: &str, s: &[S], w: &[S], r: &[S], out: &mut [S]) {
    match name {
        "dynamics" => m.dynamics(s, w, out),
        "jac_s" => m.jac_s(s, w, out),
        "jac_w" => m.jac_w(s, w, out),
        "hessians" => m.hessians(s, w, out),
        "mass_matrix" => m.mass_matrix(s, w, out),
        "bias" => m.bias(s, w, out),
        "energy" => m.energy(s, w, out),
        "points" => m.points(s, w, out),
        "constraints" => m.constraints(s, w, out),
        "constraint_jac" => m.constraint_jac(s, w, out),
        "constraint_hessians" => m.constraint_hessians(s, w, out),
        "measures" => m.measures(s, w, out),
        "bounds" => m.bounds(s, w, out),
        "loads" => m.loads(s, w, out),
        "load_integrands" => m.load_integrands(s, w, r, out),
        other => panic!("the generic checks do not know `{other}`"),
    }
}

/// `z = (s, w)` with every entry uniform in [−1, 1].
fn sample_z<M: Model>(r: &mut impl RngExt) -> Vec<f64> {
    (0..M::NS + M::NW)
        .map(|_| r.random_range(-1.0..1.0))
        .collect()
}

/// `name(s, w)` at `z = (s, w)`, `n` outputs.
fn at<M: Model>(m: &M, name: &str, n: usize, z: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; n];
    call(m, name, &z[..M::NS], &z[M::NS..], &[], &mut out);
    out
}

/// `∂f/∂z = [∂f/∂s | ∂f/∂w]` (rows of NS + NW) of `f` = `dynamics`, or
/// `∂c/∂s` (rows of NS) of the constraint pieces.
fn jac_z<M: Model>(m: &M, of_dynamics: bool, z: &[f64]) -> Vec<f64> {
    let (ns, nw) = (M::NS, M::NW);
    if of_dynamics {
        let (js, jw) = (at(m, "jac_s", ns * ns, z), at(m, "jac_w", ns * nw, z));
        (0..ns)
            .flat_map(|i| {
                js[i * ns..(i + 1) * ns]
                    .iter()
                    .chain(&jw[i * nw..(i + 1) * nw])
            })
            .copied()
            .collect()
    } else {
        // ∂c/∂w is not generated: the pieces' Hessians are checked in their
        // s-block.
        at(m, "constraint_jac", M::CONSTRAINTS.len() * ns, z)
    }
}

/// `analytic` (rows of `width`, columns `0..cols`) against central
/// differences of `f` at z, relative to each row's largest entry.
fn assert_jacobian(
    what: &str,
    analytic: &[f64],
    width: usize,
    cols: usize,
    f: impl Fn(&[f64]) -> Vec<f64>,
    z: &[f64],
) {
    for j in 0..cols {
        let fd = central_difference(&f, z, j, 1e-6);
        for (i, d) in fd.iter().enumerate() {
            let row = &analytic[i * width..(i + 1) * width];
            let scale = row.iter().fold(1.0_f64, |a, b| a.max(b.abs()));
            let a = row[j];
            assert!(
                (a - d).abs() <= 1e-6 * scale,
                "{what}[{i}][{j}] = {a:e}, finite difference {d:e} at z = {z:?}"
            );
        }
    }
}

fn derivatives_match_finite_differences<M: Model>(name: &str, m: &M) {
    let (ns, nz, np) = (M::NS, M::NS + M::NW, M::CONSTRAINTS.len());
    let mut r = rng(31);
    for _ in 0..STATES {
        let z = sample_z::<M>(&mut r);
        let f = |z: &[f64]| at(m, "dynamics", ns, z);
        assert_jacobian(
            &format!("{name}: ∂f/∂z"),
            &jac_z(m, true, &z),
            nz,
            nz,
            f,
            &z,
        );
        // Rows outside HESSIAN_ROWS have a zero Hessian; the others their block.
        let blocks = at(m, "hessians", M::HESSIAN_ROWS.len() * nz * nz, &z);
        let mut hess = vec![0.0; ns * nz * nz];
        for (b, &row) in M::HESSIAN_ROWS.iter().enumerate() {
            hess[row * nz * nz..(row + 1) * nz * nz]
                .copy_from_slice(&blocks[b * nz * nz..(b + 1) * nz * nz]);
        }
        let jac = |z: &[f64]| jac_z(m, true, z);
        assert_jacobian(&format!("{name}: ∇²f"), &hess, nz, nz, jac, &z);

        let c = |z: &[f64]| at(m, "constraints", np, z);
        assert_jacobian(
            &format!("{name}: ∂c/∂s"),
            &jac_z(m, false, &z),
            ns,
            ns,
            c,
            &z,
        );
        let chess = at(m, "constraint_hessians", np * nz * nz, &z);
        // The s-columns of each ∇²c row, against differences of ∂c/∂s.
        let s_block: Vec<f64> = (0..np * nz)
            .filter(|k| k % nz < ns)
            .flat_map(|k| chess[k * nz..k * nz + ns].to_vec())
            .collect();
        let cjac = |z: &[f64]| jac_z(m, false, z);
        assert_jacobian(&format!("{name}: ∇²c"), &s_block, ns, ns, cjac, &z);
    }
}

fn emitted_code_matches_the_tape<M: Model>(name: &str, m: &M, c: &Compiled) {
    fn compare<M: Model, S: Scalar>(name: &str, m: &M, c: &Compiled, s: &[S], w: &[S], r: &[S]) {
        let params: Vec<S> = c
            .model
            .params
            .iter()
            .map(|p| S::from_f64(p.default))
            .collect();
        let mut work = Vec::new();
        for f in &c.functions.functions {
            let mut inputs = [s, w, &params].concat();
            if f.reads_point {
                inputs.extend_from_slice(r);
            }
            let mut interpreted = vec![S::from_f64(0.0); f.n_out()];
            f.tape.eval(&inputs, &mut interpreted, &mut work);
            let mut generated = vec![S::from_f64(0.0); f.n_out()];
            call(m, f.name, s, w, r, &mut generated);
            assert_eq!(
                interpreted, generated,
                "{name}: `{}` differs between tape and emitted code",
                f.name
            );
        }
    }
    let mut rg = rng(32);
    let r = [0.01, 0.02, -0.03];
    for _ in 0..STATES {
        let z = sample_z::<M>(&mut rg);
        compare(name, m, c, &z[..M::NS], &z[M::NS..], &r);
        let boxed: Vec<Interval> = z
            .iter()
            .map(|&x| Interval::new(x - 0.01, x + 0.01))
            .collect();
        let ri = r.map(Interval::point);
        compare(name, m, c, &boxed[..M::NS], &boxed[M::NS..], &ri);
    }
}

/// The functions the runtime's bounder evaluates on boxes.
const ENCLOSED: [&str; 4] = ["dynamics", "jac_s", "constraints", "constraint_jac"];

fn intervals_enclose_their_points<M: Model>(name: &str, m: &M) {
    let (ns, nz) = (M::NS, M::NS + M::NW);
    let sizes = [ns, ns * ns, M::CONSTRAINTS.len(), M::CONSTRAINTS.len() * ns];
    let mut r = rng(33);
    for _ in 0..STATES {
        let centre = sample_z::<M>(&mut r);
        let radius = r.random_range(0.0..0.3);
        let boxed: Vec<Interval> = centre
            .iter()
            .map(|&x| Interval::new(x - radius, x + radius))
            .collect();
        for (function, n) in ENCLOSED.into_iter().zip(sizes) {
            let mut enclosure = vec![Interval::point(0.0); n];
            call(m, function, &boxed[..ns], &boxed[ns..], &[], &mut enclosure);
            for _ in 0..20 {
                let z: Vec<f64> = (0..nz)
                    .map(|i| r.random_range(boxed[i].lo()..=boxed[i].hi()))
                    .collect();
                for (k, (x, e)) in at(m, function, n, &z).iter().zip(&enclosure).enumerate() {
                    assert!(
                        e.lo() <= *x && *x <= e.hi(),
                        "{name}: `{function}`[{k}] = {x} outside {e:?} at z = {z:?}"
                    );
                }
            }
        }
    }
}

/// Mechanisms only: Γ is symmetric positive definite (a Cholesky
/// factorisation exists), `Ek = ½ θ̇ᵀΓθ̇`, and along `ṡ = f(s, 0)` the
/// energy changes by the inputs' power, `d(Ek + Ep)/dt = θ̇ᵀu`.
fn mechanics_hold<M: Model>(name: &str, m: &M) {
    let nq = M::NQ;
    let mut r = rng(34);
    for _ in 0..STATES {
        let mut z = sample_z::<M>(&mut r);
        z[M::NS..].fill(0.0);
        let gamma = at(m, "mass_matrix", nq * nq, &z);
        let mut l = vec![0.0; nq * nq];
        for j in 0..nq {
            for i in j..nq {
                let s: f64 = (0..j).map(|k| l[i * nq + k] * l[j * nq + k]).sum();
                let a = gamma[i * nq + j];
                assert!(
                    (a - gamma[j * nq + i]).abs() <= 1e-12 * a.abs().max(1.0),
                    "{name}: Γ not symmetric"
                );
                if i == j {
                    assert!(a - s > 0.0, "{name}: Γ not positive definite at {z:?}");
                    l[i * nq + j] = (a - s).sqrt();
                } else {
                    l[i * nq + j] = (a - s) / l[j * nq + j];
                }
            }
        }
        let qd = &z[nq..2 * nq];
        let kinetic: f64 = 0.5
            * (0..nq * nq)
                .map(|k| qd[k / nq] * gamma[k] * qd[k % nq])
                .sum::<f64>();
        let energy = at(m, "energy", 2, &z);
        assert!(
            (energy[0] - kinetic).abs() <= 1e-10 * kinetic.max(1.0),
            "{name}: Ek = {} ≠ ½ θ̇ᵀΓθ̇ = {kinetic}",
            energy[0]
        );

        let f = at(m, "dynamics", M::NS, &z);
        let total = |h: f64| {
            let moved: Vec<f64> = z
                .iter()
                .zip(f.iter().chain(std::iter::repeat(&0.0)))
                .map(|(x, d)| x + h * d)
                .collect();
            at(m, "energy", 2, &moved).iter().sum::<f64>()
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
