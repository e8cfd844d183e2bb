vitrum::include_model!("ui/specs/unknown_name.vitrum");

fn main() {}
