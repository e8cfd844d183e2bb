vitrum_macros::include_model!("tests/ui/specs/several_errors.vitrum");

fn main() {}
