//! The youBot model against an independent CasADi implementation of
//! docs/model.md (`bench/casadi/youbot_model.py`, values stored in
//! `bench/casadi/reference_values.json`).

mod common;

use common::{close, workspace_file};
use serde_json::Value;
use vitrum::Model;
use vitrum_models::YoubotGlass;

fn floats(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(floats).collect(),
        Value::Number(n) => vec![n.as_f64().expect("number")],
        other => panic!("unexpected {other}"),
    }
}

#[test]
fn matches_the_casadi_reference() {
    let text = std::fs::read_to_string(workspace_file("bench/casadi/reference_values.json"))
        .expect("reference file");
    let cases: Vec<Value> = serde_json::from_str(&text).expect("json");
    assert!(cases.len() >= 10);
    let m = YoubotGlass::default();
    for case in &cases {
        let (s, w) = (floats(&case["s"]), floats(&case["w"]));
        let call = |f: fn(&YoubotGlass, &[f64], &[f64], &mut [f64]), n: usize| {
            let mut out = vec![0.0; n];
            f(&m, &s, &w, &mut out);
            out
        };
        let loads = call(YoubotGlass::loads, 6);
        let measures = call(YoubotGlass::measures, 2);
        let energy = call(YoubotGlass::energy, 2);
        let ours: [(&str, Vec<f64>); 10] = [
            ("f", call(YoubotGlass::dynamics, 9)),
            ("gamma", call(YoubotGlass::mass_matrix, 9)),
            ("h", call(YoubotGlass::bias, 3)),
            ("F", loads[..3].to_vec()),
            ("M", loads[3..].to_vec()),
            ("sigma_x", vec![measures[0]]),
            ("sigma_y", vec![measures[1]]),
            ("jac_s", call(YoubotGlass::jac_s, 81)),
            ("Ek", vec![energy[0]]),
            ("Ep", vec![energy[1]]),
        ];
        for (key, values) in ours {
            let reference = floats(&case[key]);
            assert_eq!(reference.len(), values.len(), "{key}");
            let scale = reference.iter().map(|v| v.abs()).fold(1.0, f64::max);
            for (a, b) in values.iter().zip(&reference) {
                assert!(
                    close(*a / scale, *b / scale, 1e-9),
                    "{key}: {values:?} vs CasADi {reference:?} at s = {s:?}"
                );
            }
        }
    }
}
