vitrum_macros::include_model!("tests/ui/specs/syntax_error.vitrum");

fn main() {}
