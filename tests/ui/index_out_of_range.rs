vitrum::include_model!("ui/specs/index_out_of_range.vitrum");

fn main() {}
