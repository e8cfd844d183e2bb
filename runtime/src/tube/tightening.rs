//! The robust OCP's path constraints at a tube point, tightened by the tube.
//!
//! At a tube point `x = (q, Q̃)` under an interval's parameters
//! `p = (v_ref, K̃, λ, κ)` (layout of [`super::ode`], `Q = D Q̃ D`,
//! `K̃ = K D`), every state in
//! `E(q, Q)` and every input of the feedback law satisfy
//! - the input bounds (11): `lo ≤ v_ref,i ± σᵢ ≤ hi`, `σᵢ = √(K̃ᵢ Q̃ K̃ᵢᵀ)`
//!   (the support of `E(0, KQKᵀ)` along `eᵢ`);
//! - the state bounds: `lo ≤ qⱼ ± dⱼ √Q̃ⱼⱼ ≤ hi`;
//! - each smooth constraint piece (12), (13):
//!   `c(q) + √(∇c(q)ᵀ Q ∇c(q)) + Ω_c ≤ 0`, the linear part's support plus
//!   the bound Ω_c of the linearisation remainder (data, from the bounder).
//!
//! State and piece rows also add their rise between the samples (data,
//! [`super::between`]), so that a row held at the samples holds between them.
//!
//! Each row is scaled to O(1) (by the half-width of a bound, by the
//! constraint's own bound for a piece). Values, gradients and Hessians over
//! `(x, p)` are exact; the Hessian of `√(∇cᵀQ∇c)` needs third derivatives of
//! c along one direction, which [`Dual`] evaluation of the generated
//! constraint Hessians gives.

use std::ops::Range;

use super::ode::TubeLayout;
use super::packed::{packed_index, packed_len};
use crate::{Dual, Model};

/// The floor under each square root's argument. Those arguments (`K̃ᵢQ̃K̃ᵢᵀ`,
/// `Q̃ⱼⱼ`, `g̃ᵀQ̃g̃`) are positive on a positive definite tube; a trial point
/// of the solver can leave that set, and the floor keeps the rows'
/// derivatives finite there so that its line search can step back.
const ROOT_FLOOR: f64 = 1e-14;

/// What one tightened row constrains.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TubeRow {
    /// `v_ref,i + σᵢ ≤ hi`.
    InputUpper(usize),
    /// `lo ≤ v_ref,i − σᵢ`.
    InputLower(usize),
    /// `qⱼ + dⱼ√Q̃ⱼⱼ + rise ≤ hi`.
    StateUpper(usize),
    /// `lo ≤ qⱼ − dⱼ√Q̃ⱼⱼ − rise`.
    StateLower(usize),
    /// Constraint piece c: `c(q) + √(∇cᵀQ∇c) + Ω_c + rise ≤ 0`.
    Piece(usize),
}

/// The tightened rows of a model's robust OCP.
pub struct Tightening<'m, M: Model> {
    model: &'m M,
    layout: TubeLayout,
    d: Vec<f64>,
    rows: Vec<TubeRow>,
    input: Vec<(f64, f64)>,
    state: Vec<(f64, f64)>,
    piece_scale: Vec<f64>,
    /// The data rows add at the current sample.
    margins: RowMargins,
}

/// What the state and piece rows add at one sample, in their units: per
/// piece Ω_c and its rise, per state its rise.
#[derive(Clone, Debug, PartialEq)]
pub struct RowMargins {
    /// Per constraint piece.
    pub pieces: Vec<f64>,
    /// Per state.
    pub states: Vec<f64>,
}

impl RowMargins {
    /// No margins for `model`.
    pub fn zero<M: Model>(model: &M) -> Self {
        RowMargins {
            pieces: vec![0.0; model.piece_names().len()],
            states: vec![0.0; model.ns()],
        }
    }
}

impl<'m, M: Model> Tightening<'m, M> {
    /// The rows for input bounds `input` (NQ), state bounds `state` (NS;
    /// infinite ends give no row), the pieces' scales 1/β (one per piece)
    /// and the scales `d` of the tube.
    pub fn new(
        model: &'m M,
        d: &[f64],
        input: &[(f64, f64)],
        state: &[(f64, f64)],
        piece_scale: &[f64],
    ) -> Self {
        let layout = TubeLayout::of(model);
        let mut rows = Vec::new();
        for (i, (lo, hi)) in input.iter().enumerate() {
            if hi.is_finite() {
                rows.push(TubeRow::InputUpper(i));
            }
            if lo.is_finite() {
                rows.push(TubeRow::InputLower(i));
            }
        }
        for (j, (lo, hi)) in state.iter().enumerate() {
            if hi.is_finite() {
                rows.push(TubeRow::StateUpper(j));
            }
            if lo.is_finite() {
                rows.push(TubeRow::StateLower(j));
            }
        }
        rows.extend((0..model.piece_names().len()).map(TubeRow::Piece));
        Tightening {
            model,
            layout,
            d: d.to_vec(),
            rows,
            input: input.to_vec(),
            state: state.to_vec(),
            piece_scale: piece_scale.to_vec(),
            margins: RowMargins::zero(model),
        }
    }

    /// The rows, in output order: input rows first.
    pub fn rows(&self) -> &[TubeRow] {
        &self.rows
    }

    /// The range of the input rows (which depend on p) in [`Self::rows`].
    pub fn input_rows(&self) -> Range<usize> {
        let n = self
            .rows
            .iter()
            .take_while(|r| matches!(r, TubeRow::InputUpper(_) | TubeRow::InputLower(_)))
            .count();
        0..n
    }

    /// The range of the rows that depend on the state only.
    pub fn state_rows(&self) -> Range<usize> {
        self.input_rows().end..self.rows.len()
    }

    /// Sets the margins used from now on.
    pub fn set_margins(&mut self, margins: &RowMargins) {
        self.margins.clone_from(margins);
    }

    /// Values of the rows `range` at (x, p) into `out`; with `grad`, also
    /// each row's gradient over (x, p) (rows × (nx + np), row-major).
    pub fn evaluate(
        &self,
        range: Range<usize>,
        x: &[f64],
        p: &[f64],
        out: &mut [f64],
        mut grad: Option<&mut [f64]>,
    ) {
        let l = self.layout;
        let (n, nx) = (l.ns, l.nx());
        let nt = nx + l.np();
        let has_pieces = self.rows[range.clone()]
            .iter()
            .any(|r| matches!(r, TubeRow::Piece(_)));
        let pieces = if has_pieces {
            self.pieces(x, grad.is_some())
        } else {
            Vec::new()
        };
        if let Some(g) = grad.as_deref_mut() {
            g.fill(0.0);
        }
        for (r, row) in self.rows[range].iter().enumerate() {
            let g = grad.as_deref_mut().map(|g| &mut g[r * nt..(r + 1) * nt]);
            out[r] = match *row {
                TubeRow::InputUpper(i) | TubeRow::InputLower(i) => {
                    let upper = matches!(row, TubeRow::InputUpper(_));
                    let (lo, hi) = self.input[i];
                    let w = half_width(lo, hi);
                    let (sigma, dsigma) = self.input_spread(x, p, i);
                    let sign = if upper { 1.0 } else { -1.0 };
                    if let Some(g) = g {
                        g[nx + i] = sign / w;
                        for (k, v) in dsigma {
                            g[k] += v / w;
                        }
                    }
                    if upper {
                        (p[i] + sigma - hi) / w
                    } else {
                        (lo - p[i] + sigma) / w
                    }
                }
                TubeRow::StateUpper(j) | TubeRow::StateLower(j) => {
                    let upper = matches!(row, TubeRow::StateUpper(_));
                    let (lo, hi) = self.state[j];
                    let w = half_width(lo, hi);
                    let jj = n + packed_index(n, j, j);
                    let root = x[jj].max(ROOT_FLOOR).sqrt();
                    let sign = if upper { 1.0 } else { -1.0 };
                    if let Some(g) = g {
                        g[j] = sign / w;
                        g[jj] = self.d[j] / (2.0 * root) / w;
                    }
                    let spread = self.d[j] * root + self.margins.states[j];
                    if upper {
                        (x[j] + spread - hi) / w
                    } else {
                        (lo - x[j] + spread) / w
                    }
                }
                TubeRow::Piece(c) => {
                    let pc = &pieces[c];
                    let b = self.piece_scale[c];
                    if let Some(g) = g {
                        for (k, v) in pc.grad.iter().enumerate() {
                            g[k] = v * b;
                        }
                    }
                    (pc.value + self.margins.pieces[c]) * b
                }
            };
        }
    }

    /// `Σᵣ μᵣ ∇²gᵣ` over the rows `range` at (x, p) ((nx + np)², row-major)
    /// into `out`; rows with `μᵣ = 0` are skipped.
    pub fn weighted_hessian(
        &self,
        range: Range<usize>,
        x: &[f64],
        p: &[f64],
        mu: &[f64],
        out: &mut [f64],
    ) {
        let l = self.layout;
        let (n, nx) = (l.ns, l.nx());
        let nt = nx + l.np();
        out.fill(0.0);
        let mut piece_weights = vec![0.0; self.model.piece_names().len()];
        for (r, row) in self.rows[range].iter().enumerate() {
            if mu[r] == 0.0 {
                continue;
            }
            match *row {
                TubeRow::InputUpper(i) | TubeRow::InputLower(i) => {
                    let (lo, hi) = self.input[i];
                    let w = mu[r] / half_width(lo, hi);
                    self.add_input_spread_hessian(x, p, i, w, out);
                }
                TubeRow::StateUpper(j) | TubeRow::StateLower(j) => {
                    let (lo, hi) = self.state[j];
                    let jj = n + packed_index(n, j, j);
                    let root = x[jj].max(ROOT_FLOOR).sqrt();
                    out[jj * nt + jj] -=
                        mu[r] / half_width(lo, hi) * self.d[j] / (4.0 * root.powi(3));
                }
                TubeRow::Piece(c) => piece_weights[c] += mu[r] * self.piece_scale[c],
            }
        }
        self.add_piece_hessians(x, &piece_weights, out);
    }

    /// σᵢ = √(K̃ᵢQ̃K̃ᵢᵀ) and its nonzero partial derivatives (index in (x, p), value).
    fn input_spread(&self, x: &[f64], p: &[f64], i: usize) -> (f64, Vec<(usize, f64)>) {
        let l = self.layout;
        let (n, nx) = (l.ns, l.nx());
        let k: Vec<f64> = (0..n).map(|j| p[l.gain(i, j)]).collect();
        let qk = packed_times(n, &x[n..], &k);
        let s: f64 = k.iter().zip(&qk).map(|(a, b)| a * b).sum();
        let sigma = s.max(ROOT_FLOOR).sqrt();
        let mut d = Vec::with_capacity(packed_len(n) + n);
        for a in 0..n {
            for b in a..n {
                let m = if a == b { 1.0 } else { 2.0 };
                d.push((n + packed_index(n, a, b), m * k[a] * k[b] / (2.0 * sigma)));
            }
            d.push((nx + l.gain(i, a), qk[a] / sigma));
        }
        (sigma, d)
    }

    /// Adds `w ∇²σᵢ`: `∇²σ = ∇²s/(2σ) − ∇s∇sᵀ/(4σ³)` with `s = K̃ᵢQ̃K̃ᵢᵀ`.
    fn add_input_spread_hessian(&self, x: &[f64], p: &[f64], i: usize, w: f64, out: &mut [f64]) {
        let l = self.layout;
        let (n, nx) = (l.ns, l.nx());
        let nt = nx + l.np();
        let (sigma, ds) = self.input_spread(x, p, i);
        // ∇s = 2σ ∇σ.
        for &(a, va) in &ds {
            for &(b, vb) in &ds {
                out[a * nt + b] -=
                    w * (2.0 * sigma * va) * (2.0 * sigma * vb) / (4.0 * sigma.powi(3));
            }
        }
        let k: Vec<f64> = (0..n).map(|j| p[l.gain(i, j)]).collect();
        let c = w / (2.0 * sigma);
        for a in 0..n {
            for b in 0..n {
                // ∂²s/∂K̃ᵢₐ∂K̃ᵢ_b = 2Q̃ₐ_b.
                let qab = x[n + packed_index(n, a, b)];
                out[(nx + l.gain(i, a)) * nt + nx + l.gain(i, b)] += c * 2.0 * qab;
            }
            for b in a..n {
                // ∂²s/∂Q̃ₐ_b∂K̃ᵢₑ = m (δₑₐ k_b + δₑ_b kₐ).
                let m = if a == b { 1.0 } else { 2.0 };
                let qi = n + packed_index(n, a, b);
                for (e, v) in [(a, k[b]), (b, k[a])] {
                    let ki = nx + l.gain(i, e);
                    let add = c * m * v;
                    out[qi * nt + ki] += add;
                    out[ki * nt + qi] += add;
                }
            }
        }
    }

    /// Per piece: `c(q) + r(q, Q̃)` with `r = √(g̃ᵀQ̃g̃)`, `g̃ = D∇c(q)`, and
    /// (if asked) its gradient over (x, p).
    fn pieces(&self, x: &[f64], with_grad: bool) -> Vec<PieceValue> {
        let l = self.layout;
        let (n, nw, nx) = (l.ns, l.nw, l.nx());
        let nz = n + nw;
        let nc = self.model.piece_names().len();
        let q = &x[..n];
        let w0 = vec![0.0; nw];
        let mut c = vec![0.0; nc];
        let mut jac = vec![0.0; nc * n];
        self.model.constraints(q, &w0, &mut c);
        self.model.constraint_jac(q, &w0, &mut jac);
        let mut hess = vec![0.0; nc * nz * nz];
        if with_grad {
            self.model.constraint_hessians(q, &w0, &mut hess);
        }
        (0..nc)
            .map(|k| {
                let gt: Vec<f64> = (0..n).map(|a| self.d[a] * jac[k * n + a]).collect();
                let qg = packed_times(n, &x[n..], &gt);
                let r = gt
                    .iter()
                    .zip(&qg)
                    .map(|(a, b)| a * b)
                    .sum::<f64>()
                    .max(ROOT_FLOOR)
                    .sqrt();
                let mut grad = Vec::new();
                if with_grad {
                    grad = vec![0.0; nx + l.np()];
                    let h = &hess[k * nz * nz..];
                    // ∂r/∂q = ∇²c D Q̃ g̃ / r; ∂r/∂Q̃ₐ_b = m g̃ₐg̃_b / (2r).
                    for e in 0..n {
                        let dq: f64 = (0..n).map(|a| h[e * nz + a] * self.d[a] * qg[a]).sum();
                        grad[e] = jac[k * n + e] + dq / r;
                    }
                    for a in 0..n {
                        for b in a..n {
                            let m = if a == b { 1.0 } else { 2.0 };
                            grad[n + packed_index(n, a, b)] = m * gt[a] * gt[b] / (2.0 * r);
                        }
                    }
                }
                PieceValue {
                    value: c[k] + r,
                    grad,
                }
            })
            .collect()
    }

    /// Adds `Σ_c w_c ∇²(c + r)` over (x, p), r = √s, s = g̃ᵀQ̃g̃:
    /// `∇²r = ∇²s/(2r) − ∇s∇sᵀ/(4r³)` with
    /// `∂²s/∂q∂q = 2 ∇²c D Q̃ D ∇²c + 2 D_u ∇²c` (u = D Q̃ g̃: the third
    /// derivative of c along u, by [`Dual`]) and
    /// `∂²s/∂qₑ∂Q̃ₐ_b = m (dₐHₐₑ g̃_b + g̃ₐ d_b H_bₑ)`.
    fn add_piece_hessians(&self, x: &[f64], weights: &[f64], out: &mut [f64]) {
        let l = self.layout;
        let (n, nw, nx) = (l.ns, l.nw, l.nx());
        let nt = nx + l.np();
        let nz = n + nw;
        let nc = self.model.piece_names().len();
        if weights.iter().all(|w| *w == 0.0) {
            return;
        }
        let q = &x[..n];
        let w0 = vec![0.0; nw];
        let mut jac = vec![0.0; nc * n];
        let mut hess = vec![0.0; nc * nz * nz];
        self.model.constraint_jac(q, &w0, &mut jac);
        self.model.constraint_hessians(q, &w0, &mut hess);
        let mut dual_h = vec![Dual::default(); nc * nz * nz];
        for k in 0..nc {
            let wk = weights[k];
            if wk == 0.0 {
                continue;
            }
            let h = |a: usize, b: usize| hess[k * nz * nz + a * nz + b];
            // c's own Hessian.
            for a in 0..n {
                for b in 0..n {
                    out[a * nt + b] += wk * h(a, b);
                }
            }
            let gt: Vec<f64> = (0..n).map(|a| self.d[a] * jac[k * n + a]).collect();
            let qg = packed_times(n, &x[n..], &gt);
            let s: f64 = gt.iter().zip(&qg).map(|(a, b)| a * b).sum();
            let r = s.max(ROOT_FLOOR).sqrt();
            // ∇s over (q, Q̃) and ∇²s.
            let mut ds = vec![0.0; nx];
            let u: Vec<f64> = (0..n).map(|a| self.d[a] * qg[a]).collect();
            for e in 0..n {
                ds[e] = 2.0 * (0..n).map(|a| h(e, a) * u[a]).sum::<f64>();
            }
            for a in 0..n {
                for b in a..n {
                    let m = if a == b { 1.0 } else { 2.0 };
                    ds[n + packed_index(n, a, b)] = m * gt[a] * gt[b];
                }
            }
            let seeded: Vec<Dual> = (0..n).map(|a| Dual::new(q[a], u[a])).collect();
            let wd = vec![Dual::default(); nw];
            self.model.constraint_hessians(&seeded, &wd, &mut dual_h);
            let (c1, c2) = (wk / (2.0 * r), wk / (4.0 * r * r * r));
            for e in 0..n {
                for f in 0..n {
                    // 2 ∇²c D Q̃ D ∇²c: Σₐ_b H_eₐ dₐ Q̃ₐ_b d_b H_b_f.
                    let mut v = 0.0;
                    for a in 0..n {
                        let hd = h(e, a) * self.d[a];
                        if hd != 0.0 {
                            for b in 0..n {
                                v += hd * x[n + packed_index(n, a, b)] * self.d[b] * h(b, f);
                            }
                        }
                    }
                    let third = dual_h[k * nz * nz + e * nz + f].eps;
                    out[e * nt + f] += c1 * (2.0 * v + 2.0 * third);
                }
                for a in 0..n {
                    for b in a..n {
                        let m = if a == b { 1.0 } else { 2.0 };
                        let v = m * (self.d[a] * h(a, e) * gt[b] + gt[a] * self.d[b] * h(b, e));
                        let qi = n + packed_index(n, a, b);
                        out[e * nt + qi] += c1 * v;
                        out[qi * nt + e] += c1 * v;
                    }
                }
            }
            for a in 0..nx {
                for b in 0..nx {
                    out[a * nt + b] -= c2 * ds[a] * ds[b];
                }
            }
        }
    }
}

/// A piece's tightened value (without Ω_c) and gradient over (x, p).
struct PieceValue {
    value: f64,
    grad: Vec<f64>,
}

/// `Q̃ v` for a packed symmetric Q̃.
fn packed_times(n: usize, packed: &[f64], v: &[f64]) -> Vec<f64> {
    (0..n)
        .map(|a| (0..n).map(|b| packed[packed_index(n, a, b)] * v[b]).sum())
        .collect()
}

/// The scale of a bound's row: its half-width, or 1 for a one-sided bound.
fn half_width(lo: f64, hi: f64) -> f64 {
    if lo.is_finite() && hi.is_finite() && hi > lo {
        0.5 * (hi - lo)
    } else {
        1.0
    }
}
