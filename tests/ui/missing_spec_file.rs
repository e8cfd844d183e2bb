// The spec file does not exist.
vitrum::include_model!("ui/specs/no_such_spec.vitrum");

fn main() {}
