//! What a user of Vitrum writes: a spec file of its own
//! (`turntable_arm.vitrum`: a one-link arm turning about the vertical axis
//! with a tray whose clamp holds a bounded shear force), compiled by
//! [`vitrum::include_model!`], and a nominal time-optimal turn solved
//! through the library — no scenario file, no CLI.

use vitrum::ocp::{NominalSolution, OcpSpec, SpecError, at_rest, solve_nominal};
use vitrum::sqp::SqpSettings;

vitrum::include_model!("turntable_arm.vitrum");

/// The bounds of the turn: |θ| ≤ π, |u| ≤ 10 N·m (the shear bound is
/// the tighter one), |v| ≤ `rate` N·m/s.
pub fn turn_spec(
    arm: &TurntableArm,
    angle: f64,
    rate: f64,
    intervals: usize,
) -> Result<OcpSpec, SpecError> {
    let pi = std::f64::consts::PI;
    OcpSpec::builder()
        .initial(at_rest(arm, &[0.0]))
        .target(at_rest(arm, &[angle]))
        .theta([(-pi, pi)])
        .u([(-10.0, 10.0)])
        .v([(-rate, rate)])
        .intervals(intervals)
        .build(arm)
}

/// The time-optimal turn from rest at θ = 0 to rest at `angle` (rad) of
/// [`turn_spec`], re-simulated with 10 substeps per RK4 step.
pub fn turn(
    arm: &TurntableArm,
    angle: f64,
    rate: f64,
    intervals: usize,
) -> Result<NominalSolution, SpecError> {
    let spec = turn_spec(arm, angle, rate, intervals)?;
    solve_nominal(arm, spec, None, &SqpSettings::default(), 10, |_| {})
}

/// The README's example, run as a doctest of this crate.
#[cfg(doctest)]
#[doc = include_str!("../../README.md")]
pub struct ReadmeDoctests;
