//! Vitrum's model compiler.
//!
//! A model spec (`docs/spec-language.md`) is parsed ([`spec::parse_str`]),
//! lowered to expressions in one hash-consed DAG ([`spec::lower`] →
//! [`SymbolicModel`]), differentiated ([`diff`]), cut into straight-line functions
//! ([`functions`] → [`Tape`]s) and emitted as Rust ([`emit`]). Everything here
//! is an ordinary library: the proc macros in `vitrum-macros` are thin
//! wrappers, and tests and `vitrum expand` call the same code.

pub mod diff;
pub mod emit;
pub mod functions;
pub mod graph;
pub mod mechanics;
pub mod model;
pub mod payload;
pub mod spec;
pub mod symbols;
pub mod tape;
pub mod value;

pub use functions::{Function, ModelFunctions, model_functions};
pub use graph::{Graph, Id, Node};
pub use model::SymbolicModel;
pub use tape::Tape;

/// A spec, lowered, with its functions built.
#[derive(Clone, Debug)]
pub struct Compiled {
    /// The lowered model.
    pub model: SymbolicModel,
    /// Its generated functions.
    pub functions: ModelFunctions,
}

impl Compiled {
    /// The Rust source of the model (see [`emit::emit_model`]).
    pub fn rust(&self, spec_path: Option<&str>) -> String {
        emit::emit_model(&self.model, &self.functions, spec_path)
    }
}

/// Parses, lowers and builds the functions of spec source text. Error spans
/// are positions in `source` (render them with [`spec::Diagnostics::render`]).
pub fn compile_str(source: &str) -> Result<Compiled, spec::Diagnostics> {
    compiled(spec::lower(&spec::parse_str(source)?)?)
}

/// The same for spec tokens (an inline `model! { … }`).
pub fn compile_tokens(tokens: proc_macro2::TokenStream) -> Result<Compiled, spec::Diagnostics> {
    compiled(spec::lower(&spec::parse_tokens(tokens)?)?)
}

fn compiled(mut model: SymbolicModel) -> Result<Compiled, spec::Diagnostics> {
    let functions = model_functions(&mut model);
    Ok(Compiled { model, functions })
}
