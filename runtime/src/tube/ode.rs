//! The tube ODE (10) of Theorem 1 with its first and second derivatives.
//!
//! For a model `ṡ = f(s, w) + G v`, the feedback `µ = v_ref + K(s − q)` and
//! `A = ∂f/∂s(q, 0)`, `B = ∂f/∂w(q, 0)`, the centre and shape of the tube
//! `E(q, Q)` obey
//! ```text
//! q̇ = f(q, 0) + G v_ref
//! Q̇ = (A + GK)Q + Q(A + GK)ᵀ + (λ + κ)Q + (1/λ) B Q_w Bᵀ + (1/κ) Ω
//! ```
//! with Ω the nonlinearity bound (data, from the bounder). Q is stored scaled,
//! `Q = D Q̃ D` with a fixed diagonal `D`, because its entries span many
//! orders of magnitude; so is the gain, `K̃ = K D`, which keeps
//! `K Q Kᵀ = K̃ Q̃ K̃ᵀ` and makes both O(1). In these variables
//! ```text
//! Q̃̇ = M Q̃ + Q̃ Mᵀ + (λ + κ)Q̃ + (1/λ) B̃ Q_w B̃ᵀ + (1/κ) Ω̃,
//! M = D⁻¹AD + D⁻¹G K̃,  B̃ = D⁻¹B,  Ω̃ = D⁻¹ΩD⁻¹.
//! ```
//! The state is `x = (q, Q̃)` (Q̃ packed, [`super::packed`]) and the
//! parameters of an interval are `p = (v_ref, K̃ (row-major), λ, κ)`.
//!
//! Derivatives are exact. The first derivatives of `A(q)`, `B(q)` are the
//! generated Hessians of f. The Hessian of a weighted rate `ψ = k̄ᵀF` needs
//! `Σⱼ Cᵢⱼ ∂³fᵢ/∂sⱼ∂sₐ∂s_b`, since `ψ` contains `2 tr(W M Q̃)` (W: the
//! symmetric weight of Q̃): it is the derivative of `∇²fᵢ` along the
//! direction `Cᵢ`, which [`Dual`] evaluation of the same generated Hessians
//! gives exactly, one evaluation per nonlinear row.

use super::packed::{packed_len, packed_pairs, unpack};
use crate::rk4::IntervalOde;
use crate::{Dual, Model};

/// Layout of the tube state and interval parameters for a model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TubeLayout {
    /// State dimension n of the model.
    pub ns: usize,
    /// Number of controls m (rate-controlled inputs).
    pub nv: usize,
    /// Disturbance dimension.
    pub nw: usize,
}

impl TubeLayout {
    /// The layout of `model`.
    pub fn of<M: Model>(model: &M) -> Self {
        TubeLayout {
            ns: model.ns(),
            nv: model.nq(),
            nw: model.nw(),
        }
    }
    /// Tube state size `n + n(n+1)/2`.
    pub fn nx(&self) -> usize {
        self.ns + packed_len(self.ns)
    }
    /// Piece parameter size `m + m·n + 2`.
    pub fn np(&self) -> usize {
        self.nv + self.nv * self.ns + 2
    }
    /// Index of the gain entry `K̃[c][j]` in p.
    pub fn gain(&self, c: usize, j: usize) -> usize {
        self.nv + c * self.ns + j
    }
    /// Index of λ in p.
    pub fn lambda(&self) -> usize {
        self.nv + self.nv * self.ns
    }
    /// Index of κ in p.
    pub fn kappa(&self) -> usize {
        self.lambda() + 1
    }
    /// First row of the u block in s (where G acts).
    fn u0(&self) -> usize {
        self.ns - self.nv
    }
}

/// The tube ODE of a model for a disturbance set `E(0, Q_w)` and scaling D,
/// with scratch space for its evaluations.
pub struct TubeOde<'m, M: Model> {
    model: &'m M,
    layout: TubeLayout,
    qw: Vec<f64>,
    d: Vec<f64>,
    /// Ω̃ of each integrator step of the current interval (one for all if one).
    omegas: Vec<Vec<f64>>,
    /// Ω̃ of the current integrator step.
    omega: Vec<f64>,
    at: Point,
}

/// What every derivative needs at one (x, p), computed once by `prepare`
/// (the Hessians by `prepare_hessians`).
#[derive(Default)]
struct Point {
    x: Vec<f64>,
    p: Vec<f64>,
    f: Vec<f64>,
    /// A, B (unscaled), ∇²_z fᵢ for the nonlinear rows (the Hessians only
    /// once a derivative asks for them: [`TubeOde::prepare_hessians`]).
    a: Vec<f64>,
    b: Vec<f64>,
    hess: Vec<f64>,
    hess_ready: bool,
    /// Q̃ (full), M, B̃, B̃ Q_w B̃ᵀ.
    q: Vec<f64>,
    m: Vec<f64>,
    bs: Vec<f64>,
    bqb: Vec<f64>,
}

impl<'m, M: Model> TubeOde<'m, M> {
    /// The tube ODE for `Q_w` (NW × NW, row-major) and the scales `d` (NS,
    /// positive) of `Q = D Q̃ D`, `K̃ = K D`; Ω = 0 until [`Self::set_omega`].
    pub fn new(model: &'m M, qw: &[f64], d: &[f64]) -> Self {
        let layout = TubeLayout::of(model);
        assert_eq!(qw.len(), layout.nw * layout.nw, "Q_w is NW × NW");
        assert_eq!(d.len(), layout.ns, "one scale per state");
        TubeOde {
            model,
            layout,
            qw: qw.to_vec(),
            d: d.to_vec(),
            omegas: Vec::new(),
            omega: vec![0.0; layout.ns * layout.ns],
            at: Point::default(),
        }
    }

    /// The layout of x and p.
    pub fn layout(&self) -> TubeLayout {
        self.layout
    }

    /// The scales d of `Q = D Q̃ D`.
    pub fn scales(&self) -> &[f64] {
        &self.d
    }

    /// Sets the nonlinearity bound Ω (NS × NS, unscaled) of every step.
    pub fn set_omega(&mut self, omega: &[f64]) {
        self.set_omega_steps(std::slice::from_ref(&omega.to_vec()));
    }

    /// Sets one Ω (NS × NS, unscaled) per integrator step of the intervals to
    /// come ([`IntervalOde::begin_step`] selects it).
    pub fn set_omega_steps(&mut self, omegas: &[Vec<f64>]) {
        let n = self.layout.ns;
        self.omegas = omegas
            .iter()
            .map(|omega| {
                assert_eq!(omega.len(), n * n, "Ω is NS × NS");
                (0..n * n)
                    .map(|k| omega[k] / (self.d[k / n] * self.d[k % n]))
                    .collect()
            })
            .collect();
        self.omega.copy_from_slice(&self.omegas[0]);
        self.at.x.clear();
    }

    /// Evaluates A, B and the derived matrices at (x, p), unless they are
    /// those of the last call.
    fn prepare(&mut self, x: &[f64], p: &[f64]) {
        if self.at.x == x && self.at.p == p {
            return;
        }
        let TubeLayout { ns: n, nv, nw } = self.layout;
        let at = &mut self.at;
        at.x.clear();
        at.x.extend_from_slice(x);
        at.p.clear();
        at.p.extend_from_slice(p);
        let q = &x[..n];
        let w0 = vec![0.0; nw];
        for (buf, len) in [
            (&mut at.f, n),
            (&mut at.a, n * n),
            (&mut at.b, n * nw),
            (&mut at.q, n * n),
            (&mut at.m, n * n),
            (&mut at.bs, n * nw),
            (&mut at.bqb, n * n),
        ] {
            buf.resize(len, 0.0);
        }
        self.model.dynamics(q, &w0, &mut at.f);
        self.model.jac_s(q, &w0, &mut at.a);
        self.model.jac_w(q, &w0, &mut at.b);
        at.hess_ready = false;
        unpack(n, &x[n..], &mut at.q);
        let d = &self.d;
        let u0 = self.layout.u0();
        for i in 0..n {
            for j in 0..n {
                at.m[i * n + j] = at.a[i * n + j] * d[j] / d[i];
            }
            for j in 0..nw {
                at.bs[i * nw + j] = at.b[i * nw + j] / d[i];
            }
        }
        for c in 0..nv {
            let i = u0 + c;
            for j in 0..n {
                at.m[i * n + j] += p[self.layout.gain(c, j)] / d[i];
            }
        }
        let bq = matmul(&at.bs, &self.qw, n, nw, nw);
        for i in 0..n {
            for j in 0..n {
                at.bqb[i * n + j] = (0..nw).map(|k| bq[i * nw + k] * at.bs[j * nw + k]).sum();
            }
        }
    }

    /// [`Self::prepare`] and the Hessians `∇²_z fᵢ`, which the rate does
    /// not need and cost more than the rest.
    fn prepare_hessians(&mut self, x: &[f64], p: &[f64]) {
        self.prepare(x, p);
        let at = &mut self.at;
        if !at.hess_ready {
            let (n, nw) = (self.layout.ns, self.layout.nw);
            at.hess
                .resize(self.model.hessian_rows().len() * (n + nw) * (n + nw), 0.0);
            self.model.hessians(&x[..n], &vec![0.0; nw], &mut at.hess);
            at.hess_ready = true;
        }
    }

    /// The weights of ψ = k̄ᵀF: W (the symmetric weight of Q̃, from the
    /// packed k̄ with halved off-diagonal entries), `P = W Q̃`, and per
    /// nonlinear row i the direction `zᵢ = (Cᵢ, cᵢᴮ)` in z = (s, w) with
    /// `Cᵢⱼ = 2 Pᵢⱼ dⱼ/dᵢ`, `cᵢⱼᴮ = (2/λ)(W B̃ Q_w)ᵢⱼ / dᵢ`, so that
    /// `∂ψ/∂q = Aᵀk̄_q + Σᵢ (∇²fᵢ zᵢ)_s`.
    fn weights(&self, kbar: &[f64], lam: f64) -> Weights {
        let l = self.layout;
        let (n, nw) = (l.ns, l.nw);
        let at = &self.at;
        let mut w = vec![0.0; n * n];
        unpack(n, &kbar[n..], &mut w);
        for i in 0..n {
            for j in 0..n {
                if i != j {
                    w[i * n + j] *= 0.5;
                }
            }
        }
        let p = matmul(&w, &at.q, n, n, n);
        let wb = matmul(&w, &at.bs, n, n, nw);
        let wbq = matmul(&wb, &self.qw, n, nw, nw);
        let z = self
            .model
            .hessian_rows()
            .iter()
            .map(|&i| {
                let mut z: Vec<f64> = (0..n)
                    .map(|j| 2.0 * p[i * n + j] * self.d[j] / self.d[i])
                    .collect();
                z.extend((0..nw).map(|j| 2.0 / lam * wbq[i * nw + j] / self.d[i]));
                z
            })
            .collect();
        Weights { w, p, z }
    }
}

impl<M: Model> IntervalOde for TubeOde<'_, M> {
    fn nx(&self) -> usize {
        self.layout.nx()
    }

    fn np(&self) -> usize {
        self.layout.np()
    }

    fn begin_step(&mut self, step: usize) {
        let k = step.min(self.omegas.len().saturating_sub(1));
        if let Some(o) = self.omegas.get(k) {
            self.omega.copy_from_slice(o);
        }
    }

    /// `F(x, p)`: the rates of q and of Q̃ (packed).
    fn rate(&mut self, x: &[f64], p: &[f64], out: &mut [f64]) {
        self.prepare(x, p);
        let l = self.layout;
        let n = l.ns;
        let at = &self.at;
        out[..n].copy_from_slice(&at.f);
        for c in 0..l.nv {
            out[l.u0() + c] += p[c];
        }
        let (lam, kap) = (p[l.lambda()], p[l.kappa()]);
        for (k, (i, j)) in packed_pairs(n).enumerate() {
            let mq: f64 = (0..n)
                .map(|r| at.m[i * n + r] * at.q[r * n + j] + at.q[i * n + r] * at.m[j * n + r])
                .sum();
            out[n + k] = mq
                + (lam + kap) * at.q[i * n + j]
                + at.bqb[i * n + j] / lam
                + self.omega[i * n + j] / kap;
        }
    }

    /// `∂F/∂x · S + ∂F/∂p · E` for `nc` columns: `s` (nx × nc, row-major)
    /// holds the state directions and column `nx + r` also moves `p_r` (the
    /// sensitivity convention of an interval, columns `(x₀, p, T)`); `out` is
    /// nx × nc.
    fn tangents(&mut self, x: &[f64], p: &[f64], s: &[f64], nc: usize, out: &mut [f64]) {
        self.prepare_hessians(x, p);
        let l = self.layout;
        let (n, nw, nx, np) = (l.ns, l.nw, l.nx(), l.np());
        let nz = n + nw;
        let (u0, lam, kap) = (l.u0(), p[l.lambda()], p[l.kappa()]);
        let at = &self.at;
        let d = &self.d;
        let (mut dq, mut dqm) = (vec![0.0; n], vec![0.0; n * n]);
        let (mut dm, mut dbs) = (vec![0.0; n * n], vec![0.0; n * nw]);
        let (mut x_mat, mut y_mat) = (vec![0.0; n * n], vec![0.0; n * n]);
        let mut packed = vec![0.0; packed_len(n)];
        for c in 0..nc {
            for r in 0..n {
                dq[r] = s[r * nc + c];
            }
            for r in 0..packed_len(n) {
                packed[r] = s[(n + r) * nc + c];
            }
            unpack(n, &packed, &mut dqm);
            let dp = (nx..nx + np).contains(&c).then(|| c - nx);
            // dM = D⁻¹ dA D + D⁻¹ G dK̃ and dB̃ = D⁻¹ dB, dA, dB from ∇²f·dq.
            dm.fill(0.0);
            dbs.fill(0.0);
            for (b, &i) in self.model.hessian_rows().iter().enumerate() {
                let h = &at.hess[b * nz * nz..(b + 1) * nz * nz];
                for j in 0..nz {
                    let v: f64 = (0..n).map(|k| h[j * nz + k] * dq[k]).sum();
                    if j < n {
                        dm[i * n + j] = v * d[j] / d[i];
                    } else {
                        dbs[i * nw + j - n] = v / d[i];
                    }
                }
            }
            let (mut dlam, mut dkap) = (0.0, 0.0);
            let mut dv = None;
            match dp {
                Some(r) if r < l.nv => dv = Some(r),
                Some(r) if r == l.lambda() => dlam = 1.0,
                Some(r) if r == l.kappa() => dkap = 1.0,
                Some(r) => {
                    let (cc, j) = ((r - l.nv) / n, (r - l.nv) % n);
                    dm[(u0 + cc) * n + j] += 1.0 / d[u0 + cc];
                }
                None => {}
            }
            // dq̇ = A dq + G dv.
            for i in 0..n {
                out[i * nc + c] = (0..n).map(|k| at.a[i * n + k] * dq[k]).sum();
            }
            if let Some(r) = dv {
                out[(u0 + r) * nc + c] += 1.0;
            }
            // X = dM Q̃ + M dQ̃, Y = dB̃ Q_w B̃ᵀ; dQ̃̇ = X + Xᵀ + (1/λ)(Y + Yᵀ) + ….
            for i in 0..n {
                for j in 0..n {
                    x_mat[i * n + j] = (0..n)
                        .map(|k| dm[i * n + k] * at.q[k * n + j] + at.m[i * n + k] * dqm[k * n + j])
                        .sum();
                    y_mat[i * n + j] = (0..nw)
                        .map(|a| {
                            let qb: f64 = (0..nw)
                                .map(|b| self.qw[a * nw + b] * at.bs[j * nw + b])
                                .sum();
                            dbs[i * nw + a] * qb
                        })
                        .sum();
                }
            }
            for (k, (i, j)) in packed_pairs(n).enumerate() {
                out[(n + k) * nc + c] = x_mat[i * n + j]
                    + x_mat[j * n + i]
                    + (y_mat[i * n + j] + y_mat[j * n + i]) / lam
                    + (dlam + dkap) * at.q[i * n + j]
                    + (lam + kap) * dqm[i * n + j]
                    - dlam / (lam * lam) * at.bqb[i * n + j]
                    - dkap / (kap * kap) * self.omega[i * n + j];
            }
        }
    }

    /// `(∂F/∂x)ᵀ k̄` into `gx` (nx) and `(∂F/∂p)ᵀ k̄` into `gp` (np).
    fn adjoint(&mut self, x: &[f64], p: &[f64], kbar: &[f64], gx: &mut [f64], gp: &mut [f64]) {
        self.prepare_hessians(x, p);
        let l = self.layout;
        let (n, nw) = (l.ns, l.nw);
        let nz = n + nw;
        let (u0, lam, kap) = (l.u0(), p[l.lambda()], p[l.kappa()]);
        let wt = self.weights(kbar, lam);
        let at = &self.at;
        for j in 0..n {
            gx[j] = (0..n).map(|i| at.a[i * n + j] * kbar[i]).sum();
        }
        for (b, z) in wt.z.iter().enumerate() {
            let h = &at.hess[b * nz * nz..(b + 1) * nz * nz];
            for j in 0..n {
                gx[j] += (0..nz).map(|k| h[j * nz + k] * z[k]).sum::<f64>();
            }
        }
        // ∂ψ/∂Q̃ = the packed gradient of tr(X Q̃'), X = 2WM + (λ+κ)W.
        let wm = matmul(&wt.w, &at.m, n, n, n);
        for (k, (i, j)) in packed_pairs(n).enumerate() {
            let x_ij = |a: usize, b: usize| 2.0 * wm[a * n + b] + (lam + kap) * wt.w[a * n + b];
            gx[n + k] = if i == j {
                x_ij(i, i)
            } else {
                x_ij(i, j) + x_ij(j, i)
            };
        }
        for c in 0..l.nv {
            gp[c] = kbar[u0 + c];
            for j in 0..n {
                gp[l.gain(c, j)] = 2.0 * wt.p[(u0 + c) * n + j] / self.d[u0 + c];
            }
        }
        let tr_wq = trace_product(&wt.w, &at.q, n);
        gp[l.lambda()] = tr_wq - trace_product(&wt.w, &at.bqb, n) / (lam * lam);
        gp[l.kappa()] = tr_wq - trace_product(&wt.w, &self.omega, n) / (kap * kap);
    }

    /// `∇²_{(x,p)} (k̄ᵀF)` ((nx + np)², row-major) into `out`.
    fn weighted_hessian(&mut self, x: &[f64], p: &[f64], kbar: &[f64], out: &mut [f64]) {
        self.prepare_hessians(x, p);
        let l = self.layout;
        let (n, nw, nx) = (l.ns, l.nw, l.nx());
        let nt = nx + l.np();
        let nz = n + nw;
        let (u0, lam, kap) = (l.u0(), p[l.lambda()], p[l.kappa()]);
        let wt = self.weights(kbar, lam);
        let at = &self.at;
        out.fill(0.0);
        let mut set = |r: usize, c: usize, v: f64| {
            out[r * nt + c] += v;
            if r != c {
                out[c * nt + r] += v;
            }
        };
        // qq: Σ k̄ᵣ∇²fᵣ + Σᵢ D_{zᵢ}∇²fᵢ (third order, by Dual) + the B·B term.
        let rows = self.model.hessian_rows();
        let mut dual_h = vec![Dual::default(); rows.len() * nz * nz];
        let mut third = vec![0.0; n * n];
        for (b, z) in wt.z.iter().enumerate() {
            let s: Vec<Dual> = (0..n).map(|j| Dual::new(x[j], z[j])).collect();
            let w: Vec<Dual> = (0..nw).map(|j| Dual::new(0.0, z[n + j])).collect();
            self.model.hessians(&s, &w, &mut dual_h);
            for a in 0..n {
                for c in 0..n {
                    third[a * n + c] += dual_h[b * nz * nz + a * nz + c].eps;
                }
            }
        }
        // ∂B/∂q_a (n × nw) for each a, scaled: X_a = D⁻¹ ∂_a B.
        let dbs: Vec<Vec<f64>> = (0..n)
            .map(|a| {
                let mut xa = vec![0.0; n * nw];
                for (b, &i) in rows.iter().enumerate() {
                    for j in 0..nw {
                        xa[i * nw + j] = at.hess[b * nz * nz + (n + j) * nz + a] / self.d[i];
                    }
                }
                xa
            })
            .collect();
        let wx: Vec<Vec<f64>> = dbs.iter().map(|xa| matmul(&wt.w, xa, n, n, nw)).collect();
        for a in 0..n {
            for c in a..n {
                let mut v = third[a * n + c];
                for (bi, &i) in rows.iter().enumerate() {
                    v += kbar[i] * at.hess[bi * nz * nz + a * nz + c];
                }
                // (2/λ) tr(W X_a Q_w X_cᵀ).
                let mut bb = 0.0;
                for i in 0..n {
                    for j in 0..nw {
                        for k in 0..nw {
                            bb += wx[a][i * nw + j] * self.qw[j * nw + k] * dbs[c][i * nw + k];
                        }
                    }
                }
                set(a, c, v + 2.0 / lam * bb);
            }
        }
        for a in 0..n {
            // qQ̃: the packed gradient of tr(Z Q̃'), Z = 2 W N_a, N_a = D⁻¹ ∂_aA D.
            let mut na = vec![0.0; n * n];
            for (b, &i) in rows.iter().enumerate() {
                for j in 0..n {
                    na[i * n + j] = at.hess[b * nz * nz + j * nz + a] * self.d[j] / self.d[i];
                }
            }
            let z = matmul(&wt.w, &na, n, n, n);
            for (k, (i, j)) in packed_pairs(n).enumerate() {
                let v = if i == j {
                    2.0 * z[i * n + i]
                } else {
                    2.0 * (z[i * n + j] + z[j * n + i])
                };
                set(a, n + k, v);
            }
            // qλ: −(1/λ) Σ cᴮᵢⱼ ∂_a Bᵢⱼ.
            let v: f64 = (0..rows.len())
                .map(|b| {
                    (0..nw)
                        .map(|j| wt.z[b][n + j] * at.hess[b * nz * nz + (n + j) * nz + a])
                        .sum::<f64>()
                })
                .sum();
            set(a, nx + l.lambda(), -v / lam);
        }
        for (k, (i, j)) in packed_pairs(n).enumerate() {
            // Q̃K̃: ∂²(2 tr(W D⁻¹G K̃ Q̃)) / ∂Q̃_{ij} ∂K̃_{c,col}.
            for c in 0..l.nv {
                let (r, dr) = (u0 + c, self.d[u0 + c]);
                for col in 0..n {
                    let mut v = 0.0;
                    if j == col {
                        v += 2.0 * wt.w[i * n + r] / dr;
                    }
                    if i != j && i == col {
                        v += 2.0 * wt.w[j * n + r] / dr;
                    }
                    if v != 0.0 {
                        set(n + k, nx + l.gain(c, col), v);
                    }
                }
            }
            // Q̃λ, Q̃κ: ∂/∂Q̃ of (λ+κ) tr(W Q̃) is the packed k̄.
            set(n + k, nx + l.lambda(), kbar[n + k]);
            set(n + k, nx + l.kappa(), kbar[n + k]);
        }
        let (il, ik) = (nx + l.lambda(), nx + l.kappa());
        set(il, il, 2.0 / lam.powi(3) * trace_product(&wt.w, &at.bqb, n));
        set(
            ik,
            ik,
            2.0 / kap.powi(3) * trace_product(&wt.w, &self.omega, n),
        );
    }
}

/// The weights of a weighted rate (see `TubeOde::weights`).
struct Weights {
    w: Vec<f64>,
    p: Vec<f64>,
    z: Vec<Vec<f64>>,
}

/// `X Y` for X (r × k) and Y (k × c), row-major.
fn matmul(x: &[f64], y: &[f64], r: usize, k: usize, c: usize) -> Vec<f64> {
    let mut out = vec![0.0; r * c];
    for i in 0..r {
        for a in 0..k {
            let xa = x[i * k + a];
            if xa != 0.0 {
                for j in 0..c {
                    out[i * c + j] += xa * y[a * c + j];
                }
            }
        }
    }
    out
}

/// `tr(X Y)` for symmetric X, Y (n × n).
fn trace_product(x: &[f64], y: &[f64], n: usize) -> f64 {
    x[..n * n].iter().zip(&y[..n * n]).map(|(a, b)| a * b).sum()
}
