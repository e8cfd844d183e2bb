vitrum_macros::include_model!("tests/ui/specs/duplicate_name.vitrum");

fn main() {}
