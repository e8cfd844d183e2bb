vitrum::include_model!("ui/specs/syntax_error.vitrum");

fn main() {}
