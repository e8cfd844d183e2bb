vitrum_macros::include_model!("tests/ui/specs/parameter_without_value.vitrum");

fn main() {}
