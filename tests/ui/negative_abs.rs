vitrum::include_model!("ui/specs/negative_abs.vitrum");

fn main() {}
