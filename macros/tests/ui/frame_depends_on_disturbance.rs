vitrum_macros::include_model!("tests/ui/specs/frame_depends_on_disturbance.vitrum");

fn main() {}
