vitrum::include_model!("ui/specs/position_not_3_vector.vitrum");

fn main() {}
