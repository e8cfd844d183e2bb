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
//!     fn run<M: Model + Clone + 'static>(self, model: M) -> usize {
//!         model.ns()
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

/// A built-in model's sources: its spec and its scenario, as text.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BuiltIn {
    /// The name scenarios and the CLI write (`youbot-glass`).
    pub name: &'static str,
    /// The spec file's name in this crate (`youbot_glass.vitrum`).
    pub spec_file: &'static str,
    /// Where the spec file is in the source tree this crate was built from
    /// (for compiling it again, with the files it includes, in tests there).
    pub spec_path: &'static str,
    /// The scenario file's name in this crate (`youbot_glass.toml`).
    pub scenario_file: &'static str,
    /// Its scenario: a problem `vitrum nominal` solves (and, with a
    /// `[robust]` table, `vitrum robust`).
    pub scenario: &'static str,
}

/// Lists the built-in models, `"name" => Type, "spec file", "scenario file";`,
/// once: [`NAMES`], [`MODELS`] and [`with_model`] are made from the list.
macro_rules! built_in {
    ($($(#[$cfg:meta])* $name:literal => $model:path, $spec:literal, $scenario:literal;)+) => {
        /// The names of the built-in models, as scenarios and the CLI write them.
        pub const NAMES: &[&str] = &[$($(#[$cfg])* $name),+];

        /// The built-in models' sources, in the order of [`NAMES`].
        pub const MODELS: &[BuiltIn] = &[$($(#[$cfg])* BuiltIn {
            name: $name,
            spec_file: $spec,
            spec_path: concat!(env!("CARGO_MANIFEST_DIR"), "/", $spec),
            scenario_file: $scenario,
            scenario: include_str!(concat!("../", $scenario)),
        }),+];

        /// `visitor.run(model)` with the built-in model called `name`.
        pub fn with_model<V: WithModel>(name: &str, visitor: V) -> Result<V::Output, UnknownModel> {
            match name {
                $($(#[$cfg])* $name => Ok(visitor.run(<$model>::default())),)+
                _ => Err(UnknownModel(name.to_owned())),
            }
        }
    };
}

built_in! {
    "youbot-glass" => crate::YoubotGlass, "youbot_glass.vitrum", "youbot_glass.toml";
    "youbot-glass-beam" => crate::YoubotGlassBeam, "youbot_glass_beam.vitrum", "youbot_glass_beam.toml";
    "two-link-tray" => crate::TwoLinkTray, "two_link_tray.vitrum", "two_link_tray.toml";
    "double-integrator" => crate::DoubleIntegrator, "double_integrator.vitrum", "double_integrator.toml";
    "brachistochrone" => crate::Brachistochrone, "brachistochrone.vitrum", "brachistochrone.toml";
    // Built with the feature `youbot5` only: its generated code is large and
    // slow to compile (sizes and build times in bench/README.md).
    #[cfg(feature = "youbot5")]
    "youbot5-glass" => crate::Youbot5Glass, "youbot5_glass.vitrum", "youbot5_glass.toml";
}
