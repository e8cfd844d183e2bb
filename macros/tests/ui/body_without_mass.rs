vitrum_macros::include_model!("tests/ui/specs/body_without_mass.vitrum");

fn main() {}
