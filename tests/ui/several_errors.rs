vitrum::include_model!("ui/specs/several_errors.vitrum");

fn main() {}
