//! Proc-macro entry points of Vitrum. All logic lives in `vitrum-codegen`;
//! use these through the `vitrum` crate, which re-exports them.

use proc_macro::TokenStream;
use std::path::PathBuf;

/// Compiles a model spec file into a model type implementing `vitrum::Model`.
///
/// `include_model!("models/arm.vitrum")` resolves the path against the
/// calling crate's directory (`CARGO_MANIFEST_DIR`), or against
/// `VITRUM_SPEC_DIR` when that is set (compile-fail test harnesses build in a
/// generated crate elsewhere). Errors name `file:line:col` and show the line.
#[proc_macro]
pub fn include_model(input: TokenStream) -> TokenStream {
    let lit = syn::parse_macro_input!(input as syn::LitStr);
    let base = std::env::var_os("VITRUM_SPEC_DIR")
        .or_else(|| std::env::var_os("CARGO_MANIFEST_DIR"))
        .map(PathBuf::from)
        .unwrap_or_default();
    let path = base.join(lit.value());
    let shown = lit.value();
    let source = match std::fs::read_to_string(&path) {
        Ok(s) => s,
        Err(e) => {
            let msg = format!("cannot read the spec file `{}`: {e}", path.display());
            return syn::Error::new(lit.span(), msg).to_compile_error().into();
        }
    };
    // Lex the file with proc-macro2's own lexer so that spans are positions
    // in the file (the compiler's lexer would put every token at this call).
    proc_macro2::fallback::force();
    let result = vitrum_codegen::compile_str(&source);
    let rendered = result.as_ref().map_err(|d| d.render(&source, &shown));
    let code = rendered.map(|c| c.rust(path.to_str()));
    proc_macro2::fallback::unforce();
    match code {
        Ok(code) => code.parse().expect("generated code is valid Rust"),
        Err(message) => syn::Error::new(lit.span(), message).to_compile_error().into(),
    }
}

/// Compiles an inline model spec: `vitrum::model! { model Arm { … } }`.
#[proc_macro]
pub fn model(input: TokenStream) -> TokenStream {
    match vitrum_codegen::compile_tokens(input.into()) {
        Ok(c) => c.rust(None).parse().expect("generated code is valid Rust"),
        Err(d) => d.into_syn_error().to_compile_error().into(),
    }
}
