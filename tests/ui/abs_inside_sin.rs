vitrum::include_model!("ui/specs/abs_inside_sin.vitrum");

fn main() {}
