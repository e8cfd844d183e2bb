vitrum_macros::include_model!("tests/ui/specs/position_not_3_vector.vitrum");

fn main() {}
