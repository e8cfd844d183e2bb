vitrum_macros::include_model!("tests/ui/specs/frame_not_orthonormal.vitrum");

fn main() {}
