vitrum_macros::include_model!("tests/ui/specs/unknown_name.vitrum");

fn main() {}
