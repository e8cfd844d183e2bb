//! The robust ellipsoidal tube (Theorem 1): its ODE, the nonlinearity
//! bounder that makes it valid, and the robust OCP (14).
//!
//! With the feedback `µ(t, s) = v_ref + K(s − q)`, the set
//! `E(q(t), Q(t)) = {q + Q^{1/2} ν : ‖ν‖ ≤ 1}` contains every trajectory of
//! `ṡ = f(s, w) + G µ` with `w ∈ E(0, Q_w)` whenever Q follows the tube ODE
//! ([`ode`]) with a bound Ω on the linearisation remainder ([`bounder`]:
//! `Ω_n`, `Ω_c`) and the inputs stay within their bounds.

pub mod between;
pub mod bounder;
pub mod lqr;
pub mod multistart;
pub mod ode;
pub mod packed;
pub mod propagate;
pub mod refine;
pub mod start;
pub mod support;
pub mod tightening;
pub mod transcription;
mod validate;
pub mod verify;
pub mod zero_order;
