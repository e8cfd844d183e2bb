vitrum::include_model!("ui/specs/inertia_not_positive_definite.vitrum");

fn main() {}
