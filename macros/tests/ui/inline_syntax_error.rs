// A syntax error in an inline spec.
vitrum_macros::model! {
    model Arm {
        coordinates q[2];
        inputs u[2];
        parameter g = 9.81, m1 = 1.0;
        body link1 { mass: m1, position: ez, }
        constraint c = q[0] < 1.0;
    }
}

fn main() {}
