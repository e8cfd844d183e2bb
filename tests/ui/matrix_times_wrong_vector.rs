vitrum::include_model!("ui/specs/matrix_times_wrong_vector.vitrum");

fn main() {}
