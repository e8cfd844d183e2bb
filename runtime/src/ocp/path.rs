//! The path-constraint rows of the multiple-shooting NLP at one state.
//!
//! At a shooting node the rows are the model's smooth constraint pieces
//! `c(s)/β ≤ 0` (β = the constraint's bound, for scaling); the node's θ, θ̇
//! and u are variables, and their bounds are variable bounds (rows too with
//! soft rows, `MultipleShooting::soften`). After an inner RK4 step the state
//! `x_j(s_k, v_k, T)` is no variable, so its bounds are rows too: for each
//! finite side of a bound `[lo, hi]` of a component xᵢ,
//!
//! ```text
//! (xᵢ − hi)/w ≤ 0,   (lo − xᵢ)/w ≤ 0,   w = hi − lo (1 for a one-sided bound),
//! ```
//!
//! so that a row value is a fraction of the allowed range, as `c/β` is of the
//! strength. An infinite side has no row. These rows are linear in the state:
//! gradient `±eᵢ/w`, Hessian zero.

use super::problem::OcpSpec;
use crate::Model;
use crate::rk4::n_params;

/// One bound row: `slope · (x[state] − bound) ≤ 0`.
#[derive(Clone, Copy, Debug)]
struct BoundRow {
    state: usize,
    bound: f64,
    slope: f64,
}

/// The rows at a node or after an inner step, their values and derivatives.
pub(super) struct PathRows {
    /// 1/β for each constraint piece.
    piece_scale: Vec<f64>,
    /// The state bounds imposed as rows.
    bound_rows: Vec<BoundRow>,
    /// Buffers of the model's constraint functions.
    c: Vec<f64>,
    cjac: Vec<f64>,
    chess: Vec<f64>,
    w0: Vec<f64>,
}

/// 1/β for each of the model's constraint pieces, β the bound of its
/// measure (1 where that is zero or not finite): a scaled row value is a
/// fraction of the strength.
pub fn piece_scales<M: Model>(model: &M) -> Vec<f64> {
    let mut bounds = vec![0.0; model.measure_names().len()];
    model.measure_bounds(&vec![0.0; model.ns()], &vec![0.0; model.nw()], &mut bounds);
    model
        .piece_measures()
        .iter()
        .map(|&k| {
            let beta = bounds[k].abs();
            if beta > 0.0 && beta.is_finite() {
                1.0 / beta
            } else {
                1.0
            }
        })
        .collect()
}

impl PathRows {
    /// The rows of `spec` for model `M`.
    pub(super) fn new<M: Model>(model: &M, spec: &OcpSpec) -> Self {
        let piece_scale = piece_scales(model);
        let mut bound_rows = Vec::new();
        for (state, (lo, hi)) in spec.state_bounds().into_iter().enumerate() {
            let width = hi - lo;
            let scale = if width.is_finite() && width > 0.0 {
                1.0 / width
            } else {
                1.0
            };
            if hi.is_finite() {
                bound_rows.push(BoundRow {
                    state,
                    bound: hi,
                    slope: scale,
                });
            }
            if lo.is_finite() {
                bound_rows.push(BoundRow {
                    state,
                    bound: lo,
                    slope: -scale,
                });
            }
        }
        let nc = model.piece_names().len();
        PathRows {
            piece_scale,
            bound_rows,
            c: vec![0.0; nc],
            cjac: vec![0.0; nc * model.ns()],
            chess: vec![0.0; nc * (model.ns() + model.nw()).pow(2)],
            w0: vec![0.0; model.nw()],
        }
    }

    /// Rows at a node with hard rows: the constraint pieces.
    pub(super) fn at_node(&self) -> usize {
        self.piece_scale.len()
    }

    /// Rows with the bounds (after an inner step, or at a soft node): the
    /// constraint pieces, then the bounds.
    pub(super) fn at_step(&self) -> usize {
        self.piece_scale.len() + self.bound_rows.len()
    }

    /// The row values at state `x`, the pieces only (`step` false) or with
    /// the bounds, into `out` (`at_node()` or `at_step()` entries), with
    /// the sample's backoffs `(pieces, states)` if given (see
    /// [`Backoffs`](super::Backoffs)).
    pub(super) fn values<M: Model>(
        &mut self,
        model: &M,
        x: &[f64],
        step: bool,
        backoff: Option<(&[f64], &[f64])>,
        out: &mut [f64],
    ) {
        model.constraints(x, &self.w0, &mut self.c);
        let nc = self.piece_scale.len();
        for i in 0..nc {
            let b = backoff.map_or(0.0, |(pieces, _)| pieces[i]);
            out[i] = (self.c[i] + b) * self.piece_scale[i];
        }
        if step {
            for (o, r) in out[nc..].iter_mut().zip(&self.bound_rows) {
                let b = backoff.map_or(0.0, |(_, states)| states[r.state]);
                *o = r.slope * (x[r.state] - r.bound) + r.slope.abs() * b;
            }
        }
    }

    /// The rows' Jacobian at `x`, written row by row into `out`: at a node
    /// (`sens` = `None`) `∂row/∂s` (NS columns); after an inner step
    /// `∂row/∂x · S` for the step's sensitivity `S = ∂x/∂p` (NS × np,
    /// row-major, p = (s_k, v_k, T)). The bound rows follow the pieces if
    /// `bounds` (as [`Self::values`]' `step`).
    pub(super) fn jacobian<M: Model>(
        &mut self,
        model: &M,
        x: &[f64],
        sens: Option<&[f64]>,
        bounds: bool,
        out: &mut [f64],
    ) {
        let ns = model.ns();
        let width = if sens.is_some() { n_params(model) } else { ns };
        model.constraint_jac(x, &self.w0, &mut self.cjac);
        for (i, scale) in self.piece_scale.iter().enumerate() {
            let dc = &self.cjac[i * ns..(i + 1) * ns];
            let row = &mut out[i * width..(i + 1) * width];
            match sens {
                None => row.copy_from_slice(dc),
                Some(s) => {
                    for (col, o) in row.iter_mut().enumerate() {
                        *o = (0..ns).map(|l| dc[l] * s[l * width + col]).sum();
                    }
                }
            }
            row.iter_mut().for_each(|o| *o *= scale);
        }
        if bounds {
            let nc = self.piece_scale.len();
            for (r, b) in self.bound_rows.iter().enumerate() {
                let row = &mut out[(nc + r) * width..(nc + r + 1) * width];
                match sens {
                    None => {
                        row.fill(0.0);
                        row[b.state] = b.slope;
                    }
                    Some(s) => {
                        for (o, dx) in row.iter_mut().zip(&s[b.state * width..]) {
                            *o = b.slope * dx;
                        }
                    }
                }
            }
        }
    }

    /// `(Σᵣ μᵣ ∇rowᵣ, Σᵣ μᵣ ∇²rowᵣ)` at `x` (NS and NS × NS, row-major) for
    /// the multipliers `mu` of the rows at a node or after an inner step.
    pub(super) fn weighted<M: Model>(
        &mut self,
        model: &M,
        x: &[f64],
        step: bool,
        mu: &[f64],
    ) -> (Vec<f64>, Vec<f64>) {
        let (ns, nz) = (model.ns(), model.ns() + model.nw());
        model.constraint_hessians(x, &self.w0, &mut self.chess);
        model.constraint_jac(x, &self.w0, &mut self.cjac);
        let (mut g, mut h) = (vec![0.0; ns], vec![0.0; ns * ns]);
        for (i, scale) in self.piece_scale.iter().enumerate() {
            let w = mu[i] * scale;
            for a in 0..ns {
                g[a] += w * self.cjac[i * ns + a];
                for b in 0..ns {
                    h[a * ns + b] += w * self.chess[i * nz * nz + a * nz + b];
                }
            }
        }
        if step {
            let nc = self.piece_scale.len();
            for (r, b) in self.bound_rows.iter().enumerate() {
                g[b.state] += mu[nc + r] * b.slope;
            }
        }
        (g, h)
    }
}
