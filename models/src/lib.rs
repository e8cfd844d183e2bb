//! Vitrum's built-in models, compiled from the spec files next to this crate.
//!
//! - [`YoubotGlass`]: the KUKA youBot (3 joints) carrying a glass plate
//!   (`youbot_glass.vitrum`, docs/model.md).
//! - [`YoubotGlassBeam`]: the same arm and plate with the complete normal
//!   stress of the plate's clamped section (`youbot_glass_beam.vitrum`,
//!   docs/models.md); both include `youbot_arm_plate.vitrum`.
//! - [`TwoLinkTray`]: a planar two-link arm carrying a tray held by friction
//!   alone (`two_link_tray.vitrum`, docs/models.md).
//! - [`DoubleIntegrator`] and [`Brachistochrone`]: explicit dynamics, two
//!   minimum-time benchmarks with known optima (`double_integrator.vitrum`,
//!   `brachistochrone.vitrum`, docs/spec-language.md).
//! - `Youbot5Glass`: the youBot's full five-joint arm carrying the plate
//!   (`youbot5_glass.vitrum`, docs/models.md), with the feature `youbot5`.
//!
//! [`with_model`] selects one by name ([`NAMES`]).

mod registry;

pub use registry::{BuiltIn, MODELS, NAMES, UnknownModel, WithModel, with_model};

vitrum::include_model!("youbot_glass.vitrum");
vitrum::include_model!("youbot_glass_beam.vitrum");
vitrum::include_model!("two_link_tray.vitrum");
vitrum::include_model!("double_integrator.vitrum");
vitrum::include_model!("brachistochrone.vitrum");
#[cfg(feature = "youbot5")]
vitrum::include_model!("youbot5_glass.vitrum");

/// The case-study scenario (`youbot_glass.toml`): the nominal time-optimal
/// transfer of docs/problems.md with τ = 45 kPa.
pub const YOUBOT_GLASS_SCENARIO: &str = MODELS[0].scenario;

/// The case study with Table I's literal τ = 45 MPa
/// (`youbot_glass_table.toml`), under which the strain constraint is
/// inactive (docs/reproduction.md).
pub const YOUBOT_GLASS_TABLE_SCENARIO: &str = include_str!("../youbot_glass_table.toml");

/// The minimum-time double integrator (`double_integrator.toml`): rest to
/// rest over 1 with |ẍ| ≤ 1, T* = 2.
pub const DOUBLE_INTEGRATOR_SCENARIO: &str = include_str!("../double_integrator.toml");

/// The brachistochrone from rest to (πR, 2R) (`brachistochrone.toml`),
/// T* = π √(R/g).
pub const BRACHISTOCHRONE_SCENARIO: &str = include_str!("../brachistochrone.toml");
