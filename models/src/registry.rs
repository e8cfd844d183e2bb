//! The built-in models by name: the one place that maps a scenario's
//! `model = "…"` (and the CLI's model argument) to a compiled type.
//!
//! A name selects a type, so what is done with the model is written once,
//! generically, as a [`WithModel`] visitor:
//!
//! ```
//! use vitrum::Model;
//! use vitrum_models::{WithModel, with_model};
//!
//! struct States;
//! impl WithModel for States {
//!     type Output = usize;
//!     fn run<M: Model + Clone + 'static>(self, _model: M) -> usize {
//!         M::NS
//!     }
//! }
//! assert_eq!(with_model("youbot-glass", States), Ok(9));
//! assert!(with_model("two-link", States).is_err());
//! ```

use vitrum::Model;

/// What to do with a built-in model, whichever it is: [`with_model`] calls
/// `run` with the model a name selects.
pub trait WithModel {
    /// What `run` gives.
    type Output;
    /// Runs on `model`, at its spec's parameter values.
    fn run<M: Model + Clone + 'static>(self, model: M) -> Self::Output;
}

/// A name that is not a built-in model's.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown model `{name}` (built-in models: {known})", name = .0, known = NAMES.join(", "))]
pub struct UnknownModel(pub String);

/// Lists the built-in models, `"name" => Type from "spec file"`, once:
/// [`NAMES`], [`SPEC_FILES`] and [`with_model`] are made from the list.
macro_rules! built_in {
    ($($name:literal => $model:ty, $file:literal),+ $(,)?) => {
        /// The names of the built-in models, as scenarios and the CLI write them.
        pub const NAMES: &[&str] = &[$($name),+];

        /// Each built-in model's spec file (in [`NAMES`] order), relative to
        /// this crate's directory: what the tape interpreter reads.
        pub const SPEC_FILES: &[&str] = &[$($file),+];

        /// `visitor.run(model)` with the built-in model called `name`.
        pub fn with_model<V: WithModel>(name: &str, visitor: V) -> Result<V::Output, UnknownModel> {
            match name {
                $($name => Ok(visitor.run(<$model>::default())),)+
                _ => Err(UnknownModel(name.to_owned())),
            }
        }
    };
}

built_in! {
    "youbot-glass" => crate::YoubotGlass, "youbot_glass.vitrum",
    "double-integrator" => crate::DoubleIntegrator, "double_integrator.vitrum",
    "brachistochrone" => crate::Brachistochrone, "brachistochrone.vitrum",
}
