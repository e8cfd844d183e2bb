//! Explicit dynamics (`states`, `der`): the state `s = (x, u)`, the
//! equations as written plus `der(u) = 0`, their derivatives, the generated
//! interface of a mechanism (zero mechanics), and every spec error located.

use vitrum_codegen::compile_str;
use vitrum_codegen::model::Dynamics;

/// A forced Van der Pol oscillator with a rate-controlled input u, a drift
/// on u, a disturbance and a constraint of states and inputs.
const VDP: &str = "model Vdp {
    states x[2];
    inputs u[1];
    disturbance w[2];
    parameter mu = 1.0, k = 0.5, umax = 1.0;
    let damping = mu * (1.0 - sqr(x[0])) * x[1];
    der(x[0]) = x[1] + w[0];
    der(x[1]) = -x[0] + damping + u[0] + w[1];
    der(u[0]) = -k * u[0];
    constraint speed = abs(x[1]) + abs(u[0]) <= 2.0 * umax;
}";

/// `function(s, w)` of the compiled spec, the parameters at their defaults.
fn eval(src: &str, function: &str, s: &[f64], w: &[f64]) -> Vec<f64> {
    let c = compile_str(src).unwrap_or_else(|e| panic!("{}", e.render(src, "spec.vitrum")));
    let mut inputs = [s, w].concat();
    inputs.extend(c.model.params.iter().map(|p| p.default));
    c.functions.get(function).tape.eval_f64(&inputs)
}

#[test]
fn the_state_is_x_then_u_and_f_is_the_equations() {
    let c = compile_str(VDP).expect("compiles");
    let m = &c.model;
    assert_eq!(m.dynamics, Dynamics::Explicit);
    assert_eq!((m.ns(), m.nq(), m.nw(), m.velocities()), (3, 1, 2, 0));
    let (s, w) = ([0.5, -0.3, 0.2], [0.01, -0.02]);
    let f = eval(VDP, "dynamics", &s, &w);
    let damping = (1.0 - 0.25) * -0.3;
    let expected = [-0.3 + 0.01, -0.5 + damping + 0.2 - 0.02, -0.5 * 0.2];
    for (a, b) in f.iter().zip(expected) {
        assert!((a - b).abs() < 1e-15, "f = {f:?}, expected {expected:?}");
    }
    // ∂f/∂s, row-major 3×3: ∂ẋ₁/∂x₁ = −1 − 2μ x₁ x₂, ∂ẋ₁/∂x₂ = μ(1 − x₁²).
    let jac = eval(VDP, "jac_s", &s, &w);
    let expected = [
        0.0,
        1.0,
        0.0,
        -1.0 + 2.0 * 0.5 * 0.3,
        0.75,
        1.0,
        0.0,
        0.0,
        -0.5,
    ];
    for (a, b) in jac.iter().zip(expected) {
        assert!((a - b).abs() < 1e-15, "jac_s = {jac:?}");
    }
    let jac_w = eval(VDP, "jac_w", &s, &w);
    assert_eq!(jac_w, [1.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
    // Only ẋ₁ is nonlinear: ∂²/∂x₀² = −2μ x₂, ∂²/∂x₀∂x₁ = −2μ x₀.
    assert_eq!(c.functions.hessian_rows, [1]);
    let h = eval(VDP, "hessians", &s, &w);
    let nz = 5;
    assert!((h[0] - 0.6).abs() < 1e-15 && (h[1] + 1.0).abs() < 1e-15);
    assert_eq!(h[nz], h[1]);
    assert!(
        h[2..nz]
            .iter()
            .chain(&h[nz + 1..])
            .all(|&x| x == 0.0 || x == h[1])
    );
}

#[test]
fn constraints_and_the_mechanics_follow_the_generated_interface() {
    let c = compile_str(VDP).expect("compiles");
    let names: Vec<_> = c.model.pieces().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["speed[++]", "speed[+-]", "speed[-+]", "speed[--]"]);
    let s = [0.5, -0.3, 0.2];
    let pieces = eval(VDP, "constraints", &s, &[0.0; 2]);
    let expected = [
        -0.3 + 0.2 - 2.0,
        -0.3 - 0.2 - 2.0,
        0.3 + 0.2 - 2.0,
        0.3 - 0.2 - 2.0,
    ];
    for (a, b) in pieces.iter().zip(expected) {
        assert!((a - b).abs() < 1e-15, "pieces {pieces:?}");
    }
    assert_eq!(
        eval(VDP, "constraint_jac", &s, &[0.0; 2])[..3],
        [0.0, 1.0, 1.0]
    );
    // The same functions as a mechanism's, of the sizes the runtime expects:
    // Γ (NQ × NQ), h (NQ) and the energies zero, no points, no loads.
    for (function, expected) in [
        ("mass_matrix", vec![0.0]),
        ("bias", vec![0.0]),
        ("energy", vec![0.0, 0.0]),
        ("points", vec![]),
        ("loads", vec![]),
    ] {
        assert_eq!(eval(VDP, function, &s, &[0.0; 2]), expected, "{function}");
    }
    let rust = c.rust();
    for line in [
        "const NQ: usize = 1;",
        "const NS: usize = 3;",
        "const NW: usize = 2;",
        "fn nq(&self) -> usize { 1 }",
        "fn ns(&self) -> usize { 3 }",
        "fn nw(&self) -> usize { 2 }",
        "fn mechanical(&self) -> bool { false }",
        "fn hessian_rows(&self) -> &[usize] { &[1] }",
    ] {
        assert!(rust.contains(line), "`{line}` not in the generated code");
    }
}

#[test]
fn a_control_entering_additively_is_the_rate_of_an_input_state() {
    // The double integrator ẍ = a: the velocity is the input state, so the
    // runtime's piecewise-constant control v is the acceleration.
    let src = "model Di { states x[1]; inputs vel[1]; der(x[0]) = vel[0]; }";
    let c = compile_str(src).expect("compiles");
    assert_eq!((c.model.ns(), c.model.nq(), c.model.nw()), (2, 1, 0));
    assert_eq!(eval(src, "dynamics", &[0.3, 0.7], &[]), [0.7, 0.0]);
    assert!(c.functions.hessian_rows.is_empty());
}

/// The single error of `src`, rendered, located at `at`'s first occurrence
/// from the first of `after` on, with a caret under it, saying `message`.
fn only_error(src: &str, (after, at): (&str, &str), message: &str) {
    let errors = compile_str(src)
        .err()
        .unwrap_or_else(|| panic!("accepted:\n{src}"));
    let error = errors.render(src, "spec.vitrum");
    assert_eq!(errors.iter().count(), 1, "{error}");
    let from = src.find(after).expect("context in the spec");
    let offset = from + src[from..].find(at).expect("text in the spec");
    let column = offset - src[..offset].rfind('\n').map_or(0, |n| n + 1) + 1;
    let line = src[..offset].matches('\n').count() + 1;
    let place = format!("spec.vitrum:{line}:{column}: error: ");
    assert!(error.starts_with(&place), "expected at {place}\n{error}");
    assert!(error.contains(message), "expected `{message}` in\n{error}");
    let caret = format!("{}\n", "^".repeat(at.chars().count()));
    assert!(error.contains(&caret), "caret under `{at}` in\n{error}");
}

#[test]
fn spec_errors_of_explicit_dynamics_are_located() {
    let di = |extra: &str| {
        format!(
            "model Di {{\n    states x[2];\n    inputs u[1];\n    parameter a = 1.0;\n    \
             der(x[0]) = x[1];\n    {extra}\n}}"
        )
    };
    only_error(
        &di("der(x[1]) = u[0];\n    der(y[0]) = 1.0;"),
        ("", "y"),
        "unknown name `y`",
    );
    only_error(
        &di(""),
        ("", "x"),
        "the state `x[1]` has no equation: write `der(x[1]) = …;`",
    );
    only_error(
        &di("der(x[1]) = u[0];\n    der(x[0]) = 2.0;"),
        ("x[0]) = 2.0", "x[0]"),
        "`der(x[0])` is given twice (line 5)",
    );
    only_error(
        &di("der(x[1]) = u[0];\n    der(a) = 1.0;"),
        ("der(a)", "a"),
        "`der` takes a state or input entry, such as `der(x[0])`",
    );
    only_error(
        &di("der(x[1]) = u[0];\n    der(x[2]) = 1.0;"),
        ("x[2]) = 1.0", "2"),
        "index 2 is out of range: `x` has 2 entries",
    );
    only_error(
        &di("der(x[1]) = [u[0], 1.0];"),
        ("", "[u[0], 1.0]"),
        "expected a scalar, found a 2-vector",
    );
    only_error(
        &di("der(x[1]) = u[0];\n    body b { mass: 1.0, position: x[0] * ex }"),
        (" b {", "b"),
        "explicit dynamics (`states`) have no bodies",
    );
    only_error(
        &di("der(x[1]) = u[0];\n    coordinates q[1];"),
        ("", "q"),
        "a model has either `coordinates` (dynamics derived from bodies) or `states`",
    );
    only_error(
        &di("disturbance w[1] on velocity;\n    der(x[1]) = u[0] + w[0];"),
        ("", "velocity"),
        "in explicit dynamics the disturbance enters where the equations use it: drop `on …`",
    );
    only_error(
        "model Di {\n    states x[1];\n    der(x[0]) = 1.0;\n}",
        ("", "Di"),
        "the model declares no `inputs`",
    );
}

#[test]
fn a_mechanism_has_no_der_and_says_where_its_disturbance_enters() {
    let arm = |extra: &str| {
        format!(
            "model Arm {{\n    coordinates q[1];\n    inputs u[1];\n    {extra}\n    \
             body b {{ mass: 1.0, position: rot_z(q[0]) * ex }}\n}}"
        )
    };
    only_error(
        &arm("der(q[0]) = 1.0;"),
        ("", "der"),
        "`der` gives the equations of explicit dynamics: declare `states x[n];` first",
    );
    only_error(
        &arm("disturbance w[1];"),
        ("", "w"),
        "say where the disturbance enters the mechanics: `on velocity`",
    );
}
