//! The spec language: syntax tree, parser, diagnostics, lowering.
//!
//! See `docs/spec-language.md` for the language itself.

pub mod ast;
mod diagnostic;
mod expr;
mod lower;
mod parse;

pub use diagnostic::{Diagnostic, Diagnostics};
pub use lower::lower;
pub use parse::{parse_str, parse_tokens};
