vitrum_macros::include_model!("tests/ui/specs/der_of_undeclared_state.vitrum");

fn main() {}
