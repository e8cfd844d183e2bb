vitrum::include_model!("ui/specs/parameter_without_value.vitrum");

fn main() {}
