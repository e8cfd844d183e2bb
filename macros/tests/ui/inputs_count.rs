vitrum_macros::include_model!("tests/ui/specs/inputs_count.vitrum");

fn main() {}
