//! The `[robust]` table of a scenario: the case study's resolves; bad
//! entries are located errors; a terminal ellipsoid the feedback cannot
//! reach comes back as `infeasible` with the components that do not fit.

use vitrum::scenario::{Diagnostic, Scenario, ScenarioError};
use vitrum::tube::zero_order::{ZeroOrderStatus, solve_zero_order};
use vitrum_models::YoubotGlass;

fn with_line(key: &str, line: &str) -> String {
    let text = vitrum_models::YOUBOT_GLASS_SCENARIO;
    let start = text.find(&format!("\n{key} = ")).expect("the key") + 1;
    let end = start + text[start..].find('\n').unwrap();
    format!("{}{line}{}", &text[..start], &text[end..])
}

fn errors(text: &str) -> Vec<Diagnostic> {
    let scenario = Scenario::from_toml_str(text, "s.toml").unwrap();
    match scenario.resolve_robust(&mut YoubotGlass::default()) {
        Err(ScenarioError::Invalid(found)) => found,
        other => panic!("expected located errors, got {other:?}"),
    }
}

#[test]
fn the_case_study_resolves_with_its_robust_table() {
    let scenario =
        Scenario::from_toml_str(vitrum_models::YOUBOT_GLASS_SCENARIO, "youbot_glass.toml").unwrap();
    let (spec, settings) = scenario
        .resolve_robust(&mut YoubotGlass::default())
        .unwrap();
    assert_eq!(spec.intervals, 10);
    assert_eq!(settings.disturbance.len(), 9);
    assert_eq!(settings.terminal.len(), 81);
    assert_eq!(settings.terminal[0], 0.1);
    assert_eq!(settings.initial_shape[80], 1e-6);
}

#[test]
fn bad_robust_entries_are_located_errors() {
    let cases = [
        (
            "disturbance",
            "disturbance = [0.0625, -0.01, 0.0625]",
            "not positive definite",
        ),
        (
            "disturbance",
            "disturbance = [0.0625, 0.0625]",
            "needs 3 numbers",
        ),
        (
            "terminal",
            "terminal = [[1, 0.5, 0, 0, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0, 0, 0, 0], \
             [0, 0, 1, 0, 0, 0, 0, 0, 0], [0, 0, 0, 1, 0, 0, 0, 0, 0], [0, 0, 0, 0, 1, 0, 0, 0, 0], \
             [0, 0, 0, 0, 0, 1, 0, 0, 0], [0, 0, 0, 0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 0, 0, 0, 1, 0], \
             [0, 0, 0, 0, 0, 0, 0, 0, 1]]",
            "is not symmetric: entry (1, 0) = 0",
        ),
        ("epsilon", "epsilon = 0", "needs 0 < ε"),
        ("lqr_input", "lqr_input = [1, 0, 100]", "must be positive"),
    ];
    for (key, line, message) in cases {
        let found = errors(&with_line(key, line));
        let d = &found[0];
        assert!(
            d.field.starts_with(&format!("robust.{key}")) && d.message.contains(message),
            "{key}: {d}"
        );
        let text = d.to_string();
        assert!(text.starts_with("s.toml:"), "{key} is not placed: {text}");
    }
}

#[test]
fn a_scenario_without_a_robust_table_says_so() {
    let text = vitrum_models::YOUBOT_GLASS_SCENARIO;
    let cut = text.find("\n[robust]").unwrap();
    let found = errors(&text[..cut]);
    assert_eq!(found[0].field, "robust");
    assert!(
        found[0].message.contains("no [robust] table"),
        "{}",
        found[0]
    );
}

#[test]
fn an_unreachable_terminal_ellipsoid_is_infeasible_with_the_components() {
    let text = with_line(
        "terminal",
        "terminal = [1e-4, 1e-4, 1e-4, 4, 4, 4, 4, 4, 4]",
    );
    let scenario = Scenario::from_toml_str(&text, "s.toml").unwrap();
    let mut model = YoubotGlass::default();
    let (spec, mut settings) = scenario.resolve_robust(&mut model).unwrap();
    settings.max_iterations = 1;
    let result = solve_zero_order(&model, &spec, &settings, None, |_| {}).unwrap();
    assert_eq!(result.status, ZeroOrderStatus::Infeasible);
    assert!(
        result.message.contains("ends outside E(s_T, Q_T)") && result.message.contains("s1: √Q(T)"),
        "{}",
        result.message
    );
}
