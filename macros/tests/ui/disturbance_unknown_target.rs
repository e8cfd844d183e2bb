vitrum_macros::include_model!("tests/ui/specs/disturbance_unknown_target.vitrum");

fn main() {}
