vitrum_macros::include_model!("tests/ui/specs/inertia_not_positive_definite.vitrum");

fn main() {}
