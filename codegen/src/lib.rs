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
pub mod tables;
pub mod tape;
pub mod value;

pub use functions::{Function, ModelFunctions, model_functions};
pub use graph::{Graph, Id, Node};
pub use model::SymbolicModel;
pub use tables::Tables;
pub use tape::Tape;

use std::path::{Path, PathBuf};

/// A spec, lowered, with its functions built.
#[derive(Clone, Debug)]
pub struct Compiled {
    /// The lowered model.
    pub model: SymbolicModel,
    /// Its generated functions.
    pub functions: ModelFunctions,
    /// The spec files it was read from, its own first (none for spec text).
    pub files: Vec<PathBuf>,
}

impl Compiled {
    /// The Rust source of the model (see [`emit::emit_model`]); it names
    /// every spec file so that Cargo rebuilds it when one changes.
    pub fn rust(&self) -> String {
        let files: Vec<&str> = (self.files.iter())
            .map(|f| {
                f.to_str()
                    .expect("spec paths are UTF-8 (checked when read)")
            })
            .collect();
        emit::emit_model(&self.model, &self.functions, &files)
    }
}

/// Reads, parses, lowers and builds the functions of the spec file at
/// `path` and of the files it includes; `shown` is how errors name the file
/// (e.g. the path as the user wrote it).
pub fn compile_file(path: &Path, shown: &str) -> Result<Compiled, spec::SpecErrors> {
    let (spec, files) = spec::parse_file(path, shown)?;
    match spec::lower(&spec) {
        Ok(model) => Ok(compiled(model, files.paths().map(Path::to_owned).collect())),
        Err(diagnostics) => Err(spec::SpecErrors { files, diagnostics }),
    }
}

/// Parses, lowers and builds the functions of spec source text (which
/// cannot `include`). Error spans are positions in `source` (render them with
/// [`spec::Diagnostics::render`]).
pub fn compile_str(source: &str) -> Result<Compiled, spec::Diagnostics> {
    Ok(compiled(
        spec::lower(&spec::parse_str(source)?)?,
        Vec::new(),
    ))
}

/// The same for spec tokens (an inline `model! { … }`).
pub fn compile_tokens(tokens: proc_macro2::TokenStream) -> Result<Compiled, spec::Diagnostics> {
    Ok(compiled(
        spec::lower(&spec::parse_tokens(tokens)?)?,
        Vec::new(),
    ))
}

fn compiled(mut model: SymbolicModel, files: Vec<PathBuf>) -> Compiled {
    let functions = model_functions(&mut model);
    Compiled {
        model,
        functions,
        files,
    }
}
