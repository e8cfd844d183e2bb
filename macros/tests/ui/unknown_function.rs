vitrum_macros::include_model!("tests/ui/specs/unknown_function.vitrum");

fn main() {}
