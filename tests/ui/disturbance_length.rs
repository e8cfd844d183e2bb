vitrum::include_model!("ui/specs/disturbance_length.vitrum");

fn main() {}
