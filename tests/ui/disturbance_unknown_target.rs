vitrum::include_model!("ui/specs/disturbance_unknown_target.vitrum");

fn main() {}
