vitrum::include_model!("ui/specs/unknown_body_field.vitrum");

fn main() {}
