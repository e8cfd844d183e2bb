vitrum::include_model!("ui/specs/unknown_function.vitrum");

fn main() {}
