vitrum_macros::include_model!("tests/ui/specs/abs_inside_sin.vitrum");

fn main() {}
