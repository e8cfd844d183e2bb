vitrum::include_model!("ui/specs/inputs_count.vitrum");

fn main() {}
