//! The `vitrum` binary end to end.

use serde_json::Value;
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
