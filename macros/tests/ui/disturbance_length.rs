vitrum_macros::include_model!("tests/ui/specs/disturbance_length.vitrum");

fn main() {}
