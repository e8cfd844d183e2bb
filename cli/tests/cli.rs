//! The `vitrum` binary end to end.

use serde_json::{Value, json};
use std::process::Command;

fn vitrum(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_vitrum"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .expect("run vitrum");
    (
        out.status.success(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

const START: &str = "0,0,0.5,0,0,0,0,4.699014525,0";

fn eval(args: &[&str]) -> Value {
    let (ok, stdout, stderr) = vitrum(args);
    assert!(ok, "vitrum {args:?} failed: {stderr}");
    serde_json::from_str(&stdout).expect("one JSON object")
}

#[test]
fn eval_prints_every_field() {
    let v = eval(&["eval", "youbot-glass", "--state", START, "--json"]);
    for key in [
        "f",
        "gamma",
        "h",
        "M",
        "F",
        "sigma_x",
        "sigma_y",
        "constraints",
        "jac_s",
    ] {
        assert!(v.get(key).is_some(), "missing `{key}` in {v}");
    }
    assert_eq!(v["f"].as_array().unwrap().len(), 9);
    assert_eq!(v["jac_s"].as_array().unwrap().len(), 9);
    assert_eq!(v["constraints"].as_object().unwrap().len(), 8);
    let sigma_x = v["sigma_x"].as_f64().unwrap();
    assert!((sigma_x - 31.6e3).abs() < 50.0, "σx = {sigma_x}");
}

#[test]
fn eval_of_the_spec_file_matches_the_compiled_model() {
    let args = [
        "--state",
        "0.3,-0.2,1.1,0.5,-1.0,2.0,1.0,-3.0,0.4",
        "--w",
        "0.1,0,-0.2",
        "--json",
    ];
    let compiled = eval(&[&["eval", "youbot-glass"][..], &args].concat());
    let interpreted =
        eval(&[&["eval", "--spec", "models/youbot_glass.vitrum"][..], &args].concat());
    assert_eq!(
        compiled, interpreted,
        "interpreter and generated code must agree"
    );
}

#[test]
fn eval_rejects_a_wrong_state_length() {
    let (ok, _, stderr) = vitrum(&["eval", "youbot-glass", "--state", "1,2,3"]);
    assert!(!ok);
    assert!(stderr.contains("--state needs 9 values"), "{stderr}");
}

#[test]
fn eval_takes_a_state_that_begins_with_a_minus_sign() {
    let state = "-0.3,0.2,1.1,0.5,-1.0,2.0,1.0,-3.0,0.4";
    let spaced = eval(&[
        "eval",
        "youbot-glass",
        "--state",
        state,
        "--w",
        "-0.1,0,0.2",
        "--json",
    ]);
    let joined = eval(&[
        "eval",
        "youbot-glass",
        &format!("--state={state}"),
        "--w=-0.1,0,0.2",
        "--json",
    ]);
    assert_eq!(spaced, joined);
    // f = (θ̇ + w, θ̈, 0): its first entry is θ̇₁ + w₁ = 0.5 − 0.1.
    let f0 = spaced["f"][0].as_f64().unwrap();
    assert!((f0 - 0.4).abs() < 1e-12, "f = {}", spaced["f"]);
}

#[test]
fn eval_refuses_a_state_or_disturbance_that_is_not_finite() {
    for (flag, values) in [
        ("--state", "0,0,NaN,0,0,0,0,4.7,0"),
        ("--state", "0,0,0.5,0,0,inf,0,4.7,0"),
        ("--state", "-inf,0,0.5,0,0,0,0,4.7,0"),
        ("--w", "0,nan,0"),
    ] {
        let mut args = vec!["eval", "youbot-glass", "--state", START];
        if flag == "--state" {
            args[3] = values;
        } else {
            args.extend([flag, values]);
        }
        let out = Command::new(env!("CARGO_BIN_EXE_vitrum"))
            .args(&args)
            .output()
            .expect("run vitrum");
        let stderr = String::from_utf8(out.stderr).unwrap();
        assert!(!out.status.success(), "{args:?} must fail");
        assert!(out.stdout.is_empty(), "{args:?} printed a result");
        assert!(stderr.contains("is not a finite number"), "{stderr}");
        assert!(stderr.contains(flag), "{stderr}");
    }
}

#[test]
fn models_lists_every_built_in_model_with_its_sizes() {
    let (ok, stdout, stderr) = vitrum(&["models"]);
    assert!(ok, "{stderr}");
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 1 + vitrum_models::MODELS.len(), "{stdout}");
    assert!(lines[0].starts_with("name"), "{stdout}");
    let fields: Vec<&str> = lines[1].split_whitespace().collect();
    assert_eq!(
        fields[..9],
        [
            "youbot-glass",
            "YoubotGlass",
            "youbot_glass.vitrum",
            "youbot_glass.toml",
            "9",
            "3",
            "3",
            "8:",
            "sigma_x[++],"
        ],
        "{stdout}"
    );
    assert!(lines[1].ends_with("sigma_y[--]"), "{stdout}");
    let beam: Vec<&str> = lines[2].split_whitespace().collect();
    assert_eq!(
        beam[..9],
        [
            "youbot-glass-beam",
            "YoubotGlassBeam",
            "youbot_glass_beam.vitrum",
            "youbot_glass_beam.toml",
            "9",
            "3",
            "3",
            "8:",
            "stress[+++],"
        ]
    );
    let tray: Vec<&str> = lines[3].split_whitespace().collect();
    assert_eq!(
        tray[..3],
        ["two-link-tray", "TwoLinkTray", "two_link_tray.vitrum"]
    );
    assert!(
        lines[3].ends_with("4: slide[+], slide[-], tip[+], tip[-]"),
        "{stdout}"
    );
    // Every listed name is one `eval` knows.
    eval(&["eval", fields[0], "--state", START]);
    // The explicit-dynamics benchmarks: s = (x, u), no constraints.
    for (line, sizes) in [
        (
            lines[4],
            [
                "double-integrator",
                "DoubleIntegrator",
                "double_integrator.vitrum",
                "double_integrator.toml",
                "2",
                "1",
                "1",
                "0:",
            ],
        ),
        (
            lines[5],
            [
                "brachistochrone",
                "Brachistochrone",
                "brachistochrone.vitrum",
                "brachistochrone.toml",
                "4",
                "1",
                "0",
                "0:",
            ],
        ),
    ] {
        let fields: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(fields, sizes, "{stdout}");
    }
}

#[test]
fn expand_prints_rust_or_located_errors() {
    let (ok, code, _) = vitrum(&["expand", "models/youbot_glass.vitrum"]);
    assert!(ok);
    assert!(code.contains("impl ::vitrum::__private::Model for YoubotGlass"));
    let dir = std::env::temp_dir().join(format!("vitrum-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.vitrum");
    std::fs::write(&bad, "model Bad {\n    coordinates q[1];\n    inputs u[1];\n    body b { mass: m, position: q[0] * ez }\n}\n").unwrap();
    let (ok, stdout, stderr) = vitrum(&["expand", bad.to_str().unwrap()]);
    assert!(!ok, "a bad spec must fail");
    assert!(stdout.is_empty());
    assert!(
        stderr.contains("bad.vitrum:4:20: error: unknown name `m`"),
        "{stderr}"
    );
    assert!(
        stderr.contains("    body b { mass: m, position: q[0] * ez }"),
        "{stderr}"
    );
    assert!(stderr.contains("^"), "{stderr}");
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("vitrum-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn nominal_writes_json_csv_and_figures() {
    let dir = temp_dir("nominal");
    let out = dir.join("out");
    let (ok, stdout, stderr) = vitrum(&["nominal", "--no-strain", "--out", out.to_str().unwrap()]);
    assert!(ok, "vitrum nominal failed: {stderr}");
    assert!(stdout.contains("status: "), "{stdout}");
    assert!(stderr.contains("path constraints: off"), "{stderr}");
    assert!(
        stderr.contains("iter") && stderr.contains("kkt"),
        "{stderr}"
    );

    let text = std::fs::read_to_string(out.join("nominal.json")).expect("nominal.json");
    let v: Value = serde_json::from_str(&text).expect("one JSON object");
    for key in [
        "status",
        "message",
        "T",
        "iterations",
        "solve_seconds",
        "kkt_residual",
        "max_defect",
        "max_sigma_x",
        "max_sigma_y",
        "tau",
        "max_violation_between_nodes",
        "between_nodes",
        "nodes",
    ] {
        assert!(v.get(key).is_some(), "missing `{key}` in {v}");
    }
    check_between_nodes(&v);
    assert!(stdout.contains("violation between nodes: θ "), "{stdout}");
    let status = v["status"].as_str().unwrap();
    assert!(
        ["solved", "infeasible", "max-iterations", "numerical-error"].contains(&status),
        "{status}"
    );
    assert_eq!(v["tau"].as_f64(), Some(45e3));
    let t = v["T"].as_f64().unwrap();
    assert!(t > 0.0 && t <= 10.0, "T = {t}");
    // One start, the scenario's initial_time: today's single solve.
    assert_eq!(v["best_start"], 0);
    let starts = v["starts"].as_array().unwrap();
    assert_eq!(starts.len(), 1);
    assert_eq!(
        (starts[0]["T"].as_f64(), starts[0]["initial_time"].as_f64()),
        (Some(t), Some(1.0))
    );
    let nodes = &v["nodes"];
    assert_eq!(nodes["t"].as_array().unwrap().len(), 11);
    let s = nodes["s"].as_array().unwrap();
    assert_eq!((s.len(), s[0].as_array().unwrap().len()), (11, 9));
    let controls = nodes["v"].as_array().unwrap();
    assert_eq!(
        (controls.len(), controls[0].as_array().unwrap().len()),
        (10, 3)
    );

    let csv = std::fs::read_to_string(out.join("nominal_trajectory.csv")).expect("CSV");
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some(
            "t,theta1,theta2,theta3,theta_dot1,theta_dot2,theta_dot3,u1,u2,u3,v1,v2,v3,sigma_x,sigma_y"
        )
    );
    // N = 10 intervals × 10 steps × 10 substeps, plus t = 0.
    assert_eq!(lines.count(), 1001);
    for stem in ["nominal_theta", "nominal_u", "nominal_sigma"] {
        let png = std::fs::read(out.join(format!("{stem}.png"))).expect("PNG");
        assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"), "{stem}.png");
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).expect("SVG");
        assert!(
            svg.starts_with("<svg") && svg.contains("<text"),
            "{stem}.svg"
        );
    }

    // Warm start from this solution: the first QP confirms it.
    let guess = out.join("nominal.json");
    let again = dir.join("again");
    let (ok, _, stderr) = vitrum(&[
        "nominal",
        "--no-strain",
        "--guess",
        guess.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]);
    assert!(ok, "warm start failed: {stderr}");
    let warm: Value =
        serde_json::from_str(&std::fs::read_to_string(again.join("nominal.json")).unwrap())
            .unwrap();
    assert_eq!(warm["status"], "solved");
    assert!(warm["iterations"].as_u64().unwrap() <= 1, "{warm}");
    let (t_warm, t_cold) = (warm["T"].as_f64().unwrap(), t);
    assert!(
        (t_warm - t_cold).abs() <= 1e-9 * t_cold,
        "T {t_warm} vs {t_cold}"
    );

    // A guess of the wrong shape is refused, naming the file and the field.
    let mut short = v.clone();
    short["nodes"]["s"].as_array_mut().unwrap().pop();
    let bad = dir.join("short.json");
    std::fs::write(&bad, short.to_string()).unwrap();
    let refused = dir.join("refused");
    let (ok, _, stderr) = vitrum(&[
        "nominal",
        "--guess",
        bad.to_str().unwrap(),
        "--out",
        refused.to_str().unwrap(),
    ]);
    assert!(!ok && !stderr.contains("panicked"), "{stderr}");
    assert!(
        stderr.contains("short.json: nodes.s: needs 11 rows (one per node), got 10"),
        "{stderr}"
    );
    assert!(!refused.join("nominal.json").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The `between_nodes` breakdown of the case study's `nominal.json`
/// ([`check_between_nodes_of`]), with Table I's bounds and each strain's
/// bound `tau`.
fn check_between_nodes(v: &Value) {
    check_between_nodes_of(v, [3, 3, 3], &["sigma_x", "sigma_y"]);
    let between = &v["between_nodes"];
    assert_eq!(between["theta"][2]["hi"].as_f64(), Some(2.88));
    assert_eq!(between["u"][2]["lo"].as_f64(), Some(-1.0));
    for name in ["sigma_x", "sigma_y"] {
        assert_eq!(between[name]["bound"].as_f64(), v["tau"].as_f64(), "{name}");
    }
}

/// The `between_nodes` breakdown of a `nominal.json` with `sizes` entries
/// of θ, θ̇ and u and the constraint `measures`: per entry `{min, max, lo,
/// hi, violation}` with `violation = max(0, max − hi, lo − min)` (θ̇
/// unbounded here: null bounds), per measure `{max, bound, violation}`
/// agreeing with `max_<measure>`; and `max_violation_between_nodes` the
/// largest of them.
fn check_between_nodes_of(v: &Value, sizes: [usize; 3], measures: &[&str]) {
    let between = &v["between_nodes"];
    let mut largest: f64 = 0.0;
    for (kind, size) in ["theta", "theta_dot", "u"].into_iter().zip(sizes) {
        let joints = between[kind]
            .as_array()
            .unwrap_or_else(|| panic!("{kind}: {between}"));
        assert_eq!(joints.len(), size, "{kind}");
        for e in joints {
            let f = |key: &str| e[key].as_f64();
            let (min, max, violation) = (
                f("min").unwrap(),
                f("max").unwrap(),
                f("violation").unwrap(),
            );
            assert!(min <= max, "{kind}: {e}");
            let (lo, hi) = (
                f("lo").unwrap_or(f64::NEG_INFINITY),
                f("hi").unwrap_or(f64::INFINITY),
            );
            if kind == "theta_dot" {
                assert!(e["lo"].is_null() && e["hi"].is_null(), "{e}");
            }
            assert_eq!(violation, (max - hi).max(lo - min).max(0.0), "{kind}: {e}");
            largest = largest.max(violation);
        }
    }
    for name in measures {
        let e = &between[name];
        let (max, bound, violation) = (
            e["max"].as_f64().unwrap(),
            e["bound"].as_f64().unwrap(),
            e["violation"].as_f64().unwrap(),
        );
        assert_eq!(Some(max), v[format!("max_{name}")].as_f64(), "{name}");
        assert_eq!(violation, (max - bound).max(0.0), "{name}");
        largest = largest.max(violation);
    }
    assert_eq!(v["max_violation_between_nodes"].as_f64(), Some(largest));
}

/// `T` of `vitrum nominal --scenario <scenario>` (from its `nominal.json`),
/// after checking that it solved.
fn nominal_time(scenario: &str) -> f64 {
    let dir = temp_dir(scenario.trim_end_matches(".toml"));
    let path = format!("models/{scenario}");
    let (ok, stdout, stderr) = vitrum(&[
        "nominal",
        "--scenario",
        &path,
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(ok, "vitrum nominal --scenario {path} failed: {stderr}");
    assert!(stdout.contains("status: solved"), "{stdout}");
    let json: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("nominal.json")).unwrap()).unwrap();
    json["T"].as_f64().expect("T")
}

/// The minimum-time double integrator (`models/double_integrator.toml`,
/// explicit dynamics): ẍ = a, |a| ≤ 1, from rest at 0 to rest at 1. By
/// Pontryagin's maximum principle the optimum is bang-bang, a = +1 on
/// [0, T/2] and −1 after, and from rest at distance d it takes T* = 2√d
/// (Pontryagin, Boltyanskii, Gamkrelidze, Mishchenko, *The Mathematical
/// Theory of Optimal Processes*, 1962, the time-optimal control of ẍ = u):
/// T* = 2, exactly. With N = 10 intervals the switch is a node and RK4 is
/// exact for these dynamics, so `vitrum nominal` must find T* to the
/// solver's tolerance.
#[test]
fn nominal_solves_the_minimum_time_double_integrator_to_its_optimum() {
    let t = nominal_time("double_integrator.toml");
    assert!((t - 2.0).abs() < 1e-9, "T = {t}, T* = 2");
}

/// The robust tube runs on explicit dynamics unchanged: the double
/// integrator's `[robust]` table (a velocity error |w| ≤ 0.05) costs time
/// over T* = 2, and its law keeps 200 Monte Carlo runs in the tube.
#[test]
fn robust_solves_the_double_integrator_and_its_law_keeps_the_tube() {
    let dir = temp_dir("robust-double-integrator");
    let args = [
        "robust",
        "--scenario",
        "models/double_integrator.toml",
        "--monte-carlo",
        "200",
    ];
    let (ok, stdout, stderr) = vitrum(&[&args[..], &["--out", dir.to_str().unwrap()]].concat());
    assert!(ok, "vitrum robust failed: {stderr}");
    assert!(stdout.contains("status: solved"), "{stdout}");
    assert!(
        stdout.contains("200 runs, 0 left the tube, 0 violated a constraint"),
        "{stdout}"
    );
    let json: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("robust.json")).unwrap()).unwrap();
    let t = json["T"].as_f64().expect("T");
    assert!(t > 2.0 && t < 2.2, "robust T = {t}");
}

/// `--spec FILE` solves on that spec's model read at run time: the same
/// nominal and robust optima as the built-in model compiled from it, to
/// the bit, also from a scenario that names no model, and the same Monte
/// Carlo runs of the tube's law; without a spec such
/// a scenario is refused, and a spec that cannot be read, or has an error,
/// is reported with its path (and line).
#[test]
fn nominal_and_robust_on_a_spec_read_at_run_time_match_the_built_in() {
    let dir = temp_dir("spec-double-integrator");
    let out = dir.to_str().unwrap();
    let unnamed = dir.join("unnamed.toml");
    let text = std::fs::read_to_string("../models/double_integrator.toml").unwrap();
    assert!(text.contains("model = \"double-integrator\"\n"));
    std::fs::write(
        &unnamed,
        text.replace("model = \"double-integrator\"\n", ""),
    )
    .unwrap();
    let unnamed = unnamed.to_str().unwrap();
    let spec = ["--spec", "models/double_integrator.vitrum"];
    for command in ["nominal", "robust"] {
        let solve = |scenario: &str, extra: &[&str]| {
            let args = [command, "--scenario", scenario, "--out", out];
            let (ok, stdout, stderr) = vitrum(&[&args[..], extra].concat());
            assert!(ok, "vitrum {command} {extra:?} failed: {stderr}");
            assert!(stdout.contains("status: solved"), "{stdout}");
            let file = dir.join(format!("{command}.json"));
            let json: Value =
                serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
            json["T"].clone()
        };
        let built_in = solve("models/double_integrator.toml", &[]);
        assert_eq!(
            built_in,
            solve("models/double_integrator.toml", &spec),
            "{command}"
        );
        assert_eq!(built_in, solve(unnamed, &spec), "{command}");
    }
    // The tube law's Monte Carlo: the same runs, but for their timings.
    let campaign = |extra: &[&str]| {
        let args = ["simulate", "--scenario", "models/double_integrator.toml"];
        let more = ["--controller", "tube", "--runs", "20", "--out", out];
        let (ok, _, stderr) = vitrum(&[&args[..], &more, extra].concat());
        assert!(ok, "vitrum simulate {extra:?} failed: {stderr}");
        let text = std::fs::read_to_string(dir.join("simulate_tube.json")).unwrap();
        let mut json: Value = serde_json::from_str(&text).unwrap();
        let untimed = |v: &mut Value| {
            v.as_object_mut()
                .unwrap()
                .retain(|k, _| !k.contains("seconds"))
        };
        untimed(&mut json["summary"]);
        json["runs"]
            .as_array_mut()
            .unwrap()
            .iter_mut()
            .for_each(untimed);
        (json["summary"].clone(), json["runs"].clone())
    };
    assert_eq!(campaign(&[]), campaign(&spec));

    let (ok, _, stderr) = vitrum(&["nominal", "--scenario", unnamed, "--out", out]);
    assert!(!ok);
    assert!(stderr.contains("model: missing"), "{stderr}");
    let scenario = [
        "nominal",
        "--scenario",
        "models/double_integrator.toml",
        "--out",
        out,
    ];
    let (ok, _, stderr) = vitrum(&[&scenario[..], &["--spec", "models/no_such.vitrum"]].concat());
    assert!(!ok);
    assert!(stderr.contains("models/no_such.vitrum"), "{stderr}");
    let broken = dir.join("broken.vitrum");
    let text = std::fs::read_to_string("../models/double_integrator.vitrum").unwrap();
    let line = 1 + text[..text.find("der(").unwrap()].matches('\n').count();
    std::fs::write(&broken, text.replacen("der(", "dur(", 1)).unwrap();
    let broken = broken.to_str().unwrap();
    let (ok, _, stderr) = vitrum(&[&scenario[..], &["--spec", broken]].concat());
    assert!(!ok);
    assert!(stderr.contains(&format!("{broken}:{line}:")), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Bernoulli's brachistochrone (`models/brachistochrone.toml`, explicit
/// dynamics with the path angle a rate-controlled input): from rest at the
/// origin to (πR, 2R), R = 1 m, under g = 9.81 m/s², the curve of fastest
/// descent is the half arch of the cycloid through both points, descended
/// in T* = π √(R/g) = 1.00303334… s (Johann Bernoulli, *Acta Eruditorum*,
/// 1696–97; the closed form of the cycloid's half period). The optimal angle
/// grows at a constant rate, which a rate-controlled input represents
/// exactly, so only RK4's error (N = 10 intervals of 20 steps) is left.
#[test]
fn nominal_solves_the_brachistochrone_to_the_cycloid() {
    let t = nominal_time("brachistochrone.toml");
    let published = std::f64::consts::PI / 9.81_f64.sqrt();
    assert!(
        (t - published).abs() < 1e-9,
        "T = {t}, T* = π √(R/g) = {published}"
    );
}

/// The default run (the README's first command) imposes every path
/// constraint after every RK4 step, and its report shows them holding between
/// the nodes up to what the RK4 grid misses between steps (the tolerances
/// of `tests/tests/youbot_nominal.rs`).
#[test]
fn nominal_by_default_holds_every_path_constraint_between_nodes() {
    let dir = temp_dir("nominal-default");
    let (ok, stdout, stderr) = vitrum(&["nominal", "--out", dir.to_str().unwrap()]);
    assert!(ok, "vitrum nominal failed: {stderr}");
    assert!(
        stderr.contains("path constraints: at every RK4 step"),
        "{stderr}"
    );
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("nominal.json")).unwrap()).unwrap();
    assert_eq!(v["status"], "solved", "{stdout}");
    check_between_nodes(&v);
    for kind in ["theta", "u"] {
        for e in v["between_nodes"][kind].as_array().unwrap() {
            assert!(e["violation"].as_f64().unwrap() <= 2e-4, "{kind}: {e}");
        }
    }
    let sigma = v["between_nodes"]["sigma_x"]["violation"].as_f64().unwrap();
    assert!(sigma <= 3e-3 * 45e3, "σx violation {sigma}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every built-in model's scenario is solved by `vitrum nominal`, and the
/// summary and `nominal.json` name that model's constraints with their
/// bounds.
#[test]
fn nominal_solves_every_built_in_scenario() {
    for source in vitrum_models::MODELS {
        let dir = temp_dir(&format!("nominal-{}", source.name));
        let scenario = format!("models/{}", source.scenario_file);
        let out = dir.to_str().unwrap();
        let (ok, stdout, stderr) = vitrum(&["nominal", "--scenario", &scenario, "--out", out]);
        assert!(ok, "vitrum nominal {scenario} failed: {stderr}");
        let v: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("nominal.json")).unwrap())
                .unwrap();
        assert_eq!(v["status"], "solved", "{scenario}: {stdout}");
        let (sizes, measures) = vitrum_models::with_model(source.name, Measures).unwrap();
        let measures: Vec<&str> = measures.iter().map(String::as_str).collect();
        check_between_nodes_of(&v, sizes, &measures);
        let bounds = stdout.lines().find(|l| l.starts_with("max ")).unwrap_or("");
        assert_eq!(bounds.matches(" (≤ ").count(), measures.len(), "{stdout}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// The sizes of the state's parts (θ, θ̇, u) and the constraint measures
/// of a built-in model.
struct Measures;

impl vitrum_models::WithModel for Measures {
    type Output = ([usize; 3], Vec<String>);
    fn run<M: vitrum::Model + Clone + 'static>(self, model: M) -> Self::Output {
        (
            vitrum::state_parts(&model).map(|part| part.len()),
            model
                .measure_names()
                .iter()
                .map(|m| m.to_string())
                .collect(),
        )
    }
}

/// `--starts K` solves from K initial times and reports each; the winner
/// is the solved start of lowest T, the first of equals.
#[test]
fn nominal_starts_writes_every_start_and_the_winner() {
    let dir = temp_dir("nominal-starts");
    let (ok, stdout, stderr) = vitrum(&[
        "nominal",
        "--no-strain",
        "--starts",
        "3",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(ok, "vitrum nominal --starts 3 failed: {stderr}");
    assert!(
        stderr.contains("solving from 3 starts in parallel"),
        "{stderr}"
    );
    assert!(stdout.contains("best of 3 starts: start "), "{stdout}");
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("nominal.json")).unwrap()).unwrap();
    let starts = v["starts"].as_array().unwrap();
    let r = 2f64.sqrt();
    for (s, t0) in starts.iter().zip([1.0, r, 1.0 / r]) {
        let initial_time = s["initial_time"].as_f64().unwrap();
        assert!((initial_time - t0).abs() <= 1e-15, "{s}");
        assert_eq!(s["guess"], false);
        for key in ["status", "message", "T", "iterations", "solve_seconds"] {
            assert!(s.get(key).is_some(), "missing `{key}` in {s}");
        }
    }
    assert_eq!(starts.len(), 3);
    let winner = v["best_start"].as_u64().unwrap() as usize;
    let t = v["T"].as_f64().unwrap();
    assert_eq!(starts[winner]["T"].as_f64(), Some(t));
    assert_eq!(
        (v["status"].as_str(), starts[winner]["status"].as_str()),
        (Some("solved"), Some("solved"))
    );
    for (i, s) in starts.iter().enumerate() {
        if s["status"] == "solved" {
            let ti = s["T"].as_f64().unwrap();
            assert!(ti > t || (ti == t && i >= winner), "start {i}: {s}");
        }
    }

    let (ok, _, stderr) = vitrum(&["nominal", "--starts", "0"]);
    assert!(!ok && !stderr.contains("panicked"), "{stderr}");
    assert!(stderr.contains("`0` is not a number of starts"), "{stderr}");

    // Listed starts: all of them by default, no more than them.
    let good = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/youbot_glass.toml"
    ))
    .unwrap();
    let listed = dir.join("listed.toml");
    let text = good.replace(
        "initial_time = 1.0",
        "starts = [0.8, 1.5]\ninitial_time = 1.0",
    );
    std::fs::write(&listed, text).unwrap();
    let out = dir.join("listed");
    let scenario = listed.to_str().unwrap();
    let (ok, _, stderr) = vitrum(&[
        "nominal",
        "--scenario",
        scenario,
        "--starts",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok && !stderr.contains("panicked"), "{stderr}");
    assert!(
        stderr
            .contains("--starts 3: there are only 2 starts (the scenario's transcription.starts)"),
        "{stderr}"
    );
    assert!(!out.join("nominal.json").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn nominal_refuses_an_unknown_hessian_strategy() {
    let (ok, _, stderr) = vitrum(&["nominal", "--hessian", "newton"]);
    assert!(!ok && !stderr.contains("panicked"), "{stderr}");
    assert!(
        stderr.contains("`newton` is not a Hessian strategy (exact, bfgs)"),
        "{stderr}"
    );
}

#[test]
fn nominal_reports_bad_scenarios_with_their_place() {
    let dir = temp_dir("bad-scenario");
    let good = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/youbot_glass.toml"
    ))
    .unwrap();
    let run = |name: &str, text: &str| {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let out = dir.join("out");
        let (ok, stdout, stderr) = vitrum(&[
            "nominal",
            "--scenario",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(!ok, "a bad scenario must fail: {stdout}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(!out.join("nominal.json").exists());
        stderr
    };

    let stderr = run(
        "empty_bound.toml",
        &good.replace("[-1.13, 1.57]", "[1.57, -1.13]"),
    );
    assert!(
        stderr.contains(
            "empty_bound.toml:21:25: error: bounds.theta[1]: empty bound: lo = 1.57 > hi = -1.13"
        ),
        "{stderr}"
    );
    assert!(stderr.contains("^^^^^^^^^^^^^"), "{stderr}");

    let stderr = run(
        "unknown_model.toml",
        &good.replace("model = \"youbot-glass\"", "model = \"two-link\""),
    );
    assert!(
        stderr.contains(
            "unknown_model.toml:4:9: error: model: unknown model `two-link` (built-in models: youbot-glass, youbot-glass-beam, two-link-tray, double-integrator, brachistochrone)"
        ),
        "{stderr}"
    );
    assert!(
        stderr.contains("4 | model = \"two-link\"\n  |         ^^^^^^^^^^"),
        "{stderr}"
    );

    let stderr = run("typo.toml", &good.replace("[initial]", "[initail]"));
    assert!(stderr.contains("typo.toml:"), "{stderr}");
    assert!(stderr.contains("unknown field `initail`"), "{stderr}");

    let missing = dir.join("missing.toml");
    let out = dir.join("out");
    let (ok, _, stderr) = vitrum(&[
        "nominal",
        "--scenario",
        missing.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(stderr.contains("cannot read the scenario file"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn robust_writes_json_csv_and_figures() {
    let dir = temp_dir("robust");
    let out = dir.join("out");
    let (ok, stdout, stderr) = vitrum(&[
        "robust",
        "--out",
        out.to_str().unwrap(),
        "--monte-carlo",
        "70",
        "--refine",
        "2",
        "--omega-iterations",
        "1",
    ]);
    assert!(ok, "vitrum robust failed: {stderr}");
    assert!(stdout.contains("status: solved"), "{stdout}\n{stderr}");
    assert!(stderr.contains("zero-order scheme"), "{stderr}");
    let text = std::fs::read_to_string(out.join("robust.json")).expect("robust.json");
    let v: Value = serde_json::from_str(&text).expect("one JSON object");
    for key in [
        "status",
        "message",
        "T",
        "T_nominal",
        "price",
        "iterations",
        "omega_iterations",
        "solve_seconds",
        "kkt_residual",
        "containment",
        "tau",
        "Q_w",
        "Q_T",
        "epsilon",
        "nodes",
        "intervals",
    ] {
        assert!(v.get(key).is_some(), "missing `{key}` in robust.json");
    }
    // Two SQP iterations of (14) from the zero-order solution, one outer
    // iteration: reported with the law's verdict on its own tube and its
    // Monte Carlo.
    let refined = &v["refined"];
    assert!(refined["iterations"].as_u64().unwrap() <= 2, "{refined}");
    assert_eq!(refined["omega_iterations"], 1, "{refined}");
    assert!(refined["T"].as_f64().unwrap().is_finite(), "{refined}");
    assert!(
        refined["constraint_violation"].as_f64().unwrap() < 1e-2,
        "{refined}"
    );
    let measure = |key: &str| refined[key].as_f64().unwrap_or(f64::NAN);
    let passes =
        measure("check") <= 1e-6 && measure("terminal") <= 1.0 && measure("containment") <= 1.0;
    assert_eq!(refined["verified"], passes, "{refined}");
    assert_eq!(refined["monte_carlo"]["runs"], 70, "{refined}");
    let mc = &v["monte_carlo"];
    assert_eq!(mc["runs"], 70);
    assert_eq!(
        (mc["tube_escapes"].as_u64(), mc["violating_runs"].as_u64()),
        (Some(0), Some(0)),
        "{mc}"
    );
    assert!(mc["max_excursion"].as_f64().unwrap() <= 1.0);
    let (t, t_nominal) = (v["T"].as_f64().unwrap(), v["T_nominal"].as_f64().unwrap());
    assert!(t > t_nominal, "robust T {t} ≤ nominal {t_nominal}");
    assert!((v["price"].as_f64().unwrap() - (t / t_nominal - 1.0)).abs() < 1e-12);
    assert!(v["containment"].as_f64().unwrap() <= 1.0);
    let shape = |x: &Value| -> (usize, usize) {
        let rows = x.as_array().unwrap();
        (rows.len(), rows[0].as_array().unwrap().len())
    };
    assert_eq!(shape(&v["Q_w"]), (3, 3));
    assert_eq!(shape(&v["Q_T"]), (9, 9));
    let nodes = v["nodes"].as_array().unwrap();
    assert_eq!(nodes.len(), 11);
    for node in nodes {
        assert_eq!(node["q"].as_array().unwrap().len(), 9);
        assert_eq!(shape(&node["Q"]), (9, 9));
        assert_eq!(shape(&node["omega_n"]), (9, 9));
    }
    assert!((nodes[10]["t"].as_f64().unwrap() - t).abs() < 1e-9);
    let intervals = v["intervals"].as_array().unwrap();
    assert_eq!(intervals.len(), 10);
    for interval in intervals {
        assert_eq!(interval["v_ref"].as_array().unwrap().len(), 3);
        assert_eq!(shape(&interval["K"]), (3, 9));
        assert!(interval["lambda"].as_f64().unwrap() > 0.0);
        assert!(interval["kappa"].as_f64().unwrap() > 0.0);
    }
    // The tube CSV: a row per integrator step; at each, the strain at the
    // centre lies below its bound less the tube's backoff.
    let csv = std::fs::read_to_string(out.join("robust_tube.csv")).expect("robust_tube.csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (sx, bound) = (column("sigma_x"), column("sigma_x_tightened_bound"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 101);
    for row in &rows {
        assert!(
            row[sx] <= row[bound] + 1e-6 * 45e3,
            "σx {} above {}",
            row[sx],
            row[bound]
        );
    }
    for stem in ["robust_sigma", "robust_theta"] {
        for ext in ["png", "svg"] {
            assert!(out.join(format!("{stem}.{ext}")).is_file(), "{stem}.{ext}");
        }
    }
}

/// `vitrum simulate` of the nominal MPC: one run per boundary-noise kind,
/// each reported with the summary that counts them.
#[test]
fn simulate_writes_every_run_and_their_summary() {
    let dir = temp_dir("simulate");
    let (ok, stdout, stderr) = vitrum(&[
        "simulate",
        "--controller",
        "nominal",
        "--runs",
        "2",
        "--noise",
        "boundary",
        "--seed",
        "5",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("nominal: 2 runs"), "{stdout}");
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("simulate_nominal.json")).unwrap())
            .unwrap();
    let (summary, runs) = (&v["summary"], v["runs"].as_array().unwrap());
    assert_eq!((summary["runs"].as_u64(), runs.len()), (Some(2), 2));
    assert_eq!(v["seed"], 5);
    assert_eq!(runs[0]["noise"], "Boundary { switch: 1 }");
    assert_eq!(runs[1]["noise"], "Boundary { switch: 10 }");
    let strain = |r: &Value| r["violation"]["strain"].as_f64().unwrap();
    let breaking = runs.iter().filter(|r| strain(r) > 0.0).count() as u64;
    assert_eq!(
        summary["violating_runs_by_kind"]["strain"].as_u64(),
        Some(breaking)
    );
    let ratio = runs
        .iter()
        .map(|r| r["max_sigma_over_tau"].as_f64().unwrap())
        .fold(0.0, f64::max);
    assert_eq!(summary["max_sigma_over_tau"].as_f64(), Some(ratio));
    assert!(ratio > 0.9, "the plan runs the strain near τ: {ratio}");
    assert_eq!(summary["tube_escapes"], 0);
    assert!(
        summary["max_excursion"].is_null(),
        "no tube in a nominal MPC: {summary}"
    );
    let replans: u64 = runs.iter().map(|r| r["replans"].as_u64().unwrap()).sum();
    assert_eq!(summary["replans"].as_u64(), Some(replans));
    let (ok, _, stderr) = vitrum(&["simulate", "--controller", "nominal", "--noise", "loud"]);
    assert!(!ok && stderr.contains("loud"), "{stderr}");
}

/// `vitrum mpc` driven line by line from this process, which simulates the
/// noise-free plant with each answer held for 2 ms: malformed lines get
/// errors and the controller goes on; the run ends `done` inside the
/// terminal ellipsoid Q_T of the scenario's `[robust]` table.
#[test]
fn mpc_answers_each_line_and_brings_the_arm_to_its_target() {
    use std::io::{BufRead, BufReader, Write};
    use std::process::Stdio;
    use vitrum::dopri5::Dopri5;
    use vitrum_models::YoubotGlass;
    let mut child = Command::new(env!("CARGO_BIN_EXE_vitrum"))
        .args(["mpc", "--controller", "nominal"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut input = child.stdin.take().unwrap();
    let mut output = BufReader::new(child.stdout.take().unwrap());
    let mut ask = |line: &str| -> Value {
        writeln!(input, "{line}").unwrap();
        let mut reply = String::new();
        output.read_line(&mut reply).unwrap();
        serde_json::from_str(&reply).unwrap()
    };
    for bad in [
        "nonsense",
        r#"{"t": 0, "s": [1, 2]}"#,
        r#"{"t": 0, "s": [0, 0, 0.5, 0, 0, 0, 0, NaN, 0]}"#,
        r#"{"s": []}"#,
    ] {
        let reply = ask(bad);
        assert!(reply["error"].is_string(), "{bad}: {reply}");
    }
    let mut model = YoubotGlass::default();
    let scenario = vitrum::scenario::Scenario::from_toml_str(
        vitrum_models::YOUBOT_GLASS_SCENARIO,
        "youbot_glass.toml",
    )
    .unwrap();
    let (spec, settings) = scenario.resolve_robust(&mut model).unwrap();
    let given = |x: &[Option<f64>]| -> Vec<f64> { x.iter().map(|x| x.unwrap()).collect() };
    let (mut t, mut s) = (0.0, given(&spec.initial));
    let (mut replans, mut answers) = (0, 0);
    let dt = 2e-3;
    loop {
        let reply = ask(&serde_json::json!({ "t": t, "s": s }).to_string());
        answers += 1;
        assert!(reply.get("error").is_none(), "t = {t}: {reply}");
        if reply["done"] == true {
            break;
        }
        replans += usize::from(reply["replanned"] == true);
        if reply["status"].is_string() {
            eprintln!("t = {t:.3}: {} {}", reply["status"], reply["message"]);
        }
        let v: Vec<f64> = serde_json::from_value(reply["v"].clone()).unwrap();
        s = Dopri5::default()
            .integrate(
                &model,
                t,
                &s,
                t + dt,
                |_| v.clone(),
                |_| vec![0.0; YoubotGlass::NW],
                |_, _| {},
            )
            .unwrap();
        t += dt;
        assert!(t < 2.0, "not done after 2 s: {reply}");
    }
    drop(input);
    assert!(child.wait().unwrap().success());
    // Q_T of the built-in scenario is diagonal.
    let (target, n) = (given(&spec.target), YoubotGlass::NS);
    let inside: f64 = (0..n)
        .map(|i| (s[i] - target[i]).powi(2) / settings.terminal[i * n + i])
        .sum();
    eprintln!(
        "{answers} answers, {replans} re-plans, done at t = {t} with (s − s_T)ᵀQ_T⁻¹(s − s_T) = {inside}"
    );
    assert!(inside <= 1.0, "ends outside Q_T: {inside}, s = {s:?}");
    // Holding each answer 2 ms, the plant leaves the plan by what a
    // disturbance would; the first re-plans are used (later ones may find
    // the state beyond what the constraints allow, and keep the plan).
    assert!(replans >= 2, "{replans} re-plans");
    assert!((0.79..0.82).contains(&t), "arrival {t}");
}

/// `vitrum paper` on the case study shortened (a target nearer the start,
/// 4 RK4 steps per interval, 2 tube substeps) with a few runs: montecarlo.json
/// has exactly the three controllers with the six keys each, the nominal
/// MPC breaks the glass where the robust MPC and the tube law do not, and
/// the figures and the report (its HTML with the figures inlined) are
/// written.
#[test]
fn paper_writes_montecarlo_figures_and_report() {
    let dir = temp_dir("paper");
    let case_study = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/youbot_glass.toml"
    ))
    .unwrap();
    let short = [
        (
            "theta = [1.5707963267948966, 0.0, 1.5707963267948966]",
            "theta = [0.5, 0.0, 0.8]",
        ),
        ("steps_per_interval = 10", "steps_per_interval = 4"),
        ("substeps = 10 ", "substeps = 2 "),
    ]
    .iter()
    .fold(case_study, |text, (from, to)| {
        assert!(text.contains(from), "the case study has `{from}`");
        text.replace(from, to)
    });
    let scenario = dir.join("short.toml");
    std::fs::write(&scenario, short).unwrap();
    let out = dir.join("out");
    let (ok, stdout, stderr) = vitrum(&[
        "paper",
        "--scenario",
        scenario.to_str().unwrap(),
        "--mpc-runs",
        "1",
        "--tube-runs",
        "7",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("montecarlo.json")).unwrap())
            .unwrap();
    let keys = |o: &Value| o.as_object().unwrap().keys().cloned().collect::<Vec<_>>();
    assert_eq!(keys(&v), ["nominal_mpc", "robust_mpc", "tube_law"]);
    for c in ["nominal_mpc", "robust_mpc", "tube_law"] {
        assert_eq!(
            keys(&v[c]),
            [
                "runs",
                "violating_runs",
                "tube_escapes",
                "max_sigma_over_tau",
                "T_median",
                "solve_seconds_median"
            ],
            "{c}"
        );
    }
    assert_eq!(v["tube_law"]["runs"], 7);
    assert_eq!(v["nominal_mpc"]["violating_runs"], 1, "{v}");
    assert!(
        v["nominal_mpc"]["max_sigma_over_tau"].as_f64().unwrap() > 1.0,
        "{v}"
    );
    for c in ["robust_mpc", "tube_law"] {
        assert_eq!(
            (&v[c]["violating_runs"], &v[c]["tube_escapes"]),
            (&0.into(), &0.into()),
            "{v}"
        );
        assert!(v[c]["max_sigma_over_tau"].as_f64().unwrap() < 1.0, "{v}");
    }
    let robust_t = v["robust_mpc"]["T_median"].as_f64().unwrap();
    let tube_t = v["tube_law"]["T_median"].as_f64().unwrap();
    assert!(robust_t <= tube_t, "re-plans never arrive later: {v}");
    for file in [
        "fig2_arm.png",
        "fig2_arm.svg",
        "fig3_sigma.png",
        "fig3_sigma.svg",
        "fig4_sigma.png",
        "fig4_sigma.svg",
    ] {
        assert!(out.join(file).is_file(), "{file}: {stdout}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("| nominal T* | 0.2135 s |"), "{report}");
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert_eq!(page.matches("<svg").count(), 3, "every figure inlined");
    assert!(
        page.contains("<table>") && !page.contains("fig3_sigma.svg"),
        "{page}"
    );
}

/// The campaign tests' scenario: a short move whose tube plans in seconds.
const SHORT_MOVE: &str = "cli/tests/short_move.toml";

/// Runs each argument list as one `vitrum` in its own thread, all at once.
fn vitrum_all(runs: &[Vec<String>]) {
    std::thread::scope(|s| {
        let handles: Vec<_> = (runs.iter())
            .map(|args| {
                s.spawn(move || {
                    let args: Vec<&str> = args.iter().map(String::as_str).collect();
                    let (ok, _, stderr) = vitrum(&args);
                    assert!(ok, "vitrum {args:?} failed: {stderr}");
                })
            })
            .collect();
        for h in handles {
            h.join().unwrap();
        }
    });
}

/// `vitrum simulate --controller tube` of the short move with `extra`
/// arguments, writing to `out`.
fn simulate_tube(extra: &[&str], out: &std::path::Path) -> Vec<String> {
    let base = ["simulate", "--controller", "tube", "--scenario", SHORT_MOVE];
    let out = ["--out", out.to_str().unwrap()];
    [&base[..], extra, &out]
        .concat()
        .iter()
        .map(|s| s.to_string())
        .collect()
}

fn json_file(path: &std::path::Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    serde_json::from_str(&text).unwrap()
}

/// Removes every `plan_seconds` (wall times) from a report.
fn without_plan_seconds(mut v: Value) -> Value {
    v.as_object_mut().unwrap().remove("plan_seconds");
    for point in v["points"].as_array_mut().into_iter().flatten() {
        point.as_object_mut().unwrap().remove("plan_seconds");
    }
    v
}

/// The core of sharding: 7 runs of the tube law (every noise kind once)
/// in 3 shards of 2, 2 and 3 runs, merged, are the unsharded campaign —
/// the same runs and the same summary, bit for bit. Then merges of shards
/// that do not make one campaign are refused, naming the file.
#[test]
fn sharded_campaigns_merge_into_the_unsharded_one() {
    let dir = temp_dir("shard");
    let (whole, parts, merged) = (dir.join("whole"), dir.join("parts"), dir.join("merged"));
    let common = ["--runs", "7", "--seed", "3"];
    let mut runs = vec![simulate_tube(&common, &whole)];
    for i in 1..=3 {
        let shard = format!("{i}/3");
        runs.push(simulate_tube(
            &[&common[..], &["--shard", &shard]].concat(),
            &parts,
        ));
    }
    vitrum_all(&runs);
    let part = |i: usize| parts.join(format!("simulate_tube.shard-{i}-of-3.json"));
    let held: Vec<usize> = (1..=3)
        .map(|i| {
            json_file(&part(i))["points"][0]["runs"]
                .as_array()
                .unwrap()
                .len()
        })
        .collect();
    assert_eq!(held, [2, 2, 3]);
    let merge = |inputs: &[&std::path::Path]| {
        let mut args = vec!["merge".to_string()];
        args.extend(inputs.iter().map(|p| p.to_str().unwrap().to_string()));
        args.extend(["--out".into(), merged.to_str().unwrap().into()]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        vitrum(&args)
    };
    let (ok, stdout, stderr) = merge(&[&parts]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("tube: 7 runs"), "{stdout}");
    let (whole, merged_report) = (
        json_file(&whole.join("simulate_tube.json")),
        json_file(&merged.join("simulate_tube.json")),
    );
    assert_eq!(whole["summary"]["runs"], 7);
    let noises: Vec<&Value> = (whole["runs"].as_array().unwrap().iter())
        .map(|r| &r["noise"])
        .collect();
    assert_eq!(
        noises,
        whole["summary"]["noises"]
            .as_array()
            .unwrap()
            .iter()
            .collect::<Vec<_>>()
    );
    assert_eq!(
        without_plan_seconds(merged_report),
        without_plan_seconds(whole)
    );

    // Refusals: each a copy of the shards with one thing wrong.
    let refused = |name: &str, edit: &dyn Fn(&mut Value), file: usize| -> String {
        let bad = dir.join(name);
        std::fs::create_dir_all(&bad).unwrap();
        for i in 1..=3 {
            let mut v = json_file(&part(i));
            if i == file {
                edit(&mut v);
            }
            std::fs::write(
                bad.join(format!("simulate_tube.shard-{i}-of-3.json")),
                v.to_string(),
            )
            .unwrap();
        }
        let (ok, _, stderr) = merge(&[&bad]);
        assert!(!ok, "{name}: merged");
        let named = bad.join(format!("simulate_tube.shard-{file}-of-3.json"));
        assert!(stderr.contains(named.to_str().unwrap()), "{name}: {stderr}");
        stderr
    };
    let e = refused("seed", &|v| v["campaign"]["seed"] = 4.into(), 2);
    assert!(
        e.contains("is not of the campaign of") && e.contains("its seed is 4, not 3"),
        "{e}"
    );
    let e = refused(
        "controller",
        &|v| v["campaign"]["controller"] = "nominal".into(),
        3,
    );
    assert!(e.contains("its controller is \"nominal\""), "{e}");
    let e = refused(
        "scenario",
        &|v| v["campaign"]["scenario_digest"] = "0".into(),
        2,
    );
    assert!(e.contains("its scenario_digest is"), "{e}");
    let e = refused("count", &|v| v["shard"] = "2/4".into(), 2);
    assert!(e.contains("in 4 shards"), "{e}");
    let e = refused("twice", &|v| *v = json_file(&part(1)), 2);
    assert!(e.contains("are both shard 1/3"), "{e}");
    let e = refused(
        "lost run",
        &|v| {
            v["points"][0]["runs"].as_array_mut().unwrap().pop();
        },
        3,
    );
    assert!(
        e.contains("should hold point 0: runs 4..7; it holds point 0: runs 4..6"),
        "{e}"
    );
    let e = refused(
        "noise",
        &|v| v["points"][0]["runs"][0]["noise"] = "Greedy".into(),
        1,
    );
    assert!(e.contains("run 0 ran under `Greedy`"), "{e}");
    let e = refused("plan", &|v| v["points"][0]["noise_period"] = 0.01.into(), 3);
    assert!(e.contains("planned point 0 differently"), "{e}");
    let e = refused(
        "another spec",
        &|v| v["campaign"]["spec_digest"] = "0".into(),
        2,
    );
    assert!(e.contains("spec_digest"), "{e}");
    let (ok, _, stderr) = merge(&[&part(1), &part(3)]);
    assert!(
        !ok && stderr.contains("shards 2 of 3 are missing"),
        "{stderr}"
    );
    let (ok, _, stderr) = vitrum(&["simulate", "--controller", "tube", "--shard", "0/3"]);
    assert!(
        !ok && stderr.contains("shards count from 1 to N"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A sweep of τ over 2 points × 2 runs in 2 shards (one point each) merges
/// into the unsharded sweep, point by point; a bad value is placed in the
/// sweep file before anything is planned.
#[test]
fn sweeps_run_every_point_and_merge_by_point() {
    let dir = temp_dir("sweep");
    let sweep = dir.join("sweep.toml");
    std::fs::write(&sweep, "[parameters]\ntau = [40e3, 45e3]  # Pa\n").unwrap();
    let (whole, parts, merged) = (dir.join("whole"), dir.join("parts"), dir.join("merged"));
    let common = ["--runs", "2", "--sweep", sweep.to_str().unwrap()];
    vitrum_all(&[
        simulate_tube(&common, &whole),
        simulate_tube(&[&common[..], &["--shard", "1/2"]].concat(), &parts),
        simulate_tube(&[&common[..], &["--shard", "2/2"]].concat(), &parts),
    ]);
    let (ok, stdout, stderr) = vitrum(&[
        "merge",
        parts.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    assert!(
        stdout.contains("tube at parameters.tau = 40000.0: 2 runs"),
        "{stdout}"
    );
    let report = json_file(&whole.join("simulate_tube.json"));
    let points = report["points"].as_array().unwrap();
    assert_eq!(points.len(), 2);
    assert_eq!(
        points[1]["values"],
        serde_json::json!({"parameters.tau": 45e3})
    );
    // τ reaches the plan and the runs.
    let ratio = |p: &Value| p["summary"]["max_sigma_over_tau"].as_f64().unwrap();
    assert_ne!(ratio(&points[0]), ratio(&points[1]));
    assert_eq!(
        without_plan_seconds(json_file(&merged.join("simulate_tube.json"))),
        without_plan_seconds(report)
    );
    std::fs::write(&sweep, "[parameters]\ntau = [40e3, 45e3]\nrho = 2500.0\n").unwrap();
    let (ok, _, stderr) = vitrum(
        &simulate_tube(&common, &whole)
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    assert!(!ok);
    let at = format!(
        "{}:3:7: error: parameters.rho: a sweep lists the values of a key",
        sweep.display()
    );
    assert!(stderr.starts_with(&at), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `vitrum robust --starts 3` on the short move: one entry per start in
/// `starts`, in the order of the initial times (the scenario's first), the
/// kept one the solved start of lowest T, and the report's T its T.
#[test]
fn robust_starts_keep_the_solved_start_of_lowest_time() {
    let dir = temp_dir("robust-starts");
    let out = dir.join("out");
    let (ok, _, stderr) = vitrum(&[
        "robust",
        "--scenario",
        SHORT_MOVE,
        "--starts",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    let v = json_file(&out.join("robust.json"));
    let starts = v["starts"].as_array().unwrap();
    assert_eq!(starts.len(), 3);
    let t = |s: &Value| s["T"].as_f64().unwrap();
    let solved: Vec<&Value> = starts.iter().filter(|s| s["status"] == "solved").collect();
    assert!(!solved.is_empty(), "{v}");
    let best = starts
        .iter()
        .find(|s| s["best"] == true)
        .expect("a kept start");
    assert!(solved.iter().all(|s| t(best) <= t(s)), "{v}");
    assert_eq!(v["T"].as_f64(), Some(t(best)));
    let (ok, _, stderr) = vitrum(&["robust", "--starts", "0"]);
    assert!(!ok && stderr.contains("not a number of starts"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `vitrum robust --guess` from its own `robust.json` on the short move:
/// solved after one iteration at the T it started from; a start whose gain
/// has the wrong size is refused, naming the file and the field.
#[test]
fn robust_starts_from_an_earlier_solution() {
    let dir = temp_dir("robust-guess");
    let robust = |out: &std::path::Path, extra: &[&str]| {
        let mut args = vec![
            "robust",
            "--scenario",
            SHORT_MOVE,
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(extra);
        vitrum(&args)
    };
    let (first, again) = (dir.join("first"), dir.join("again"));
    let (ok, _, stderr) = robust(&first, &[]);
    assert!(ok, "{stderr}");
    let cold = json_file(&first.join("robust.json"));
    let guess = first.join("robust.json");
    let (ok, _, stderr) = robust(&again, &["--guess", guess.to_str().unwrap()]);
    assert!(ok, "{stderr}");
    let warm = json_file(&again.join("robust.json"));
    assert_eq!(warm["status"], "solved", "{warm}");
    assert_eq!(warm["iterations"], 1, "{warm}");
    let t = |v: &Value| v["T"].as_f64().unwrap();
    assert!(
        (t(&warm) - t(&cold)).abs() <= 0.01 * t(&cold),
        "{} against {}",
        t(&warm),
        t(&cold)
    );

    let mut bad = cold.clone();
    bad["intervals"][3]["K"][1] = json!([1.0]);
    let bad_path = dir.join("bad.json");
    std::fs::write(&bad_path, bad.to_string()).unwrap();
    let (ok, _, stderr) = robust(&again, &["--guess", bad_path.to_str().unwrap()]);
    assert!(!ok, "a misshapen start must be refused");
    let expected = format!("{}: intervals[3].K: needs 27 entries", bad_path.display());
    assert!(stderr.contains(&expected), "{stderr}");
    let (ok, _, stderr) = robust(
        &again,
        &["--guess", guess.to_str().unwrap(), "--starts", "2"],
    );
    assert!(!ok && stderr.contains("--starts"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}
