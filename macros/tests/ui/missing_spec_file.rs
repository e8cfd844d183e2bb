// The spec file does not exist.
vitrum_macros::include_model!("tests/ui/specs/no_such_spec.vitrum");

fn main() {}
