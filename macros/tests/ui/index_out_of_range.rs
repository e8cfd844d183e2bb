vitrum_macros::include_model!("tests/ui/specs/index_out_of_range.vitrum");

fn main() {}
