//! `vitrum expand FILE`: the generated Rust of a spec.

use std::path::Path;

/// Prints the generated code, or the spec's errors (file:line:col, line, caret).
pub fn run(path: &Path) -> Result<(), String> {
    let compiled = crate::view::compile_file(path)?;
    print!("{}", compiled.rust(None));
    Ok(())
}
