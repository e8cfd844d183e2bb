vitrum_macros::include_model!("tests/ui/specs/duplicate_constraint.vitrum");

fn main() {}
