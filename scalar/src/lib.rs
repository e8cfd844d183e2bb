//! The numeric types that generated Vitrum code is generic over.
//!
//! Every function the model compiler emits is written once against [`Scalar`]
//! and evaluates on `f64` (the solver's hot path) and on [`Interval`]
//! (rigorous enclosures of Hessians over boxes, for the tube's nonlinearity
//! bounder) and on [`Dual`] (exact directional derivatives, for the third
//! derivatives of the tube's exact Hessian). This crate sits below both the symbolic engine (whose tape
//! interpreter is generic over `Scalar` too) and the runtime, which
//! re-exports it.

mod dual;
mod interval;
mod scalar;

pub use dual::Dual;
pub use interval::Interval;
pub use scalar::Scalar;
