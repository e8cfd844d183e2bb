vitrum_macros::include_model!("tests/ui/specs/matrix_times_wrong_vector.vitrum");

fn main() {}
