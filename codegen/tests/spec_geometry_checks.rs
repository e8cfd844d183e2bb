//! The spec checks on geometry: positions, origins and frames of the
//! coordinates and parameters only, constant gravity, frames that are
//! rotations. Each error must be located on the offending expression.

use vitrum_codegen::compile_str;

/// A one-body arm; `GRAVITY`, `POSITION` and `FRAME` are replaced.
const ARM: &str = "model Arm {
    coordinates q[2];
    inputs u[2];
    disturbance w[2] on torque;
    parameter g = 9.81, m = 1.0, l = 0.4, a = 0.3;
    gravity = GRAVITY;
    let S1 = rot_z(q[0]);
    body link {
        mass: m,
        inertia: diag(1e-2, 2e-2, 3e-2),
        position: POSITION,
        frame: FRAME,
    }
}";

/// A turning arm with a tray; `ORIGIN`, `FRAME` and `TIP` (the position of a
/// point mass after the tray) are replaced.
const TRAY: &str = "model Tray {
    coordinates q[1];
    inputs u[1];
    disturbance w[1] on velocity;
    parameter g = 9.81, rho = 1000.0, l = 0.5;
    gravity = -g * ez;
    let S1 = rot_z(q[0]);
    payload tray: box {
        density: rho,
        origin: ORIGIN,
        frame: FRAME,
        x: 0.0..0.2,
        y: -0.1..0.1,
        z: 0.0..0.05,
    }
    body tip { mass: 0.1, position: TIP }
}";

fn arm(gravity: &str, position: &str, frame: &str) -> String {
    ARM.replace("GRAVITY", gravity)
        .replace("POSITION", position)
        .replace("FRAME", frame)
}

fn tray(origin: &str, frame: &str, tip: &str) -> String {
    TRAY.replace("ORIGIN", origin)
        .replace("FRAME", frame)
        .replace("TIP", tip)
}

/// The single error of `src`, rendered (`spec.vitrum:line:col: error: …`),
/// after asserting that it is located at `expr`'s first occurrence in `src`,
/// with a caret under all of it, and says `message`.
fn only_error_at(src: &str, expr: &str, message: &str) -> String {
    let errors = compile_str(src)
        .err()
        .unwrap_or_else(|| panic!("accepted:\n{src}"));
    let error = errors.render(src, "spec.vitrum");
    assert_eq!(errors.iter().count(), 1, "{error}");
    let offset = src.find(expr).expect("expression in the spec");
    let line = src[..offset].matches('\n').count() + 1;
    let column = offset - src[..offset].rfind('\n').map_or(0, |n| n + 1) + 1;
    let place = format!("spec.vitrum:{line}:{column}: error: ");
    assert!(error.starts_with(&place), "expected at {place}\n{error}");
    assert!(error.contains(message), "expected `{message}` in\n{error}");
    let caret = format!("{}\n", "^".repeat(expr.chars().count()));
    assert!(error.contains(&caret), "caret under `{expr}` in\n{error}");
    error
}

const GRAVITY: &str = "-g * ez";
const POSITION: &str = "l / 2.0 * (S1 * ex)";
const FRAME: &str = "S1 * rot_x(q[1])";

#[test]
fn geometry_of_coordinates_and_parameters_is_accepted() {
    for frame in [
        FRAME,
        "rot_x(a)",
        "transpose(S1) * rot_y(q[1] - a)",
        "rot_x(q[0]) * rot_z(2.0 * q[1]) * rot_y(pi / 3.0)",
        "diag(1.0, 1.0, 1.0)",
    ] {
        let src = arm(GRAVITY, POSITION, frame);
        assert!(compile_str(&src).is_ok(), "rejected frame `{frame}`");
    }
    assert!(compile_str(&arm("[0.0, -a * g, -g]", POSITION, FRAME)).is_ok());
    let src = tray("l * (S1 * ex)", "S1", "tray.centroid + l * (S1 * ey)");
    assert!(compile_str(&src).is_ok());
}

#[test]
fn geometry_depending_on_an_input_a_disturbance_or_a_load_is_an_error() {
    let input = "(l + 0.01 * u[1]) * (S1 * ex)";
    let disturbance = "rot_z(q[0] + w[1])";
    let origin = "(l + w[0]) * (S1 * ex)";
    let payload_frame = "S1 * rot_x(w[0])";
    let load = "l * (S1 * ex) + 1e-3 * tray.force";
    let cases = [
        (
            arm(GRAVITY, input, FRAME),
            input,
            "the position of body `link` depends on `u[1]` (an input): positions and frames \
             may depend only on the coordinates, parameters and numbers",
        ),
        (
            arm(GRAVITY, POSITION, disturbance),
            disturbance,
            "the frame of body `link` depends on `w[1]` (a disturbance)",
        ),
        (
            tray(origin, "S1", "l * ez"),
            origin,
            "the origin of payload `tray` depends on `w[0]` (a disturbance)",
        ),
        (
            tray("l * (S1 * ex)", payload_frame, "l * ez"),
            payload_frame,
            "the frame of payload `tray` depends on `w[0]` (a disturbance)",
        ),
        (
            tray("l * (S1 * ex)", "S1", load),
            load,
            "(through a payload's force or moment)",
        ),
    ];
    for (src, expr, message) in cases {
        only_error_at(&src, expr, message);
    }
}

#[test]
fn gravity_depending_on_the_state_or_an_input_is_an_error() {
    for (gravity, culprit) in [
        ("-g * (rot_x(q[0]) * ez)", "`q[0]` (a coordinate)"),
        ("-g * ez + [0.0, 0.0, u[0]]", "`u[0]` (an input)"),
    ] {
        let message = format!(
            "gravity depends on {culprit}: it must be constant, using only numbers and parameters"
        );
        only_error_at(&arm(gravity, POSITION, FRAME), gravity, &message);
    }
}

#[test]
fn frame_that_is_not_orthonormal_is_an_error() {
    for frame in ["S1 + rot_x(q[1])", "1.01 * S1", "diag(1.0, 1.0, cos(q[1]))"] {
        let src = arm(GRAVITY, POSITION, frame);
        let message = "the frame of body `link` is not a rotation: at q = [";
        let error = only_error_at(&src, frame, message);
        assert!(
            error.contains("the largest entry of |SᵀS − I| is "),
            "{error}"
        );
    }
}

#[test]
fn reflected_frame_is_an_error() {
    let frame = "S1 * diag(1.0, -1.0, 1.0)";
    let src = tray("l * (S1 * ex)", frame, "l * ez");
    let message = "the frame of payload `tray` is not a rotation: at q = [";
    let error = only_error_at(&src, frame, message);
    assert!(error.contains("det S = -1 (a reflection)"), "{error}");
}
