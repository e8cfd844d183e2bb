vitrum_macros::include_model!("tests/ui/specs/position_depends_on_input.vitrum");

fn main() {}
