vitrum_macros::include_model!("tests/ui/specs/unknown_body_field.vitrum");

fn main() {}
