vitrum::include_model!("ui/specs/unknown_field_access.vitrum");

fn main() {}
