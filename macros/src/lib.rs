//! Proc-macro entry points of Vitrum. All logic lives in `vitrum-codegen`;
//! use these through the `vitrum` crate, which re-exports them.

use proc_macro::TokenStream;
use std::path::PathBuf;

/// Compiles a model spec file into a model type implementing `vitrum::Model`.
///
/// `include_model!("models/arm.vitrum")` resolves the path against the
/// calling crate's directory (`CARGO_MANIFEST_DIR`), or against
/// `VITRUM_SPEC_DIR` when that is set; a compile-fail harness that builds the
/// calling file in a generated crate elsewhere (trybuild) falls back to the
/// calling file's own package. Errors name `file:line:col` and show the line.
#[proc_macro]
pub fn include_model(input: TokenStream) -> TokenStream {
    let lit = syn::parse_macro_input!(input as syn::LitStr);
    let path = spec_path(&lit.value());
    // Lex the files with proc-macro2's own lexer so that spans are positions
    // in them (the compiler's lexer would put every token at this call).
    proc_macro2::fallback::force();
    let result = vitrum_codegen::compile_file(&path, &lit.value());
    let code = result.map(|c| c.rust()).map_err(|errors| {
        // One compiler error per spec error, all on the path literal.
        let mut each = errors
            .each()
            .map(|e| syn::Error::new(lit.span(), e.trim_end()));
        let mut all = each.next().expect("a failed compilation has a diagnostic");
        all.extend(each);
        all
    });
    proc_macro2::fallback::unforce();
    match code {
        Ok(code) => code.parse().expect("generated code is valid Rust"),
        Err(err) => err.to_compile_error().into(),
    }
}

/// Where `include_model!(rel)` reads: `rel` under `VITRUM_SPEC_DIR` if that is
/// set, else under `CARGO_MANIFEST_DIR`. If no file is there and the macro is
/// called from a source file of another package — as when trybuild compiles a
/// crate's `ui/*.rs` inside a generated crate elsewhere (trybuild issue 202) —
/// `rel` under that package's directory (the nearest ancestor of the calling
/// file holding a `Cargo.toml`) is used instead. Setting `VITRUM_SPEC_DIR` for
/// trybuild would also redirect every dependency that calls the macro.
fn spec_path(rel: &str) -> PathBuf {
    let var = |k| std::env::var_os(k).map(PathBuf::from);
    let base = var("VITRUM_SPEC_DIR")
        .or_else(|| var("CARGO_MANIFEST_DIR"))
        .unwrap_or_default();
    let primary = base.join(rel);
    if primary.exists() {
        return primary;
    }
    let caller = proc_macro::Span::call_site()
        .local_file()
        .and_then(|f| std::path::absolute(f).ok());
    let package = caller.as_deref().and_then(|f| {
        f.ancestors()
            .skip(1)
            .find(|d| d.join("Cargo.toml").is_file())
    });
    package.map_or(primary, |dir| dir.join(rel))
}

/// Compiles an inline model spec: `vitrum::model! { model Arm { … } }`.
#[proc_macro]
pub fn model(input: TokenStream) -> TokenStream {
    match vitrum_codegen::compile_tokens(input.into()) {
        Ok(c) => c.rust().parse().expect("generated code is valid Rust"),
        Err(d) => d.into_syn_error().to_compile_error().into(),
    }
}
