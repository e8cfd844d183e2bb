//! The spec language: syntax tree, parser, diagnostics, lowering.
//!
//! A spec (`model Name { … }`, Rust-token syntax) declares coordinates,
//! inputs, an optional disturbance, parameters, `let`s, bodies, box payloads
//! and constraints, and may `include` the items of other files;
//! [`parse_file`] (which splices in the included files), [`parse_str`] and
//! [`parse_tokens`] turn it into an [`ast::Spec`] and [`lower`] into a [`SymbolicModel`](crate::SymbolicModel), collecting every
//! error as a [`Diagnostic`]. The user documentation of the language — every
//! item, field, expression form, built-in and type rule, the abs-sum lowering
//! of constraints, and what the generated type offers — is
//! `docs/spec-language.md` at the repository root.

pub mod ast;
mod diagnostic;
mod expr;
mod files;
mod lower;
mod parse;

pub use diagnostic::{Diagnostic, Diagnostics};
pub use files::{SpecErrors, SpecFiles, parse_file};
pub use lower::lower;
pub use parse::{parse_str, parse_tokens};
