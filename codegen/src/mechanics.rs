//! Rigid-body mechanics: velocities, energies, Euler–Lagrange, `θ̈ = Γ⁻¹(h + u)`.
//!
//! With coordinates θ ∈ Rⁿ, each body has a centre of gravity `R(θ)`, a frame
//! `S(θ)` (rotation to world), mass m and body-frame inertia J about its centre:
//!
//! ```text
//! Ek = ½ Σ (m ‖Ṙ‖² + ωᵀ J ω),   ω̂ = SᵀṠ,   Ep = −Σ m R·g⃗,   L = Ek − Ep
//! Γ = ∇²_{θ̇θ̇} L,   h = ∇_θ L − (∂(∇_θ̇ L)/∂θ) θ̇,   Γ θ̈ = h + u
//! ```

use crate::diff;
use crate::graph::{Graph, Id};
use crate::symbols::{Sym, vars};
use crate::value::{self, Matrix, unit};

/// A rigid body as the mechanics see it.
#[derive(Clone, Debug)]
pub struct RigidBody {
    /// Mass m.
    pub mass: Id,
    /// Inertia J about the centre of gravity, in the body frame (3×3).
    pub inertia: Matrix,
    /// Centre of gravity R(θ) in world coordinates.
    pub position: Vec<Id>,
    /// Frame S(θ), body to world.
    pub frame: Matrix,
}

/// `d/dt e` along the motion: `Σⱼ ∂e/∂θⱼ θ̇ⱼ + Σⱼ ∂e/∂θ̇ⱼ θ̈ⱼ` (θ̈ as the
/// `Acceleration` placeholders). `e` must not depend on inputs.
pub fn time_derivative(g: &mut Graph, e: &[Id], n: usize) -> Vec<Id> {
    let mut out = vec![g.constant(0.0); e.len()];
    for j in 0..n as u32 {
        let pairs = [
            (Sym::Coord(j), Sym::Velocity(j)),
            (Sym::Velocity(j), Sym::Acceleration(j)),
        ];
        for (wrt, rate) in pairs {
            let rate = g.var(rate.var());
            for (o, d) in out.iter_mut().zip(diff::derivative(g, e, wrt.var())) {
                let t = g.prod(d, rate);
                *o = g.sum(*o, t);
            }
        }
    }
    out
}

/// Body-frame angular velocity ω of the frame S, from `ω̂ = SᵀṠ`.
///
/// For a product of elementary rotations `S = R₁(φ₁)⋯Rₖ(φₖ)` this is, exactly,
/// `ω = Σᵢ φ̇ᵢ (Rᵢ₊₁⋯Rₖ)ᵀ aᵢ` (aᵢ the axis of Rᵢ), which keeps the expressions
/// small; any other frame uses `SᵀṠ` entrywise, with its skew part taken.
pub fn angular_velocity(g: &mut Graph, frame: &Matrix, n: usize) -> Vec<Id> {
    match &frame.rotation {
        Some(factors) => {
            let mut omega = vec![g.constant(0.0); 3];
            for (i, &(axis, angle)) in factors.iter().enumerate() {
                let rate = time_derivative(g, &[angle], n)[0];
                let mut dir = unit(g, axis);
                // (Rᵢ₊₁⋯Rₖ)ᵀ aᵢ = Rₖᵀ ⋯ Rᵢ₊₁ᵀ aᵢ: apply the inner transposes first.
                for &(ax, an) in &factors[i + 1..] {
                    let r = value::rotation(g, ax, an);
                    let rt = value::transpose(g, &r);
                    dir = value::matvec(g, &rt, &dir);
                }
                let term = value::scale(g, rate, &dir);
                omega = value::combine(g, &omega, &term, false);
            }
            omega
        }
        None => angular_velocity_generic(g, frame, n),
    }
}

/// `ω = vee(½(W − Wᵀ))` with `W = SᵀṠ`: valid for any rotation-valued S.
pub fn angular_velocity_generic(g: &mut Graph, frame: &Matrix, n: usize) -> Vec<Id> {
    let sdot = Matrix::new(3, 3, time_derivative(g, &frame.data, n));
    let st = value::transpose(g, &Matrix::new(3, 3, frame.data.clone()));
    let w = value::matmul(g, &st, &sdot);
    let half = g.constant(0.5);
    let mut skew = |i: usize, j: usize| {
        let d = g.difference(w.at(i, j), w.at(j, i));
        g.prod(half, d)
    };
    vec![skew(2, 1), skew(0, 2), skew(1, 0)]
}

/// Kinetic and potential energy of the bodies under gravity `gravity` (a
/// world-frame acceleration vector).
pub fn energies(g: &mut Graph, bodies: &[RigidBody], gravity: &[Id], n: usize) -> (Id, Id) {
    let mut kinetic = Vec::new();
    let mut potential = Vec::new();
    for b in bodies {
        let v = time_derivative(g, &b.position, n);
        let v2 = value::dot(g, &v, &v);
        let translational = g.prod(b.mass, v2);
        let omega = angular_velocity(g, &b.frame, n);
        let j_omega = value::matvec(g, &b.inertia, &omega);
        let rotational = value::dot(g, &omega, &j_omega);
        kinetic.push(g.sum(translational, rotational));
        let height = value::dot(g, &b.position, gravity);
        let e = g.prod(b.mass, height);
        potential.push(g.neg(e));
    }
    let twice = g.sum_all(kinetic);
    let half = g.constant(0.5);
    (g.prod(half, twice), g.sum_all(potential))
}

/// The mass matrix Γ (n×n, row-major) and bias h of `L = ek − ep`.
pub fn euler_lagrange(g: &mut Graph, ek: Id, ep: Id, n: usize) -> (Vec<Id>, Vec<Id>) {
    let lagrangian = g.difference(ek, ep);
    let q = vars(Sym::Coord, n);
    let qd = vars(Sym::Velocity, n);
    let momentum = diff::gradient(g, lagrangian, &qd);
    let gamma = diff::jacobian(g, &momentum, &qd);
    let dl_dq = diff::gradient(g, lagrangian, &q);
    // (∂p/∂θ)ᵢⱼ = ∂pᵢ/∂θⱼ: rows are the gradients of the momenta.
    let dp_dq = diff::jacobian(g, &momentum, &q);
    let h = (0..n)
        .map(|i| {
            let terms: Vec<Id> = (0..n)
                .map(|j| {
                    let qdj = g.var(Sym::Velocity(j as u32).var());
                    g.prod(dp_dq[i * n + j], qdj)
                })
                .collect();
            let coriolis = g.sum_all(terms);
            g.difference(dl_dq[i], coriolis)
        })
        .collect();
    (gamma, h)
}

/// `x = A⁻¹ b` for symmetric positive definite A (n×n row-major), by a
/// symbolic LDLᵀ factorisation: `Dⱼ = Aⱼⱼ − Σₖ Lⱼₖ² Dₖ`,
/// `Lᵢⱼ = (Aᵢⱼ − Σₖ Lᵢₖ Lⱼₖ Dₖ) / Dⱼ`, then `L y = b`, `z = y/D`, `Lᵀ x = z`.
pub fn solve_spd(g: &mut Graph, a: &[Id], b: &[Id]) -> Vec<Id> {
    let n = b.len();
    let mut l = vec![g.constant(0.0); n * n];
    let mut d = vec![g.constant(0.0); n];
    for j in 0..n {
        let terms: Vec<Id> = (0..j)
            .map(|k| {
                let l2 = g.powi(l[j * n + k], 2);
                g.prod(l2, d[k])
            })
            .collect();
        let s = g.sum_all(terms);
        d[j] = g.difference(a[j * n + j], s);
        for i in j + 1..n {
            let terms: Vec<Id> = (0..j)
                .map(|k| {
                    let p = g.prod(l[i * n + k], l[j * n + k]);
                    g.prod(p, d[k])
                })
                .collect();
            let s = g.sum_all(terms);
            let num = g.difference(a[i * n + j], s);
            l[i * n + j] = g.quot(num, d[j]);
        }
    }
    let mut y = b.to_vec();
    for i in 0..n {
        for k in 0..i {
            let t = g.prod(l[i * n + k], y[k]);
            y[i] = g.difference(y[i], t);
        }
    }
    let mut x: Vec<Id> = (0..n).map(|i| g.quot(y[i], d[i])).collect();
    for i in (0..n).rev() {
        for k in i + 1..n {
            let t = g.prod(l[k * n + i], x[k]);
            x[i] = g.difference(x[i], t);
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tape::Tape;

    /// S = Rz(θ₀) Rx(θ₁) Ry(θ₂) evaluated at a few states: the closed form
    /// for rotation products equals `vee(SᵀṠ)` computed entrywise, and for
    /// Rz·Rx it is the paper's ω₂ = (θ̇₁, θ̇₀ sin θ₁, θ̇₀ cos θ₁).
    #[test]
    fn rotation_product_angular_velocity_equals_generic() {
        let mut g = Graph::new();
        let q: Vec<Id> = (0..3).map(|i| g.var(Sym::Coord(i).var())).collect();
        let rz = value::rotation(&mut g, value::Axis::Z, q[0]);
        let rx = value::rotation(&mut g, value::Axis::X, q[1]);
        let ry = value::rotation(&mut g, value::Axis::Y, q[2]);
        let s12 = value::matmul(&mut g, &rz, &rx);
        let s123 = value::matmul(&mut g, &s12, &ry);
        let mut outputs = angular_velocity(&mut g, &s123, 3);
        outputs.extend(angular_velocity_generic(&mut g, &s123, 3));
        outputs.extend(angular_velocity(&mut g, &s12, 3));
        let mut inputs = vars(Sym::Coord, 3);
        inputs.extend(vars(Sym::Velocity, 3));
        let tape = Tape::new(&g, &outputs, &inputs);
        for x in [
            [0.3, -1.1, 2.0, 0.7, -0.4, 1.9],
            [-2.0, 0.5, -0.3, -1.5, 2.5, 0.1],
        ] {
            let w = tape.eval_f64(&x);
            for k in 0..3 {
                assert!(
                    (w[k] - w[3 + k]).abs() < 1e-14,
                    "ω3 closed form {:?} vs generic {:?}",
                    &w[..3],
                    &w[3..6]
                );
            }
            let paper = [x[4], x[3] * x[1].sin(), x[3] * x[1].cos()];
            for k in 0..3 {
                assert!(
                    (w[6 + k] - paper[k]).abs() < 1e-14,
                    "ω2 = {:?}, paper {paper:?}",
                    &w[6..9]
                );
            }
        }
    }

    #[test]
    fn ldlt_solve_solves() {
        let mut g = Graph::new();
        let a: Vec<Id> = [4.0, 1.0, 0.5, 1.0, 3.0, -0.2, 0.5, -0.2, 2.0]
            .iter()
            .map(|&v| g.constant(v))
            .collect();
        let b: Vec<Id> = (0..3).map(|i| g.var(i)).collect();
        let x = solve_spd(&mut g, &a, &b);
        let tape = Tape::new(&g, &x, &[0, 1, 2]);
        let rhs = [1.0, -2.0, 0.25];
        let sol = tape.eval_f64(&rhs);
        let m = [[4.0, 1.0, 0.5], [1.0, 3.0, -0.2], [0.5, -0.2, 2.0]];
        for i in 0..3 {
            let r: f64 = (0..3).map(|j| m[i][j] * sol[j]).sum();
            assert!((r - rhs[i]).abs() < 1e-14, "A x = {r}, b = {}", rhs[i]);
        }
    }
}
