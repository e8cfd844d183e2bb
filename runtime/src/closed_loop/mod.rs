//! The closed loop: controllers that re-plan from measured states, the
//! nonlinear plant under process noise w(t) ∈ W, and what a run records.
//!
//! A [`Controller`] is asked at the start of every interval of its plan —
//! with the state measured there — which feedback [`Law`] to apply until
//! the interval ends: `µ(t, x) = v_ref + K(x − q(t))` with the reference
//! trajectory q integrated from the interval's start (`K = 0`: the open
//! loop of a nominal plan). [`ClosedLoop`] integrates the plant under that
//! law with the adaptive integrator, draws the noise ([`Noise`]) and checks
//! every path constraint and the tube, if the law has one.
//!
//! The controllers: [`TubeLaw`] applies a solved tube's law and never
//! re-plans; [`NominalMpc`] re-solves the nominal OCP (7) from the measured
//! state at every interval, on the remaining intervals (a shrinking horizon);
//! [`RobustMpc`] re-plans a verified tube from the measured state in the
//! same way and keeps the old one, still valid, when the new one fails.
//! [`campaign`] runs one of them many times in parallel ([`Summary`]);
//! [`Stream`] answers measurements of a real control loop.

mod campaign;
mod law;
mod noise;
mod nominal_mpc;
mod plant;
mod replan;
mod robust_mpc;
mod stream;
mod tube_law;

pub use campaign::{Summary, campaign};
pub use law::{Controller, Decision, Law};
pub use noise::{Disturbance, Noise};
pub use nominal_mpc::{NominalMpc, SOFT_PENALTY};
pub use plant::{ClosedLoop, Run, Violations};
pub use replan::FEASIBLE_VIOLATION;
pub use robust_mpc::RobustMpc;
pub use stream::{Answer, Stream};
pub use tube_law::TubeLaw;
