//! The robust ellipsoidal tube (Theorem 1): its ODE and the nonlinearity
//! bounder that makes it valid.
//!
//! With the feedback `µ(t, s) = v_ref + K(s − q)`, the set `E(q(t), Q(t))`
//! contains every trajectory of `ṡ = f(s, w) + G µ` with `w ∈ E(0, Q_w)`
//! whenever Q follows the tube ODE ([`ode`]) with a bound Ω on the
//! linearisation remainder and the inputs stay within their bounds.

pub mod ode;
pub mod packed;
pub mod tightening;
