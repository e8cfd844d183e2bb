vitrum_macros::include_model!("tests/ui/specs/unknown_field_access.vitrum");

fn main() {}
