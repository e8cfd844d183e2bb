//! `vitrum expand FILE`: the generated Rust of a spec.

use std::path::Path;

/// Prints the generated code, or the spec's errors (file:line:col, line, caret).
/// The code is for reading, so it does not name the spec files for Cargo.
pub fn run(path: &Path) -> Result<(), String> {
    let c = vitrum_codegen::compile_file(path, &path.display().to_string())
        .map_err(|e| e.to_string())?;
    print!(
        "{}",
        vitrum_codegen::emit::emit_model(&c.model, &c.functions, &[])
    );
    Ok(())
}
