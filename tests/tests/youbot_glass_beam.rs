//! The youBot with the complete normal stress of the plate's clamped section
//! (`youbot_glass_beam.vitrum`): the case study's mechanics (both specs
//! include `youbot_arm_plate.vitrum`), a stress that is the section's as
//! written here by hand from the loads, and what it says of the two optima.

mod common;

use common::{disturbance, rng, state};
use vitrum::ocp::{NominalSolution, solve_nominal};
use vitrum::scenario::Scenario;
use vitrum::sqp::{SqpSettings, SqpStatus};
use vitrum::{Model, Parameters};
use vitrum_models::{MODELS, YoubotGlass, YoubotGlassBeam};

/// Each function of both models at `(s, w)`.
fn outputs<M: Model>(m: &M, s: &[f64], w: &[f64]) -> Vec<Vec<f64>> {
    type Eval<M> = fn(&M, &[f64], &[f64], &mut [f64]);
    let functions: [(Eval<M>, usize); 6] = [
        (M::dynamics, m.ns()),
        (M::jac_s, m.ns() * m.ns()),
        (M::mass_matrix, m.nq() * m.nq()),
        (M::bias, m.nq()),
        (M::energy, 2),
        (M::loads, 6),
    ];
    (functions.iter())
        .map(|(f, n)| {
            let mut out = vec![0.0; *n];
            f(m, s, w, &mut out);
            out
        })
        .collect()
}

#[test]
fn the_beam_model_has_the_case_studys_mechanics() {
    let (glass, beam) = (YoubotGlass::default(), YoubotGlassBeam::default());
    let mut r = rng(11);
    for _ in 0..500 {
        let (s, w) = (state(&mut r), disturbance(&mut r));
        assert_eq!(
            outputs(&glass, &s, &w),
            outputs(&beam, &s, &w),
            "at s = {s:?}"
        );
    }
}

/// `rot_z(a) · rot_x(b) · rot_y(c)`, row-major.
fn gripper_frame(theta: &[f64]) -> [[f64; 3]; 3] {
    let (sa, ca) = theta[0].sin_cos();
    let (sb, cb) = theta[1].sin_cos();
    let (sc, cc) = theta[2].sin_cos();
    let z = [[ca, -sa, 0.0], [sa, ca, 0.0], [0.0, 0.0, 1.0]];
    let x = [[1.0, 0.0, 0.0], [0.0, cb, -sb], [0.0, sb, cb]];
    let y = [[cc, 0.0, sc], [0.0, 1.0, 0.0], [-sc, 0.0, cc]];
    let mul = |a: [[f64; 3]; 3], b: [[f64; 3]; 3]| {
        std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
    };
    mul(mul(z, x), y)
}

/// σ = |F_y| / (c₂c₃) + |M_z| / (c₂c₃²/6) + |Mₓ| / (c₃c₂²/6), with the
/// gripper-frame components of the plate's loads.
fn section_stress(s: &[f64]) -> f64 {
    let mut loads = [0.0; 6];
    YoubotGlassBeam::default().loads(s, &[0.0; 3], &mut loads);
    let (force, moment) = loads.split_at(3);
    let frame = gripper_frame(&s[..3]);
    let along = |v: &[f64], axis: usize| (0..3).map(|i| v[i] * frame[i][axis]).sum::<f64>();
    let (c2, c3) = (0.1, 0.002);
    along(force, 1).abs() / (c2 * c3)
        + along(moment, 2).abs() / (c2 * c3 * c3 / 6.0)
        + along(moment, 0).abs() / (c3 * c2 * c2 / 6.0)
}

fn stress(s: &[f64]) -> f64 {
    let mut sigma = [0.0];
    YoubotGlassBeam::default().measures(s, &[0.0; 3], &mut sigma);
    sigma[0]
}

#[test]
fn its_stress_is_the_sections() {
    let mut r = rng(12);
    for _ in 0..2000 {
        let s = state(&mut r);
        let (generated, by_hand) = (stress(&s), section_stress(&s));
        assert!(
            (generated - by_hand).abs() <= 1e-12 * by_hand.abs().max(1.0),
            "σ = {generated} against {by_hand} at s = {s:?}"
        );
    }
}

/// The nominal optimum of a built-in model's scenario.
fn optimum<M: Model + Default>(name: &str) -> (M, NominalSolution) {
    let source = MODELS
        .iter()
        .find(|m| m.name == name)
        .expect("a built-in model");
    let mut model = M::default();
    let scenario = Scenario::from_toml_str(source.scenario, source.scenario_file).unwrap();
    let spec = scenario.resolve(&mut model).unwrap();
    let solution = solve_nominal(&model, spec, None, &SqpSettings::default(), 10, |_| {}).unwrap();
    assert_eq!(solution.status, SqpStatus::Solved, "{name}");
    (model, solution)
}

/// At Table I's 45 MPa the complete stress does not bind: its largest value
/// on the beam model's optimum is the end pose's, where the plate's weight
/// bends it across its thickness. The case study's optimum, shaped by the
/// paper's strains, which leave out M_z, twists the plate to a far larger
/// stress.
#[test]
fn the_papers_strains_leave_out_the_largest_stress() {
    let (beam, beam_optimum) = optimum::<YoubotGlassBeam>("youbot-glass-beam");
    let peak = |sol: &NominalSolution| sol.fine.s.iter().map(|s| stress(s)).fold(0.0, f64::max);
    let end = stress(beam_optimum.node_s.last().unwrap());
    let tau = beam.params().by_name("tau").unwrap();
    assert!(
        peak(&beam_optimum) <= end * (1.0 + 1e-6),
        "{} > {end}",
        peak(&beam_optimum)
    );
    assert!(end < 0.5 * tau, "end pose stress {end} against τ = {tau}");
    let (_, case_study) = optimum::<YoubotGlass>("youbot-glass");
    assert!(
        peak(&case_study) > 1.5 * end,
        "{} against {end}",
        peak(&case_study)
    );
    assert!(peak(&case_study) < tau);
}
