//! Scenario files applied to the youBot + glass plate model: the case study
//! resolves to the OCP of docs/problems.md, and every validation error names
//! its field, place and cause.

use vitrum::Model;
use vitrum::Parameters;
use vitrum::ocp::PathConstraints;
use vitrum::scenario::{Diagnostic, Scenario, ScenarioError};
use vitrum_models::{YOUBOT_GLASS_SCENARIO, YOUBOT_GLASS_TABLE_SCENARIO, YoubotGlass};

const FILE: &str = "youbot_glass.toml";

/// The case study with `from` replaced by `to` (which must occur once).
fn edited(from: &str, to: &str) -> String {
    assert_eq!(
        YOUBOT_GLASS_SCENARIO.matches(from).count(),
        1,
        "`{from}` must occur once"
    );
    YOUBOT_GLASS_SCENARIO.replace(from, to)
}

/// The validation errors of a scenario text, which must parse.
fn invalid(text: &str) -> Vec<Diagnostic> {
    let scenario = Scenario::from_toml_str(text, FILE).expect("parses");
    let mut model = YoubotGlass::default();
    match scenario.resolve(&mut model) {
        Err(ScenarioError::Invalid(d)) => d,
        other => panic!("expected validation errors, got {other:?}"),
    }
}

/// The only validation error of a scenario text.
fn one_invalid(text: &str) -> Diagnostic {
    let mut d = invalid(text);
    assert_eq!(d.len(), 1, "expected one error, got {d:#?}");
    d.remove(0)
}

/// The parse error of a scenario text, which must not parse.
fn parse_error(text: &str) -> Diagnostic {
    match Scenario::from_toml_str(text, FILE) {
        Err(ScenarioError::Parse(d)) => *d,
        other => panic!("expected a parse error, got {other:?}"),
    }
}

/// The 1-based line of the first occurrence of `needle` in `text`.
fn line_of(text: &str, needle: &str) -> usize {
    text[..text.find(needle).expect("present")]
        .matches('\n')
        .count()
        + 1
}

#[test]
fn case_study_resolves_to_the_paper_ocp() {
    let scenario = Scenario::from_toml_str(YOUBOT_GLASS_SCENARIO, FILE).unwrap();
    assert_eq!(scenario.model.as_deref(), Some("youbot-glass"));
    let mut model = YoubotGlass::default();
    let ocp = scenario.resolve(&mut model).unwrap();
    assert_eq!(model.params().by_name("tau"), Some(45e3));

    let half_pi = std::f64::consts::FRAC_PI_2;
    let fixed = |s: &[Option<f64>]| {
        s.iter()
            .map(|x| x.expect("every entry is fixed"))
            .collect::<Vec<_>>()
    };
    let (initial, target) = (fixed(&ocp.initial), fixed(&ocp.target));
    assert_eq!(initial[..6], [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]);
    assert_eq!(target[..6], [half_pi, 0.0, half_pi, 0.0, 0.0, 0.0]);
    // docs/model.md: the gravity-holding torque at θ = (0, 0, 0.5) is (0, 4.699, 0).
    let u0 = &initial[6..];
    assert!(
        u0[0].abs() < 1e-12 && (u0[1] - 4.699).abs() < 1e-3 && u0[2].abs() < 1e-9,
        "{u0:?}"
    );
    // Both boundary states are at rest: θ̈ = Γ⁻¹(h + u) = 0.
    for s in [&initial, &target] {
        let mut f = [0.0; 9];
        model.dynamics(s, &[0.0; 3], &mut f);
        assert!(f.iter().all(|x| x.abs() < 1e-9), "{f:?}");
    }
    assert_eq!(ocp.theta, [(-2.95, 2.95), (-1.13, 1.57), (-2.88, 2.88)]);
    assert!(
        ocp.theta_dot
            .iter()
            .all(|&(lo, hi)| lo == f64::NEG_INFINITY && hi == f64::INFINITY)
    );
    assert_eq!(ocp.u, [(-10.0, 10.0), (-10.0, 10.0), (-1.0, 1.0)]);
    assert_eq!(ocp.v, [(-20.0, 20.0); 3]);
    assert_eq!(ocp.time, (0.05, 10.0));
    assert_eq!((ocp.intervals, ocp.steps_per_interval), (10, 10));
    assert_eq!(ocp.path_constraints, PathConstraints::Steps);
    assert_eq!(ocp.initial_time, 1.0);
}

#[test]
fn table_scenario_differs_only_in_tau() {
    let mut a = YoubotGlass::default();
    let mut b = YoubotGlass::default();
    let ocp_a = Scenario::from_toml_str(YOUBOT_GLASS_SCENARIO, FILE)
        .unwrap()
        .resolve(&mut a)
        .unwrap();
    let table =
        Scenario::from_toml_str(YOUBOT_GLASS_TABLE_SCENARIO, "youbot_glass_table.toml").unwrap();
    let ocp_b = table.resolve(&mut b).unwrap();
    assert_eq!(ocp_a, ocp_b);
    assert_eq!(b.params().by_name("tau"), Some(45e6));
}

/// `Scenario::load` reads the file it is given and keeps its path and text
/// to place the errors found later: an edited copy of the case study on
/// disk fails to resolve at its own line, under its own path; a missing
/// file is a read error.
#[test]
fn loaded_files_place_their_errors_under_their_path() {
    let text = edited("[-1.13, 1.57]", "[1.57, -1.13]");
    let path = std::env::temp_dir().join(format!("vitrum-scenario-{}.toml", std::process::id()));
    std::fs::write(&path, &text).unwrap();
    let loaded = Scenario::load(&path);
    std::fs::remove_file(&path).unwrap();
    let scenario = loaded.unwrap();
    let shown = path.display().to_string();
    assert_eq!(scenario.source_path(), Some(shown.as_str()));
    let err = scenario.resolve(&mut YoubotGlass::default()).unwrap_err();
    let [d] = err.diagnostics() else {
        panic!("expected one error, got {err}");
    };
    assert_eq!(d.path, shown);
    assert_eq!(d.field, "bounds.theta[1]");
    assert_eq!(d.location, Some((line_of(&text, "[1.57, -1.13]"), 25)));

    let missing = std::env::temp_dir().join("vitrum-no-such-scenario.toml");
    let err = Scenario::load(&missing).unwrap_err();
    assert!(matches!(err, ScenarioError::Read { .. }));
    assert!(
        err.to_string()
            .starts_with("cannot read the scenario file `"),
        "{err}"
    );
}

#[test]
fn free_entries_are_left_to_the_solver() {
    let text = edited(
        "theta = [1.5707963267948966, 0.0, 1.5707963267948966]\ntheta_dot = [0.0, 0.0, 0.0]",
        "theta = [1.5707963267948966, 0.0, 1.5707963267948966]\ntheta_dot = [\"free\", 0.0, \"free\"]",
    );
    let ocp = Scenario::from_toml_str(&text, FILE)
        .unwrap()
        .resolve(&mut YoubotGlass::default())
        .unwrap();
    assert_eq!(ocp.target[3..6], [None, Some(0.0), None]);
    assert!(ocp.target[6..].iter().all(Option::is_some));

    // A gravity-holding torque needs the whole pose.
    let text = edited(
        "theta = [1.5707963267948966, 0.0, 1.5707963267948966]",
        "theta = [1.5707963267948966, \"free\", 1.5707963267948966]",
    );
    let d = one_invalid(&text);
    assert_eq!(d.field, "target.u");
    assert_eq!(
        d.message,
        "\"gravity-holding\" needs every θ fixed, but target.theta[1] is free"
    );
}

#[test]
fn wrong_length_names_the_field() {
    let text = edited("theta = [0.0, 0.0, 0.5]", "theta = [0.0, 0.5]");
    let d = one_invalid(&text);
    assert_eq!(d.field, "initial.theta");
    assert_eq!(d.message, "needs 3 entries (one per coordinate), got 2");
    let line = line_of(&text, "theta = [0.0, 0.5]");
    assert_eq!(d.location, Some((line, 9)));
    let shown = d.to_string();
    assert!(
        shown.starts_with(&format!("{FILE}:{line}:9: error: initial.theta: needs 3")),
        "{shown}"
    );
    assert!(
        shown.ends_with(&format!(
            "{line} | theta = [0.0, 0.5]\n  |         ^^^^^^^^^^"
        )),
        "{shown}"
    );

    let d = one_invalid(&edited("[-1.0, 1.0]]", "[-1.0, 1.0], [-1.0, 1.0]]"));
    assert_eq!(
        (d.field.as_str(), d.message.as_str()),
        ("bounds.u", "needs 3 bounds (one per coordinate), got 4")
    );
}

#[test]
fn empty_bound_points_at_the_pair() {
    let text = edited("[-1.13, 1.57]", "[1.57, -1.13]");
    let d = one_invalid(&text);
    assert_eq!(d.field, "bounds.theta[1]");
    assert_eq!(d.message, "empty bound: lo = 1.57 > hi = -1.13");
    let line = line_of(&text, "[1.57, -1.13]");
    assert_eq!(d.location, Some((line, 25)));
    assert!(
        d.to_string()
            .ends_with("|                         ^^^^^^^^^^^^^"),
        "{d}"
    );
}

#[test]
fn time_bounds_must_be_positive() {
    let d = one_invalid(&edited("time = [0.05, 10.0]", "time = [0.0, 10.0]"));
    assert_eq!(d.field, "bounds.time");
    assert_eq!(
        d.message,
        "the final time needs 0 < lo ≤ hi < inf, got [0, 10]"
    );
    let d = one_invalid(&edited("initial_time = 1.0", "initial_time = 20.0"));
    assert_eq!(d.field, "transcription.initial_time");
    assert_eq!(d.message, "20 is outside bounds.time = [0.05, 10]");
}

#[test]
fn zero_intervals_or_steps_are_errors() {
    let d = one_invalid(&edited("intervals = 10", "intervals = 0"));
    assert_eq!(
        (d.field.as_str(), d.message.as_str()),
        (
            "transcription.intervals",
            "needs at least 1 interval, got 0"
        )
    );
    let d = one_invalid(&edited("steps_per_interval = 10", "steps_per_interval = 0"));
    assert_eq!(d.field, "transcription.steps_per_interval");
}

/// The case study with the transcription's keys under their old names.
fn with_old_keys(intervals: &str, steps: &str) -> String {
    edited("intervals = 10", &format!("pieces = {intervals}")).replace(
        "steps_per_interval = 10",
        &format!("steps_per_piece = {steps}"),
    )
}

#[test]
fn the_old_transcription_keys_mean_the_new_ones() {
    let resolve = |text: &str| {
        let scenario = Scenario::from_toml_str(text, FILE).unwrap();
        scenario.resolve(&mut YoubotGlass::default()).unwrap()
    };
    let new = edited("intervals = 10", "intervals = 7")
        .replace("steps_per_interval = 10", "steps_per_interval = 3");
    let old = resolve(&with_old_keys("7", "3"));
    assert_eq!((old.intervals, old.steps_per_interval), (7, 3));
    assert_eq!(old, resolve(&new));
}

#[test]
fn errors_under_the_old_transcription_keys_are_placed_there() {
    // Invalid values, found when resolving: at the old key's value.
    let text = with_old_keys("0", "0");
    let found: Vec<_> = (invalid(&text).iter())
        .map(|d| (d.field.clone(), d.message.clone(), d.location))
        .collect();
    let (intervals, steps) = (
        line_of(&text, "pieces = 0"),
        line_of(&text, "steps_per_piece"),
    );
    assert_eq!(
        found,
        [
            (
                "transcription.pieces".to_owned(),
                "needs at least 1 interval, got 0".to_owned(),
                Some((intervals, 10))
            ),
            (
                "transcription.steps_per_piece".to_owned(),
                "needs at least 1 step, got 0".to_owned(),
                Some((steps, 19))
            )
        ]
    );
    // A value of the wrong type, found when parsing, on the same line.
    let d = parse_error(&with_old_keys("\"x\"", "10"));
    assert_eq!(
        (d.field.as_str(), d.location),
        ("transcription.pieces", Some((intervals, 10)))
    );
    assert!(d.message.starts_with("invalid type: string \"x\""), "{d}");
}

#[test]
fn a_key_under_both_its_names_is_an_error() {
    let text = edited("intervals = 10", "intervals = 10\npieces = 10");
    let d = parse_error(&text);
    let line = line_of(&text, "pieces = 10");
    assert_eq!(
        d.to_string(),
        format!(
            "{FILE}:{line}:1: error: transcription.pieces: the old name of \
             `transcription.intervals`, which the file gives too: write one of them\n   |\n\
             {line} | pieces = 10\n   | ^^^^^^"
        )
    );
}

#[test]
fn the_mpc_table_defaults_to_a_re_plan_per_interval_and_needs_at_least_one() {
    let parsed = Scenario::from_toml_str(YOUBOT_GLASS_SCENARIO, FILE).unwrap();
    assert_eq!(parsed.mpc.replan_every, 1);
    let text = format!("{YOUBOT_GLASS_SCENARIO}\n[mpc]\nreplan_every = 0\n");
    let d = one_invalid(&text);
    assert_eq!(
        (d.field.as_str(), d.message.as_str()),
        (
            "mpc.replan_every",
            "needs at least 1 interval between re-plans, got 0"
        )
    );
    assert_eq!(d.location, Some((text.lines().count(), 16)));
    let text = format!("{YOUBOT_GLASS_SCENARIO}\n[mpc]\nreplan_every = 3\n");
    let parsed = Scenario::from_toml_str(&text, FILE).unwrap();
    assert_eq!(parsed.mpc.replan_every, 3);
}

#[test]
fn the_soft_penalty_defaults_to_soft_rows_and_is_not_negative() {
    let parsed = Scenario::from_toml_str(YOUBOT_GLASS_SCENARIO, FILE).unwrap();
    assert_eq!(parsed.mpc.soft_penalty, vitrum::closed_loop::SOFT_PENALTY);
    let text = format!("{YOUBOT_GLASS_SCENARIO}\n[mpc]\nsoft_penalty = -1.0\n");
    let d = one_invalid(&text);
    assert_eq!(
        (d.field.as_str(), d.message.as_str()),
        ("mpc.soft_penalty", "needs 0 ≤ ρ < inf, got -1")
    );
    assert_eq!(d.location, Some((text.lines().count(), 16)));
    let text = format!("{YOUBOT_GLASS_SCENARIO}\n[mpc]\nsoft_penalty = 0.0\n");
    assert_eq!(
        Scenario::from_toml_str(&text, FILE)
            .unwrap()
            .mpc
            .soft_penalty,
        0.0
    );
}

#[test]
fn unknown_field_is_a_parse_error_with_line_and_column() {
    let text = edited("steps_per_interval = 10", "step_per_interval = 10");
    let d = parse_error(&text);
    let line = line_of(&text, "step_per_interval");
    assert_eq!(d.location, Some((line, 1)));
    assert_eq!(d.field, "transcription.step_per_interval");
    assert!(
        d.message
            .starts_with("unknown field `step_per_interval`, expected one of"),
        "{d}"
    );
    assert!(
        d.to_string().starts_with(&format!(
            "{FILE}:{line}:1: error: transcription.step_per_interval: unknown field"
        )),
        "{d}"
    );
}

#[test]
fn unknown_parameter_lists_the_known_ones() {
    let text = edited("tau = 45e3", "tua = 45e3");
    let d = one_invalid(&text);
    assert_eq!(d.field, "parameters.tua");
    assert!(
        d.message
            .starts_with("the model YoubotGlass has no parameter `tua` (its parameters: g, m1, m2"),
        "{d}"
    );
    assert!(d.message.contains("tau)"), "{d}");
    assert_eq!(d.location, Some((line_of(&text, "tua"), 1)));
    assert!(d.to_string().ends_with("| ^^^"), "{d}");
}

#[test]
fn errors_leave_the_model_untouched() {
    let text = edited("tau = 45e3", "tau = 1.0\nm1 = 2.0\ntua = 3.0");
    let mut model = YoubotGlass::default();
    let scenario = Scenario::from_toml_str(&text, FILE).unwrap();
    assert!(scenario.resolve(&mut model).is_err());
    assert_eq!(model.params().by_name("m1"), Some(1.39));
}

#[test]
fn boundary_state_outside_its_bounds() {
    let text = edited("theta = [0.0, 0.0, 0.5]", "theta = [0.0, 0.0, 3.0]");
    let d = one_invalid(&text);
    assert_eq!(d.field, "initial.theta[2]");
    assert_eq!(d.message, "3 is outside bounds.theta[2] = [-2.88, 2.88]");
    assert_eq!(d.location, Some((line_of(&text, "3.0]"), 20)));

    // A gravity-holding torque beyond its bound names the torque it needs
    // (4.699 N·m on joint 2 at both poses).
    let text = edited("[-10.0, 10.0], [-1.0, 1.0]]", "[-4.0, 4.0], [-1.0, 1.0]]");
    let d = invalid(&text);
    assert_eq!(d.len(), 2, "{d:#?}");
    for (d, name) in d.iter().zip(["initial", "target"]) {
        assert_eq!(d.field, format!("{name}.u[1]"));
        assert_eq!(
            d.message,
            "4.69901 (gravity-holding) is outside bounds.u[1] = [-4, 4]"
        );
    }
    assert!(
        d[0].to_string()
            .ends_with("u = \"gravity-holding\"\n   |     ^^^^^^^^^^^^^^^^^"),
        "{}",
        d[0]
    );

    // The default θ̇ = 0 against a θ̇ bound that excludes it.
    let text = edited(
        "theta_dot = [0.0, 0.0, 0.0]\nu = \"gravity-holding\"\n\n# s(T)",
        "u = \"gravity-holding\"\n\n# s(T)",
    );
    let text = text.replace(
        "time = [",
        "theta_dot = [[0.5, 1.0], [-1.0, 1.0], [-1.0, 1.0]]\ntime = [",
    );
    let d = invalid(&text);
    assert_eq!(d.len(), 2, "{d:#?}");
    assert_eq!(d[0].field, "initial.theta_dot[0]");
    assert_eq!(
        d[0].message,
        "0 (the default) is outside bounds.theta_dot[0] = [0.5, 1]"
    );
    assert_eq!(d[0].location, Some((line_of(&text, "[initial]"), 1)));
    assert_eq!(d[1].field, "target.theta_dot[0]");
    assert_eq!(d[1].message, "0 is outside bounds.theta_dot[0] = [0.5, 1]");
}

#[test]
fn boundary_state_violating_the_strain_bound() {
    // σx ≈ 31.6 kPa at θ(0) (docs/model.md): over τ = 1 kPa.
    let d = invalid(&edited("tau = 45e3", "tau = 1e3"));
    let initial: Vec<_> = d.iter().filter(|d| d.field == "initial").collect();
    assert!(!initial.is_empty(), "{d:#?}");
    for e in &initial {
        assert!(
            e.message.starts_with("the initial state violates `sigma_"),
            "{e}"
        );
    }
    // One error per constraint, naming each violated piece and its value.
    let sigma_x: Vec<_> = initial
        .iter()
        .filter(|e| e.message.contains("sigma_x["))
        .collect();
    assert_eq!(sigma_x.len(), 1, "{initial:#?}");
    let sigma_x = sigma_x[0];
    assert!(
        sigma_x.message.contains("`sigma_x[+-]` = 30638.4 > 0"),
        "{sigma_x}"
    );
    assert!(
        sigma_x.message.ends_with("(sigma_x = 31638.4 > 1000)"),
        "{sigma_x}"
    );
    assert!(sigma_x.to_string().contains("| [initial]\n"), "{sigma_x}");
    // The case study's own τ = 45 kPa admits both boundary states.
    let mut model = YoubotGlass::default();
    Scenario::from_toml_str(YOUBOT_GLASS_SCENARIO, FILE)
        .unwrap()
        .resolve(&mut model)
        .unwrap();
}

#[test]
fn every_problem_is_reported_at_once() {
    let text = edited("intervals = 10", "intervals = 0").replace("[-1.13, 1.57]", "[1.57, -1.13]");
    let d = invalid(&text);
    let fields: Vec<_> = d.iter().map(|d| d.field.as_str()).collect();
    assert_eq!(fields, ["bounds.theta[1]", "transcription.intervals"]);
    let err = Scenario::from_toml_str(&text, FILE)
        .unwrap()
        .resolve(&mut YoubotGlass::default())
        .unwrap_err();
    assert_eq!(err.diagnostics().len(), 2);
    assert_eq!(err.to_string().matches(": error: ").count(), 2);
}

#[test]
fn nan_time_bounds_are_an_error_not_a_panic() {
    let d = invalid(&edited("time = [0.05, 10.0]", "time = [nan, nan]"));
    assert_eq!(d[0].field, "bounds.time");
    assert_eq!(
        d[0].message,
        "the final time needs 0 < lo ≤ hi < inf, got [NaN, NaN]"
    );
    let d = invalid(&edited("[-2.88, 2.88]]", "[nan, 2.88]]"));
    assert_eq!(d[0].field, "bounds.theta[2]");
    assert_eq!(d[0].message, "a bound must not be NaN: [NaN, 2.88]");
}

/// A scenario of explicit dynamics (`s = (x, u)`): `theta` holds the states
/// x, `theta_dot` is empty, `u` the input states; its lengths are checked
/// against those parts, and a gravity-holding u, which needs a mechanism,
/// is refused where it is written.
#[test]
fn explicit_dynamics_scenarios_give_x_and_u() {
    use vitrum_models::{DOUBLE_INTEGRATOR_SCENARIO, DoubleIntegrator};
    let file = "double_integrator.toml";
    let resolve = |text: &str| {
        let scenario = Scenario::from_toml_str(text, file).expect("parses");
        scenario.resolve(&mut DoubleIntegrator::default())
    };
    let ocp = resolve(DOUBLE_INTEGRATOR_SCENARIO).expect("resolves");
    assert_eq!(ocp.initial, [Some(0.0), Some(0.0)]);
    assert_eq!(ocp.target, [Some(1.0), Some(0.0)]);
    assert!(ocp.theta_dot.is_empty());
    assert_eq!(ocp.state_bounds(), [(-10.0, 10.0), (-10.0, 10.0)]);
    assert_eq!(
        vitrum::state_parts(&DoubleIntegrator::default()),
        [0..1, 1..1, 1..2]
    );

    let text = DOUBLE_INTEGRATOR_SCENARIO.replace(
        "theta = [1.0]\nu = [0.0]",
        "theta = [1.0, 0.0]\nu = \"gravity-holding\"",
    );
    let Err(ScenarioError::Invalid(found)) = resolve(&text) else {
        panic!("accepted a gravity-holding u and two x");
    };
    let found: Vec<_> = found
        .iter()
        .map(|d| (d.field.as_str(), d.message.as_str()))
        .collect();
    assert_eq!(
        found,
        [
            ("target.theta", "needs 1 entry (one per coordinate), got 2"),
            (
                "target.u",
                "\"gravity-holding\" needs a mechanism, but DoubleIntegrator has explicit \
                 dynamics: give u as a list"
            ),
        ]
    );
}
