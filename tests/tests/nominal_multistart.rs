//! The multi-start of the nominal OCP on the youBot case study: each start
//! ends where it ends alone, the best is never worse than any of them, the
//! result does not depend on the threads, a run where no start solves says
//! so; and the scenario's `transcription.starts` is checked like every field.

use vitrum::ocp::{
    MultiStart, OcpSpec, PathConstraints, Start, solve_multistart, solve_nominal,
    spread_initial_times,
};
use vitrum::scenario::{Diagnostic, Scenario, ScenarioError};
use vitrum::sqp::{SqpSettings, SqpStatus};
use vitrum_models::{YOUBOT_GLASS_SCENARIO, YoubotGlass};

const FILE: &str = "youbot_glass.toml";

/// The case study with its path constraints at the nodes (about 0.2 s a
/// solve; its minima differ by start, bench/README.md).
fn case_study() -> (YoubotGlass, OcpSpec) {
    let mut m = YoubotGlass::default();
    let scenario = Scenario::from_toml_str(YOUBOT_GLASS_SCENARIO, FILE).unwrap();
    let mut spec = scenario.resolve(&mut m).unwrap();
    spec.path_constraints = PathConstraints::Nodes;
    (m, spec)
}

fn from_times(times: &[f64]) -> Vec<Start> {
    times.iter().map(|&t| Start::InitialTime(t)).collect()
}

fn multistart(
    m: &YoubotGlass,
    spec: &OcpSpec,
    times: &[f64],
    settings: &SqpSettings,
) -> MultiStart {
    solve_multistart(m, spec, from_times(times), settings, 1, |_, _| {}).unwrap()
}

#[test]
fn the_best_start_is_never_worse_than_any_start_solved_alone() {
    let (m, spec) = case_study();
    let settings = SqpSettings::default();
    let times = spread_initial_times(spec.initial_time, spec.time, 4);
    let multi = multistart(&m, &spec, &times, &settings);
    assert_eq!(multi.starts.len(), 4);
    assert_eq!(
        multi.best.status,
        SqpStatus::Solved,
        "{}",
        multi.best.message
    );
    for (i, &t0) in times.iter().enumerate() {
        let mut alone = spec.clone();
        alone.initial_time = t0;
        let alone = solve_nominal(&m, alone, None, &settings, 1, |_| {}).unwrap();
        let report = &multi.starts[i];
        assert_eq!(report.initial_time, t0);
        assert!(!report.from_guess);
        assert_eq!(
            (report.status, report.time, report.iterations),
            (alone.status, alone.time, alone.iterations),
            "start {i} (T₀ = {t0})"
        );
        if alone.status == SqpStatus::Solved {
            assert!(multi.best.time <= alone.time, "start {i}: {}", alone.time);
        }
    }
    // The winner is the first start that reaches the best T.
    let w = multi.winner;
    assert_eq!(multi.starts[w].time, multi.best.time);
    assert!(
        (multi.starts[..w].iter())
            .all(|s| s.status != SqpStatus::Solved || s.time > multi.best.time),
        "{:?}",
        multi.starts
    );
}

#[test]
fn the_result_does_not_depend_on_the_threads() {
    let (m, spec) = case_study();
    let settings = SqpSettings::default();
    let times = [0.8, 1.5, 2.0];
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| multistart(&m, &spec, &times, &settings))
    };
    let (a, b, one) = (run(2), run(2), run(1));
    for other in [&b, &one] {
        assert_eq!(other.winner, a.winner);
        assert_eq!(other.best.time.to_bits(), a.best.time.to_bits());
        assert_eq!(other.best.node_s, a.best.node_s);
        let ends = |r: &MultiStart| -> Vec<_> {
            r.starts
                .iter()
                .map(|s| (s.status, s.time.to_bits(), s.iterations))
                .collect()
        };
        assert_eq!(ends(other), ends(&a));
    }
}

#[test]
fn no_start_solved_is_a_status_with_the_reason() {
    let (m, spec) = case_study();
    let settings = SqpSettings {
        max_iterations: 2,
        ..SqpSettings::default()
    };
    let times = [1.0, 2.0, 0.5];
    let multi = multistart(&m, &spec, &times, &settings);
    assert!(multi.starts.iter().all(|s| s.status != SqpStatus::Solved));
    assert_eq!(multi.best.status, multi.starts[multi.winner].status);
    assert!(
        (multi.best.message).starts_with("none of the 3 starts solved ("),
        "{}",
        multi.best.message
    );
    // Of the starts with the winner's status, it is the closest to feasible.
    let defect = |t0: f64| {
        let mut s = spec.clone();
        s.initial_time = t0;
        (solve_nominal(&m, s, None, &settings, 1, |_| {}).unwrap()).max_defect
    };
    for (i, &t0) in times.iter().enumerate() {
        if multi.starts[i].status == multi.best.status {
            assert!(defect(t0) >= multi.best.max_defect, "start {i} is closer");
        }
    }
}

/// The validation errors of the case study with `starts = {list}` added to
/// its `[transcription]`, and the line it is on.
fn starts_errors(list: &str) -> (Vec<Diagnostic>, usize) {
    let text = YOUBOT_GLASS_SCENARIO.replace(
        "initial_time = 1.0",
        &format!("starts = {list}\ninitial_time = 1.0"),
    );
    let line = text[..text.find("starts = ").unwrap()]
        .matches('\n')
        .count()
        + 1;
    let scenario = Scenario::from_toml_str(&text, FILE).unwrap();
    match scenario.resolve(&mut YoubotGlass::default()) {
        Err(ScenarioError::Invalid(ds)) => (ds, line),
        other => panic!("expected validation errors, got {other:?}"),
    }
}

#[test]
fn listed_starts_are_read_and_bad_ones_are_located() {
    let text = YOUBOT_GLASS_SCENARIO.replace(
        "initial_time = 1.0",
        "starts = [0.8, 1.5, 2]\ninitial_time = 1.0",
    );
    let scenario = Scenario::from_toml_str(&text, FILE).unwrap();
    scenario.resolve(&mut YoubotGlass::default()).unwrap();
    assert_eq!(scenario.transcription.starts, Some(vec![0.8, 1.5, 2.0]));

    let (found, line) = starts_errors("[0.8, -1.0, 20.0, nan, 0]");
    let expected = [
        (1, 16, "-1 is outside bounds.time = [0.05, 10]"),
        (2, 22, "20 is outside bounds.time = [0.05, 10]"),
        (3, 28, "NaN is outside bounds.time = [0.05, 10]"),
        (4, 33, "0 is outside bounds.time = [0.05, 10]"),
    ];
    assert_eq!(found.len(), expected.len(), "{found:#?}");
    for (d, (i, column, message)) in found.iter().zip(expected) {
        let (field, text) = (&d.field, d.to_string());
        assert_eq!(field, &format!("transcription.starts[{i}]"));
        assert_eq!(d.location, Some((line, column)), "{text}");
        let head = format!("{FILE}:{line}:{column}: error: {field}: {message}\n");
        assert!(text.starts_with(&head), "{text}\nexpected {head}");
    }

    let (found, _) = starts_errors("[]");
    assert_eq!(found.len(), 1, "{found:#?}");
    assert_eq!(found[0].field, "transcription.starts");
    let message = &found[0].message;
    assert!(
        message.contains("needs at least 1 initial time, got 0"),
        "{message}"
    );
}
