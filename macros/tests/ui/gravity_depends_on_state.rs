vitrum_macros::include_model!("tests/ui/specs/gravity_depends_on_state.vitrum");

fn main() {}
