vitrum::include_model!("ui/specs/body_without_mass.vitrum");

fn main() {}
