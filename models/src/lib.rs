//! Vitrum's built-in models, compiled from the spec files next to this crate.
//!
//! - [`YoubotGlass`]: the KUKA youBot (3 joints) carrying a glass plate
//!   (`youbot_glass.vitrum`, docs/model.md).
//!
//! [`with_model`] selects one by name ([`NAMES`]).

mod registry;

pub use registry::{NAMES, UnknownModel, WithModel, with_model};

vitrum::include_model!("youbot_glass.vitrum");

/// The case-study scenario (`youbot_glass.toml`): the nominal time-optimal
/// transfer of docs/problems.md with τ = 45 kPa.
pub const YOUBOT_GLASS_SCENARIO: &str = include_str!("../youbot_glass.toml");

/// The case study with Table I's literal τ = 45 MPa
/// (`youbot_glass_table.toml`), under which the strain constraint is
/// inactive (docs/reproduction.md).
pub const YOUBOT_GLASS_TABLE_SCENARIO: &str = include_str!("../youbot_glass_table.toml");
