vitrum::include_model!("ui/specs/duplicate_name.vitrum");

fn main() {}
