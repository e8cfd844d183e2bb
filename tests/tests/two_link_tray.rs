//! The two-link arm with a tray held by friction (`two_link_tray.vitrum`):
//! its loads against the rigid-body balance written out by hand, and its
//! scenario's nominal optimum, which friction makes slower.
//!
//! Planar kinematics (angles about the world x axis, a = q1 + q2, the tray's
//! normal n = (0, −sin a, cos a), its tangent t = (0, cos a, sin a)): the
//! support point o = l1 (0, cos q1, sin q1) + l2 t, the tray's centroid
//! p = o + (c/2) n. With α = q̈1 + q̈2 the angular acceleration, the support's force and
//! moment about o are F = m (p̈ + g ez) and M = (p − o) × F + I α ex,
//! I = m (a² + c²)/12 about the centroid (the tray's footprint length a
//! along t, height c along n).

mod common;

use vitrum::ocp::{NominalSolution, OcpSpec, PathConstraints, solve_nominal};
use vitrum::scenario::Scenario;
use vitrum::sqp::{SqpSettings, SqpStatus};
use vitrum::{Model, Parameters};
use vitrum_models::{MODELS, TwoLinkTray};

fn scenario() -> (TwoLinkTray, OcpSpec) {
    let source = MODELS.iter().find(|m| m.name == "two-link-tray").unwrap();
    let scenario = Scenario::from_toml_str(source.scenario, source.scenario_file).unwrap();
    let mut model = TwoLinkTray::default();
    let spec = scenario.resolve(&mut model).unwrap();
    (model, spec)
}

fn solve(path_constraints: PathConstraints) -> NominalSolution {
    let (model, mut spec) = scenario();
    spec.path_constraints = path_constraints;
    let solution = solve_nominal(&model, spec, None, &SqpSettings::default(), 1, |_| {}).unwrap();
    assert_eq!(solution.status, SqpStatus::Solved, "{}", solution.message);
    solution
}

/// (F, M) of the support on the tray at state s, by the balance above.
fn balance(model: &TwoLinkTray, s: &[f64]) -> ([f64; 3], [f64; 3]) {
    let p = |name: &str| model.params().by_name(name).unwrap();
    let (g, l1, l2, a, b, c, rho) = (p("g"), p("l1"), p("l2"), p("a"), p("b"), p("c"), p("rho"));
    let mass = rho * a * b * c;
    let mut f = [0.0; 6];
    model.dynamics(s, &[0.0; 2], &mut f);
    let (q1, q2, d1, d2, dd1, dd2) = (s[0], s[1], s[2], s[3], f[2], f[3]);
    let (angle, rate, accel) = (q1 + q2, d1 + d2, dd1 + dd2);
    // p = l1 e(q1) + l2 e(a) + (c/2) e(a + π/2), e(φ) = (cos φ, sin φ) in
    // (y, z): ë(φ) = φ̈ e(φ + π/2) − φ̇² e(φ).
    let e = |phi: f64| [phi.cos(), phi.sin()];
    let accel_of = |len: f64, phi: f64, dphi: f64, ddphi: f64| {
        let (u, n) = (e(phi), e(phi + std::f64::consts::FRAC_PI_2));
        [0, 1].map(|k| len * (ddphi * n[k] - dphi * dphi * u[k]))
    };
    let half_pi = std::f64::consts::FRAC_PI_2;
    let terms = [
        accel_of(l1, q1, d1, dd1),
        accel_of(l2, angle, rate, accel),
        accel_of(c / 2.0, angle + half_pi, rate, accel),
    ];
    let pdd = [0, 1].map(|k| terms.iter().map(|t| t[k]).sum::<f64>());
    let force = [0.0, mass * pdd[0], mass * (pdd[1] + g)];
    // (p − o) = (c/2) n; the x component of (c/2) n × F, plus I α.
    let n = e(angle + half_pi);
    let inertia = mass * (a * a + c * c) / 12.0;
    let moment_x = c / 2.0 * (n[0] * force[2] - n[1] * force[1]) + inertia * accel;
    (force, [moment_x, 0.0, 0.0])
}

/// The generated loads equal the hand-written balance along the optimum
/// (and so does the friction cone built on them).
#[test]
fn the_loads_are_the_rigid_body_balance() {
    let (model, _) = scenario();
    let solution = solve(PathConstraints::Steps);
    let mut worst: f64 = 0.0;
    for s in &solution.fine.s {
        let mut loads = [0.0; 6];
        model.loads(s, &[0.0; 2], &mut loads);
        let (force, moment) = balance(&model, s);
        for (k, expected) in force.iter().chain(&moment).enumerate() {
            let scale = expected.abs().max(1.0);
            worst = worst.max((loads[k] - expected).abs() / scale);
        }
    }
    assert!(worst <= 1e-12, "loads differ from the balance by {worst:e}");
}

/// The optimum keeps the tray in its friction cone and on its footprint at
/// every sampled instant, friction binds (the unconstrained motion is
/// faster and slides the tray).
#[test]
fn the_tray_does_not_slide_or_tip_and_friction_costs_time() {
    let held = solve(PathConstraints::Steps);
    let free = solve(PathConstraints::Off);
    let max = |sol: &NominalSolution, k: usize| {
        (sol.fine.measures.iter()).fold(f64::NEG_INFINITY, |a, m| a.max(m[k]))
    };
    let (slide, tip) = (max(&held, 0), max(&held, 1));
    // Between the RK4 steps the constraint may be exceeded by what the
    // steps do not see: a fraction of the tray's weight below 1e-3.
    assert!(slide <= 1e-3 && tip <= 1e-3, "slide {slide}, tip {tip}");
    assert!(slide >= -1e-6, "friction does not bind: max slide {slide}");
    assert!(
        max(&free, 0) > 0.1,
        "the unconstrained optimum should slide the tray"
    );
    assert!(
        free.time < 0.95 * held.time,
        "T {} without friction limits, {} with",
        free.time,
        held.time
    );
}
