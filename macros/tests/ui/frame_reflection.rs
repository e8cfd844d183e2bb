vitrum_macros::include_model!("tests/ui/specs/frame_reflection.vitrum");

fn main() {}
