vitrum_macros::include_model!("tests/ui/specs/negative_abs.vitrum");

fn main() {}
