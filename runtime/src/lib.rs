//! Vitrum: time-optimal, robust model predictive control of robot arms that
//! carry fragile payloads.
//!
//! A model spec file is compiled at build time by [`include_model!`] (or
//! written inline with [`model!`]) into a type implementing [`Model`]: the
//! dynamics `ṡ = f(s, w) + G v` of docs/model.md, their Jacobians and Hessians,
//! payload loads and smooth constraint pieces, all generic over [`Scalar`] so
//! that the same code evaluates on `f64` and on rigorous [`Interval`]s.
//! [`ocp`] transcribes the nominal time-optimal problem by multiple shooting
//! ([`rk4`]) and [`sqp`] solves it. [`tube`] bounds what a tube's
//! linearisation leaves out ([`tube::bounder`]), and [`closed_loop`] runs
//! the controllers on the plant under noise. With the feature `interpreter`,
//! `Interpreted` reads a spec file at run time instead, for trying a
//! model out without a build.
#![allow(non_snake_case)]

pub mod closed_loop;
pub mod dopri5;
#[cfg(feature = "interpreter")]
mod interpreted;
mod model;
pub mod nlp;
pub mod ocp;
pub mod rk4;
pub mod scenario;
pub mod sqp;
pub mod tube;

#[cfg(feature = "interpreter")]
pub use interpreted::{Interpreted, InterpretedParams};
pub use model::{Model, Name, Parameters, state_parts};
pub use vitrum_macros::{include_model, model};
pub use vitrum_scalar::{Dual, Interval, Scalar};

/// What generated code names; not a public API (it may change in any release).
#[doc(hidden)]
pub mod __private {
    pub use crate::model::{Model, Name, Parameters, array, array_mut};
    pub use vitrum_scalar::Scalar;
}
