vitrum::include_model!("ui/specs/duplicate_constraint.vitrum");

fn main() {}
