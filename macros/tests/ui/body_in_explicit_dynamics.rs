vitrum_macros::include_model!("tests/ui/specs/body_in_explicit_dynamics.vitrum");

fn main() {}
