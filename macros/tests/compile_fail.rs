//! Compile-fail tests: every `tests/ui/*.rs` must fail to build with the error in
//! its `.stderr` (regenerate with `TRYBUILD=overwrite`). The file-based cases
//! read `tests/ui/specs/*.vitrum`; `include_model!` finds them relative to this
//! crate although trybuild compiles them in a generated crate elsewhere (see
//! `spec_path` in `vitrum-macros`).

#[test]
fn bad_specs() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
}
