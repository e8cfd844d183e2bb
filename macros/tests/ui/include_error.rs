vitrum_macros::include_model!("tests/ui/specs/include_error.vitrum");

fn main() {}
