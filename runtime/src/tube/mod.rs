//! Ellipsoidal tubes `E(q, Q) = {q + Q^{1/2} ν : ‖ν‖ ≤ 1}` around a nominal
//! trajectory, and what they need from the model.
//!
//! [`bounder`] encloses the linearisation remainder of the dynamics and of
//! the constraint pieces over a tube point (`Ω_n`, `Ω_c`).

pub mod bounder;
