//! The controllers the CLI runs in closed loop, built from a scenario:
//! `--controller nominal|robust|tube` of `vitrum simulate` and `vitrum mpc`.

use clap::ValueEnum;
use std::time::Instant;
use vitrum::Model;
use vitrum::closed_loop::{Controller, Decision, NominalMpc, RobustMpc, TubeLaw};
use vitrum::ocp::{NominalSolution, OcpSpec, solve_nominal};
use vitrum::scenario::MpcTable;
use vitrum::sqp::SqpStatus;
use vitrum::tube::zero_order::{ZeroOrder, ZeroOrderSettings, ZeroOrderStatus, solve_zero_order};

/// The controllers a closed loop can run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ControllerKind {
    /// Shrinking-horizon nominal time-optimal MPC: (7) re-solved from the
    /// measured state at every interval, its plan applied open loop between.
    Nominal,
    /// Shrinking-horizon robust tube MPC: a tube re-planned from the
    /// measured state (Q = εI there) at every interval, used if it passes on
    /// its own tube; its law µ = v_ref + K(x − q(t)) applied between.
    Robust,
    /// The robust tube's feedback law µ = v_ref + K(x − q(t)), never
    /// re-solved (the tube by the zero-order scheme, as `vitrum robust`).
    Tube,
}

impl ControllerKind {
    /// The name in file names and reports.
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::Nominal => "nominal",
            ControllerKind::Robust => "robust",
            ControllerKind::Tube => "tube",
        }
    }
}

/// One of the controllers.
pub enum AnyController<'m, M: Model> {
    /// See [`ControllerKind::Nominal`].
    Nominal(Box<NominalMpc<'m, M>>),
    /// See [`ControllerKind::Robust`].
    Robust(Box<RobustMpc<'m, M>>),
    /// See [`ControllerKind::Tube`].
    Tube(TubeLaw),
}

// Not derived: that would ask `M: Clone`, and the model is borrowed.
impl<M: Model> Clone for AnyController<'_, M> {
    fn clone(&self) -> Self {
        match self {
            AnyController::Nominal(c) => AnyController::Nominal(Box::new(c.as_ref().clone())),
            AnyController::Robust(c) => AnyController::Robust(Box::new(c.as_ref().clone())),
            AnyController::Tube(c) => AnyController::Tube(c.clone()),
        }
    }
}

impl<M: Model> Controller for AnyController<'_, M> {
    fn decide(&mut self, t: f64, s: &[f64]) -> Decision {
        match self {
            AnyController::Nominal(c) => c.decide(t, s),
            AnyController::Robust(c) => c.decide(t, s),
            AnyController::Tube(c) => c.decide(t, s),
        }
    }
}

/// A controller with its first plan made.
pub struct Built<'m, M: Model> {
    /// The controller.
    pub controller: AnyController<'m, M>,
    /// Wall time of the first plan (s).
    pub plan_seconds: f64,
    /// The first plan's RK4 step (s): the unit of the noise's switching.
    pub step: f64,
}

/// Solves the first plan of `kind` for the scenario's problem — the nominal
/// OCP, or the zero-order tube — and builds its controller, which re-plans
/// as the `[mpc]` table says; says on stderr what it solves.
pub fn build<'m, M: Model + Sync>(
    kind: ControllerKind,
    model: &'m M,
    spec: &OcpSpec,
    settings: &ZeroOrderSettings,
    mpc: &MpcTable,
) -> Result<Built<'m, M>, String> {
    let clock = Instant::now();
    let (controller, step) = match kind {
        ControllerKind::Nominal => {
            let first = first_nominal(model, spec, settings)?;
            nominal_controller(model, spec, settings, &first, mpc)
        }
        ControllerKind::Robust | ControllerKind::Tube => {
            let first = first_tube(model, spec, settings)?;
            tube_controller(kind, model, spec, settings, &first, mpc)?
        }
    };
    Ok(Built {
        controller,
        plan_seconds: clock.elapsed().as_secs_f64(),
        step,
    })
}

/// The nominal MPC's first plan: the nominal optimum, or why there is none.
pub fn first_nominal<M: Model>(
    model: &M,
    spec: &OcpSpec,
    settings: &ZeroOrderSettings,
) -> Result<NominalSolution, String> {
    eprintln!("the first nominal plan …");
    let first = solve_nominal(model, spec.clone(), None, &settings.sqp, 1, |_| {})
        .map_err(|e| e.to_string())?;
    if first.status != SqpStatus::Solved {
        return Err(format!("the first nominal plan failed: {}", first.message));
    }
    Ok(first)
}

/// The robust controllers' first plan: the zero-order tube, or why there is
/// none.
pub fn first_tube<M: Model>(
    model: &M,
    spec: &OcpSpec,
    settings: &ZeroOrderSettings,
) -> Result<ZeroOrder, String> {
    eprintln!("the robust tube (zero-order scheme, seconds) …");
    let solved =
        solve_zero_order(model, spec, settings, None, |_| {}).map_err(|e| e.to_string())?;
    match (&solved.status, &solved.tube) {
        (ZeroOrderStatus::Solved, Some(_)) => Ok(solved),
        _ => Err(format!("the robust tube failed: {}", solved.message)),
    }
}

/// The nominal MPC from its first plan, re-planning as `table` says, and
/// that plan's RK4 step (s).
pub fn nominal_controller<'m, M: Model>(
    model: &'m M,
    spec: &OcpSpec,
    settings: &ZeroOrderSettings,
    first: &NominalSolution,
    table: &MpcTable,
) -> (AnyController<'m, M>, f64) {
    let step = first.time / (spec.intervals * spec.steps_per_interval) as f64;
    let mut mpc = NominalMpc::new(model, spec, &settings.sqp, first);
    mpc.replan_every = table.replan_every;
    mpc.soft_penalty = (table.soft_penalty > 0.0).then_some(table.soft_penalty);
    (AnyController::Nominal(Box::new(mpc)), step)
}

/// The robust MPC (re-planning every `table.replan_every` intervals) or the
/// tube law (`kind`) from a solved tube, and the tube's RK4 step (s).
pub fn tube_controller<'m, M: Model>(
    kind: ControllerKind,
    model: &'m M,
    spec: &OcpSpec,
    settings: &ZeroOrderSettings,
    first: &ZeroOrder,
    table: &MpcTable,
) -> Result<(AnyController<'m, M>, f64), String> {
    let tube = first.tube.as_ref().ok_or("the robust solve made no tube")?;
    let step = tube.t[1] - tube.t[0];
    let invalid = "the tube has a Q that is not positive definite";
    let controller = match kind {
        ControllerKind::Robust => {
            let mut mpc = RobustMpc::new(model, spec, settings, first).ok_or(invalid)?;
            mpc.replan_every = table.replan_every;
            AnyController::Robust(Box::new(mpc))
        }
        ControllerKind::Tube => AnyController::Tube(
            TubeLaw::new(tube, &first.law, spec.steps_per_interval).ok_or(invalid)?,
        ),
        ControllerKind::Nominal => return Err("the nominal MPC starts from a nominal plan".into()),
    };
    Ok((controller, step))
}
