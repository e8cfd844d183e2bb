//! A pose held at rest: the boundary state most transfers start and end in.

use crate::Model;

/// The torques that hold the pose θ at rest, `u = −h(θ, θ̇ = 0)` (w = 0):
/// with them `Γ θ̈ = h + u = 0`.
///
/// # Panics
///
/// If `theta` has not `model.nq()` entries.
pub fn holding_torques<M: Model>(model: &M, theta: &[f64]) -> Vec<f64> {
    let mut s = vec![0.0; model.ns()];
    s[..model.nq()].copy_from_slice(theta);
    let mut h = vec![0.0; model.nq()];
    model.bias(&s, &vec![0.0; model.nw()], &mut h);
    h.iter().map(|h| -h).collect()
}

/// The state s = (θ, 0, u) at rest in the pose θ, u the
/// [`holding_torques`].
///
/// # Panics
///
/// If `theta` has not `model.nq()` entries.
pub fn at_rest<M: Model>(model: &M, theta: &[f64]) -> Vec<f64> {
    let mut s = theta.to_vec();
    s.extend(vec![0.0; model.nq()]);
    s.extend(holding_torques(model, theta));
    s
}
