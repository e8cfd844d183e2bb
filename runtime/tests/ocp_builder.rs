//! The nominal OCP built in Rust: the builder gives the scenario file's
//! spec of the case study, refuses bad input naming the field, and
//! `solve_nominal` is `Err` for bad input only — a solve that fails is a
//! status.

use std::f64::consts::FRAC_PI_2;
use vitrum::ocp::{
    Backoffs, Guess, OcpBuilder, OcpSpec, PathConstraints, Problem, Start, at_rest,
    solve_multistart, solve_nominal,
};
use vitrum::scenario::Scenario;
use vitrum::sqp::{SqpSettings, SqpStatus};
use vitrum_models::{YOUBOT_GLASS_SCENARIO, YoubotGlass};

/// `models/youbot_glass.toml` in Rust.
fn case_study(m: &YoubotGlass) -> OcpBuilder {
    OcpSpec::builder()
        .initial(at_rest(m, &[0.0, 0.0, 0.5]))
        .target(at_rest(m, &[FRAC_PI_2, 0.0, FRAC_PI_2]))
        .theta([(-2.95, 2.95), (-1.13, 1.57), (-2.88, 2.88)])
        .u([(-10.0, 10.0), (-10.0, 10.0), (-1.0, 1.0)])
        .v([(-20.0, 20.0); 3])
        .path_constraints(PathConstraints::Steps)
}

#[test]
fn the_builder_gives_the_spec_of_the_scenario_file() {
    let m = YoubotGlass::default();
    let built = case_study(&m).build(&m).unwrap();
    let scenario = Scenario::from_toml_str(YOUBOT_GLASS_SCENARIO, "youbot_glass.toml").unwrap();
    let resolved = scenario.resolve(&mut YoubotGlass::default()).unwrap();
    assert_eq!(built, resolved);
}

#[test]
fn bad_input_is_an_error_naming_the_field() {
    let m = YoubotGlass::default();
    let err = |b: OcpBuilder| b.build(&m).unwrap_err().to_string();
    assert_eq!(err(OcpSpec::builder()), "initial: must be given");
    let reversed = [(-2.95, 2.95), (1.57, -1.13), (-2.88, 2.88)];
    assert_eq!(
        err(case_study(&m).theta(reversed)),
        "theta[1]: empty bound: lo = 1.57 > hi = -1.13"
    );
    assert_eq!(
        err(case_study(&m).v([(-20.0, 20.0); 2])),
        "v: needs 3 bounds (one per coordinate), got 2"
    );
    assert_eq!(
        err(case_study(&m).initial([0.0; 8])),
        "initial: needs 9 entries (one per state component), got 8"
    );
    let mut nan = at_rest(&m, &[0.0, 0.0, 0.5]);
    nan[4] = f64::NAN;
    assert_eq!(
        err(case_study(&m).initial(nan)),
        "initial.theta_dot[1]: must be a finite number, got NaN"
    );
    assert_eq!(
        err(case_study(&m).target(at_rest(&m, &[3.0, 0.0, FRAC_PI_2]))),
        "target.theta[0]: 3 is outside theta[0] = [-2.95, 2.95]"
    );
    assert_eq!(
        err(case_study(&m).time((0.0, 10.0))),
        "time: the final time needs 0 < lo ≤ hi < inf, got [0, 10]"
    );
    assert_eq!(
        err(case_study(&m).intervals(0)),
        "intervals: needs at least 1 interval, got 0"
    );
    assert_eq!(
        err(case_study(&m).initial_time(20.0)),
        "initial_time: 20 is outside time = [0.05, 10]"
    );
    // A fixed boundary state that breaks the glass (τ = 1 kPa) …
    let mut weak = YoubotGlass::default();
    weak.params.tau = 1e3;
    let e = case_study(&weak).build(&weak).unwrap_err();
    assert_eq!(e.field, "initial");
    assert!(matches!(e.problem, Problem::Violates { .. }), "{e}");
    assert!(
        (e.to_string()).starts_with("initial: the initial state violates `sigma_x["),
        "{e}"
    );
    // … is judged only where the pieces are imposed.
    let off = case_study(&weak).path_constraints(PathConstraints::Off);
    off.build(&weak).unwrap();
}

#[test]
fn solving_refuses_bad_input_and_reports_a_failed_solve_as_its_status() {
    let m = YoubotGlass::default();
    let nodes = case_study(&m).path_constraints(PathConstraints::Nodes);
    let spec = nodes.build(&m).unwrap();
    let settings = SqpSettings {
        max_iterations: 2,
        ..SqpSettings::default()
    };
    let solve = |spec: OcpSpec, guess| solve_nominal(&m, spec, guess, &settings, 1, |_| {});
    // A spec written field by field is checked too.
    let mut bad = spec.clone();
    bad.u[2] = (1.0, -1.0);
    let e = solve(bad, None).unwrap_err();
    assert_eq!(e.to_string(), "u[2]: empty bound: lo = 1 > hi = -1");
    let mut tightened = spec.clone();
    tightened.backoffs = Some(Backoffs {
        pieces: Vec::new(),
        states: Vec::new(),
        inputs: Vec::new(),
    });
    let e = solve(tightened, None).unwrap_err();
    assert_eq!(
        e.to_string(),
        "backoffs.pieces: needs 101 rows (one per sample), got 0"
    );
    // A guess made for another problem.
    let mut coarse = spec.clone();
    coarse.intervals = 5;
    let (s, v) = (vec![vec![0.0; 9]; 6], vec![vec![0.0; 3]; 5]);
    let guess = Guess::new(&coarse, 9, 3, s, v, 1.0).unwrap();
    let e = solve(spec.clone(), Some(guess.clone())).unwrap_err();
    assert_eq!(
        e.to_string(),
        "nodes.s: needs 11 rows (one per node), got 6"
    );
    let starts = vec![Start::InitialTime(1.0), Start::Guess(guess)];
    let e = solve_multistart(&m, &spec, starts, &settings, 1, |_, _| {}).unwrap_err();
    assert_eq!(e.field, "starts[1].nodes.s");
    let e = solve_multistart(&m, &spec, Vec::new(), &settings, 1, |_, _| {}).unwrap_err();
    assert_eq!(e.to_string(), "starts: needs at least 1 start, got 0");
    // Two SQP iterations do not solve it: that is an outcome, not an error.
    let sol = solve(spec, None).unwrap();
    assert_eq!(sol.status, SqpStatus::MaxIterations, "{}", sol.message);
}
