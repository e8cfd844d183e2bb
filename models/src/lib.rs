//! Vitrum's built-in models, compiled from the spec files next to this crate.
//!
//! - [`YoubotGlass`]: the KUKA youBot (3 joints) carrying a glass plate
//!   (`youbot_glass.vitrum`, DESIGN.md §2).

vitrum::include_model!("youbot_glass.vitrum");
