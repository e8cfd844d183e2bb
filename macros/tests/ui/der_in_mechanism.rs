vitrum_macros::include_model!("tests/ui/specs/der_in_mechanism.vitrum");

fn main() {}
