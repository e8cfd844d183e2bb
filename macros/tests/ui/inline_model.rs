// An inline spec: the errors carry real compiler spans, so rustc points into
// this file itself.
vitrum_macros::model! {
    model Arm {
        coordinates q[2];
        inputs u[2];
        parameter g = 9.81, m1 = 1.0, m2 = 0.5, l1 = 0.4;
        gravity = -g * ez;
        body link1 { mass: m1, position: l1 / 2.0 * (rot_x(q[0]) * ey) }
        body tip { mass: m2, position: l2 * (rot_x(q[0] + q[1]) * [0.0, 1.0]) }
        let m1 = 2.0;
    }
}

fn main() {}
