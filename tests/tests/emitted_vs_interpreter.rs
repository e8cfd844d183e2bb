//! The emitted Rust (compiled into `vitrum-models`) and the tape interpreter
//! (the same spec compiled at test time) agree on every function, on `f64`
//! and on intervals. Both run the same tape, so agreement is expected to the
//! bit; a code-generation bug shows up as a mismatch.

mod common;

use common::{disturbance, rng, state, workspace_file};
use vitrum::{Interval, Model, Scalar};
use vitrum_codegen::Compiled;
use vitrum_models::YoubotGlass;

type M = YoubotGlass;

fn compiled() -> Compiled {
    let path = workspace_file("models/youbot_glass.vitrum");
    let src = std::fs::read_to_string(&path).expect("spec file");
    vitrum_codegen::compile_str(&src)
        .unwrap_or_else(|d| panic!("{}", d.render(&src, "youbot_glass.vitrum")))
}

/// Calls the generated function `name` (point `r` only for `load_integrands`).
fn emitted<S: Scalar>(name: &str, s: &[S], w: &[S], r: &[S], out: &mut [S]) {
    let m = M::default();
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
        other => panic!("test does not know `{other}`"),
    }
}

fn compare<S: Scalar>(c: &Compiled, s: &[S], w: &[S], r: &[S]) {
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
        emitted(f.name, s, w, r, &mut generated);
        assert_eq!(
            interpreted, generated,
            "`{}` differs between tape and emitted code",
            f.name
        );
    }
}

#[test]
fn agree_bitwise_on_f64() {
    let c = compiled();
    let mut rg = rng(20);
    for _ in 0..200 {
        let (s, w) = (state(&mut rg), disturbance(&mut rg));
        compare(&c, &s, &w, &[0.0001, 0.3, -0.02]);
    }
}

#[test]
fn agree_on_intervals() {
    let c = compiled();
    let mut rg = rng(21);
    let widen = |x: f64| Interval::new(x - 0.01, x + 0.01);
    for _ in 0..20 {
        let (s, w) = (state(&mut rg).map(widen), disturbance(&mut rg).map(widen));
        let r = [0.0001, 0.3, -0.02].map(widen);
        compare(&c, &s, &w, &r);
    }
}

#[test]
fn function_names_match_the_trait() {
    let c = compiled();
    let names: Vec<&str> = c.functions.functions.iter().map(|f| f.name).collect();
    assert_eq!(
        names.len(),
        15,
        "every generated function is compared: {names:?}"
    );
    assert_eq!(c.functions.hessian_rows, M::HESSIAN_ROWS);
}
