vitrum_macros::include_model!("tests/ui/specs/state_without_equation.vitrum");

fn main() {}
