//! Multiple shooting of the robust time-optimal OCP (14) as an [`Nlp`].
//!
//! Variables `(X₀, P₀, X₁, P₁, …, X_{N−1}, P_{N−1}, X_N, T, U)`: the tube
//! states `X_k = (q_k, Q̃_k)` at the nodes, the interval parameters
//! `P_k = (v_ref, K̃, λ, κ)` (layout of [`super::ode`]), the final time and
//! the upper-triangular U (packed) of the terminal condition
//! `Q(T) ⪯ Q_T`, written without a PSD cone as
//! `D⁻¹Q_T D⁻¹ − Q̃_N = UᵀU`.
//!
//! Equalities: the continuity defects `Φ(X_k, P_k, T) − X_{k+1}` (RK4 on
//! the tube ODE) and the terminal condition. Inequalities
//! ([`super::tightening`]): in interval k every tightened row at the node
//! (step 0) and after each inner step, and the input rows (which depend on
//! P_k) also at the interval's end; the state rows at X_N. `X₀ = (s₀, ε D⁻²)`
//! and `q_N = s_T` are fixed by their bounds.
//!
//! Ω_n (per integrator step), Ω_c and the rows' rises between samples
//! (per sample) are data: set them with [`TubeShooting::set_omega`] from a
//! tube ([`super::propagate`]) and its law.
//! Element k of the Lagrangian is `(X_k, P_k, T)` with interval k's defect and
//! rows; a last element `(X_N, U)` holds the terminal rows.
//!
//! (About 670 lines in one file: most of it is the one [`Nlp`]
//! implementation, whose methods must agree on this variable and row
//! layout.)

use super::between::rise;
use super::ode::{TubeLayout, TubeOde};
use super::packed::{pack, packed_index, packed_len, packed_pairs};
use super::propagate::{IntervalFeedback, Tube};
use super::tightening::{RowMargins, Tightening};
use crate::Model;
use crate::nlp::{Element, Nlp};
use crate::ocp::{Bound, OcpSpec};
use crate::rk4::{Rk4, Rk4Work, Trace};

/// The robust OCP (14) beyond the nominal problem's data.
#[derive(Clone, Debug, PartialEq)]
pub struct RobustSpec {
    /// Boundary states, bounds, intervals, steps and the time bounds.
    pub nominal: OcpSpec,
    /// `Q_w` (NW × NW).
    pub disturbance: Vec<f64>,
    /// `Q_T` (NS × NS), the terminal ellipsoid's shape.
    pub terminal: Vec<f64>,
    /// `Q(0) = ε I`.
    pub epsilon: f64,
    /// Bound on each scaled gain entry `|K̃ᵢⱼ|`.
    pub gain_bound: f64,
    /// Bounds of λ.
    pub lambda: Bound,
    /// Bounds of κ.
    pub kappa: Bound,
    /// Every tightened row is imposed `≤ −margin` (rows are scaled to O(1):
    /// by a bound's half-width, a piece's strength), so that a tube
    /// integrated more finely than (14)'s steps still meets it.
    pub margin: f64,
}

/// The multiple-shooting NLP of a model and a robust OCP.
pub struct TubeShooting<'m, M: Model> {
    model: &'m M,
    spec: RobustSpec,
    layout: TubeLayout,
    d: Vec<f64>,
    ode: TubeOde<'m, M>,
    tight: Tightening<'m, M>,
    rk4: Rk4,
    work: Rk4Work,
    /// Ω_n per interval and step; the rows' margins per interval and sample
    /// (0..=steps), and at the final node.
    omega_n: Vec<Vec<Vec<f64>>>,
    margins: Vec<Vec<RowMargins>>,
    final_margins: RowMargins,
    traces: Vec<Trace>,
    traced_x: Vec<f64>,
    guess: Option<Vec<f64>>,
}

impl<'m, M: Model> TubeShooting<'m, M> {
    /// Transcribes `spec` for `model`; `piece_scale` holds 1/β per
    /// constraint piece. Ω is zero until [`Self::set_omega`].
    pub fn new(model: &'m M, spec: RobustSpec, piece_scale: &[f64]) -> Self {
        let layout = TubeLayout::of(model);
        let n = layout.ns;
        let d: Vec<f64> = (0..n).map(|i| spec.terminal[i * n + i].sqrt()).collect();
        let sp = &spec.nominal;
        let state = sp.state_bounds();
        let tight = Tightening::new(model, &d, &sp.v, &state, piece_scale);
        let steps = sp.steps_per_interval;
        let rk4 = Rk4 {
            steps,
            h: 1.0 / (sp.intervals * steps) as f64,
        };
        let zero_n = vec![vec![vec![0.0; n * n]; steps]; sp.intervals];
        let zero_margins = vec![vec![RowMargins::zero(model); steps + 1]; sp.intervals];
        TubeShooting {
            model,
            ode: TubeOde::new(model, &spec.disturbance, &d),
            tight,
            rk4,
            work: Rk4Work::with_dims(layout.nx(), layout.np()),
            omega_n: zero_n,
            margins: zero_margins,
            final_margins: RowMargins::zero(model),
            traces: vec![Trace::default(); sp.intervals],
            traced_x: Vec::new(),
            guess: None,
            layout,
            d,
            spec,
        }
    }

    /// The problem.
    pub fn spec(&self) -> &RobustSpec {
        &self.spec
    }

    /// The scales d of `Q = D Q̃ D` (√ of Q_T's diagonal).
    pub fn scales(&self) -> &[f64] {
        &self.d
    }

    fn nx(&self) -> usize {
        self.layout.nx()
    }
    fn np(&self) -> usize {
        self.layout.np()
    }
    fn intervals(&self) -> usize {
        self.spec.nominal.intervals
    }
    fn steps(&self) -> usize {
        self.spec.nominal.steps_per_interval
    }
    /// First index of X_k.
    pub fn x(&self, k: usize) -> usize {
        k * (self.nx() + self.np())
    }
    /// First index of P_k.
    pub fn p(&self, k: usize) -> usize {
        self.x(k) + self.nx()
    }
    /// Index of T.
    pub fn t(&self) -> usize {
        self.x(self.intervals()) + self.nx()
    }
    /// First index of U.
    fn u(&self) -> usize {
        self.t() + 1
    }
    /// Rows per sample, and input rows.
    fn row_counts(&self) -> (usize, usize) {
        (self.tight.rows().len(), self.tight.input_rows().len())
    }
    /// Inequality rows of interval k (the same for every interval).
    fn interval_rows(&self) -> usize {
        let (r, r_in) = self.row_counts();
        self.steps() * r + r_in
    }

    /// Sets Ω and the rows' rises from `tube`, the tube of `law` (sampled
    /// after every integrator step of every interval, as
    /// [`super::propagate::propagate`] returns it).
    pub fn set_omega(&mut self, tube: &Tube, law: &[IntervalFeedback]) {
        let (n, steps) = (self.layout.ns, self.steps());
        assert_eq!(
            tube.omega_n.len(),
            self.intervals() * steps,
            "one Ω per step"
        );
        // Every row is imposed at every step, so every row takes its rise.
        let rise = rise(self.model, tube, law);
        let margins = |sample: usize| RowMargins {
            pieces: (tube.omega_c_at(sample).iter().zip(&rise.pieces[sample]))
                .map(|(omega, rise)| omega + rise)
                .collect(),
            states: rise.states[sample].clone(),
        };
        for k in 0..self.intervals() {
            for j in 0..steps {
                self.omega_n[k][j].copy_from_slice(&tube.omega_n[k * steps + j][..n * n]);
            }
            for j in 0..=steps {
                self.margins[k][j] = margins(k * steps + j);
            }
        }
        self.final_margins = margins(self.intervals() * steps);
    }

    /// Starts the solver from `tube` under `law` with final time `time`.
    pub fn warm_start(&mut self, tube: &Tube, law: &[IntervalFeedback], time: f64) {
        let l = self.layout;
        let (n, steps) = (l.ns, self.steps());
        let mut x = vec![0.0; self.n_vars()];
        let mut scaled = vec![0.0; n * n];
        for k in 0..=self.intervals() {
            let sample = k * steps;
            let at = self.x(k);
            x[at..at + n].copy_from_slice(&tube.q[sample]);
            for a in 0..n {
                for b in 0..n {
                    scaled[a * n + b] = tube.shape[sample][a * n + b] / (self.d[a] * self.d[b]);
                }
            }
            pack(n, &scaled, &mut x[at + n..at + l.nx()]);
            if k < self.intervals() {
                let p = self.p(k);
                x[p..p + l.nv].copy_from_slice(&law[k].v_ref);
                for c in 0..l.nv {
                    for j in 0..n {
                        x[p + l.gain(c, j)] = law[k].gain[c * n + j] * self.d[j];
                    }
                }
                let mean =
                    |v: &[f64]| v[k * steps..(k + 1) * steps].iter().sum::<f64>() / steps as f64;
                x[p + l.lambda()] =
                    mean(&tube.lambda).clamp(self.spec.lambda.0, self.spec.lambda.1);
                x[p + l.kappa()] = mean(&tube.kappa).clamp(self.spec.kappa.0, self.spec.kappa.1);
            }
        }
        x[self.t()] = time;
        // U: the Cholesky factor of D⁻¹Q_T D⁻¹ − Q̃_N where it exists, else
        // the square roots of its diagonal (floored).
        let gap = self.terminal_gap(&x[self.x(self.intervals()) + n..]);
        let u = cholesky_upper(&gap, n).unwrap_or_else(|| {
            let mut u = vec![0.0; n * n];
            for i in 0..n {
                u[i * n + i] = gap[i * n + i].max(1e-4).sqrt();
            }
            u
        });
        pack(n, &u, &mut x[self.u()..]);
        self.guess = Some(x);
    }

    /// Starts the solver from `x` (a point of this problem, e.g. the last
    /// solution before Ω changed).
    pub fn set_guess(&mut self, x: &[f64]) {
        assert_eq!(x.len(), self.n_vars(), "a point of this problem");
        self.guess = Some(x.to_vec());
    }

    /// The feedback law at `x` (gains unscaled, `K = K̃ D⁻¹`) and its λ, κ
    /// per interval.
    pub fn law(&self, x: &[f64]) -> (Vec<IntervalFeedback>, Vec<(f64, f64)>) {
        let l = self.layout;
        let n = l.ns;
        (0..self.intervals())
            .map(|k| {
                let p = &x[self.p(k)..self.p(k) + l.np()];
                let gain = (0..l.nv * n)
                    .map(|e| p[l.gain(e / n, e % n)] / self.d[e % n])
                    .collect();
                let interval = IntervalFeedback {
                    v_ref: p[..l.nv].to_vec(),
                    gain,
                };
                (interval, (p[l.lambda()], p[l.kappa()]))
            })
            .unzip()
    }

    /// `D⁻¹Q_T D⁻¹ − Q̃_N` (full) for the packed Q̃_N.
    fn terminal_gap(&self, q_n: &[f64]) -> Vec<f64> {
        let n = self.layout.ns;
        let mut g = vec![0.0; n * n];
        for a in 0..n {
            for b in 0..n {
                g[a * n + b] = self.spec.terminal[a * n + b] / (self.d[a] * self.d[b])
                    - q_n[packed_index(n, a, b)];
            }
        }
        g
    }

    /// Row offset (among the inequalities) of sample j of interval k.
    fn sample_row(&self, k: usize, j: usize) -> usize {
        k * self.interval_rows() + j * self.row_counts().0
    }
}

impl<M: Model> Nlp for TubeShooting<'_, M> {
    fn n_vars(&self) -> usize {
        self.u() + packed_len(self.layout.ns)
    }

    fn n_eq(&self) -> usize {
        self.intervals() * self.nx() + packed_len(self.layout.ns)
    }

    fn n_ineq(&self) -> usize {
        self.intervals() * self.interval_rows() + self.tight.state_rows().len()
    }

    fn bounds(&self, lb: &mut [f64], ub: &mut [f64]) {
        let l = self.layout;
        let n = l.ns;
        let sp = &self.spec.nominal;
        lb.fill(f64::NEG_INFINITY);
        ub.fill(f64::INFINITY);
        let state = sp.state_bounds();
        for k in 0..=self.intervals() {
            let x = self.x(k);
            for i in 0..n {
                (lb[x + i], ub[x + i]) = state[i];
                lb[x + n + packed_index(n, i, i)] = 0.0;
            }
            if k < self.intervals() {
                let p = self.p(k);
                for c in 0..l.nv {
                    (lb[p + c], ub[p + c]) = sp.v[c];
                    for j in 0..n {
                        let g = self.spec.gain_bound;
                        (lb[p + l.gain(c, j)], ub[p + l.gain(c, j)]) = (-g, g);
                    }
                }
                (lb[p + l.lambda()], ub[p + l.lambda()]) = self.spec.lambda;
                (lb[p + l.kappa()], ub[p + l.kappa()]) = self.spec.kappa;
            }
        }
        for (k, fixed) in [(0, &sp.initial), (self.intervals(), &sp.target)] {
            for (i, value) in fixed.iter().enumerate() {
                if let Some(v) = *value {
                    (lb[self.x(k) + i], ub[self.x(k) + i]) = (v, v);
                }
            }
        }
        let x0 = self.x(0);
        for (idx, (a, b)) in packed_pairs(n).enumerate() {
            let v = if a == b {
                self.spec.epsilon / (self.d[a] * self.d[a])
            } else {
                0.0
            };
            (lb[x0 + n + idx], ub[x0 + n + idx]) = (v, v);
        }
        let t = self.t();
        (lb[t], ub[t]) = sp.time;
        for i in 0..n {
            lb[self.u() + packed_index(n, i, i)] = 0.0;
        }
    }

    fn initial_guess(&self, x: &mut [f64]) {
        match &self.guess {
            Some(g) => x.copy_from_slice(g),
            None => x.fill(0.0),
        }
    }

    fn objective(&mut self, x: &[f64], grad: &mut [f64]) -> f64 {
        grad.fill(0.0);
        grad[self.t()] = 1.0;
        x[self.t()]
    }

    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let (nx, np) = (self.nx(), self.np());
        let n = self.layout.ns;
        let t = self.t();
        let mut e = Vec::new();
        let interval_cols = |k: usize| self.x(k)..self.x(k) + nx + np;
        for k in 0..self.intervals() {
            for i in 0..nx {
                let row = k * nx + i;
                e.extend(interval_cols(k).map(|c| (row, c)));
                e.push((row, t));
                e.push((row, self.x(k + 1) + i));
            }
        }
        let first = self.intervals() * nx;
        let xn = self.x(self.intervals());
        for (idx, _) in packed_pairs(n).enumerate() {
            e.push((first + idx, xn + n + idx));
            e.extend((0..packed_len(n)).map(|c| (first + idx, self.u() + c)));
        }
        let n_eq = self.n_eq();
        let (r, r_in) = self.row_counts();
        for k in 0..self.intervals() {
            for j in 0..=self.steps() {
                let rows = if j == self.steps() { r_in } else { r };
                for q in 0..rows {
                    let row = n_eq + self.sample_row(k, j) + q;
                    e.extend(interval_cols(k).map(|c| (row, c)));
                    if j > 0 {
                        e.push((row, t));
                    }
                }
            }
        }
        let first = n_eq + self.intervals() * self.interval_rows();
        for q in 0..self.tight.state_rows().len() {
            e.extend((xn..xn + nx).map(|c| (first + q, c)));
        }
        e
    }

    fn constraints(&mut self, x: &[f64], values: &mut [f64], mut jacobian: Option<&mut [f64]>) {
        let l = self.layout;
        let (n, nx, np) = (l.ns, l.nx(), l.np());
        let (nt, nc) = (nx + np, nx + np + 1);
        let t = x[self.t()];
        let n_eq = self.n_eq();
        let (r, r_in) = self.row_counts();
        let steps = self.steps();
        let mut sens = vec![0.0; nx * nc];
        let mut end = vec![0.0; nx];
        let mut rows = vec![0.0; r];
        let mut grads = vec![0.0; r * nt];
        // Entry cursors in `jacobian_structure` order.
        let defect_entries = nx * (nt + 2);
        let lmi_first = self.intervals() * defect_entries;
        let ineq_first = lmi_first + packed_len(n) * (1 + packed_len(n));
        let interval_entries = r * nt + (steps - 1) * r * nc + r_in * nc;
        let want = jacobian.is_some();
        self.work.record = want;
        for k in 0..self.intervals() {
            let (xk, pk) = (&x[self.x(k)..self.x(k) + nx], &x[self.p(k)..self.p(k) + np]);
            // Node rows (step 0), straight from (X_k, P_k).
            self.tight.set_margins(&self.margins[k][0]);
            let row0 = n_eq + self.sample_row(k, 0);
            self.tight.evaluate(
                0..r,
                xk,
                pk,
                &mut values[row0..row0 + r],
                want.then_some(&mut grads[..]),
            );
            let mut entry = ineq_first + k * interval_entries;
            if let Some(jac) = jacobian.as_deref_mut() {
                jac[entry..entry + r * nt].copy_from_slice(&grads[..r * nt]);
                entry += r * nt;
            }
            self.ode.set_omega_steps(&self.omega_n[k]);
            let first = self.sample_row(k, 0);
            let (tight, margins) = (&mut self.tight, &self.margins[k]);
            let jac_ref = &mut jacobian;
            let rk4 = self.rk4;
            rk4.integrate(
                &mut self.ode,
                xk,
                pk,
                t,
                &mut end,
                want.then_some(&mut sens[..]),
                &mut self.work,
                |j, xj, sj| {
                    let count = if j == steps { r_in } else { r };
                    tight.set_margins(&margins[j]);
                    let row = n_eq + first + j * r;
                    tight.evaluate(
                        0..count,
                        xj,
                        pk,
                        &mut rows[..count],
                        sj.is_some().then_some(&mut grads[..]),
                    );
                    values[row..row + count].copy_from_slice(&rows[..count]);
                    if let (Some(jac), Some(sj)) = (jac_ref.as_deref_mut(), sj) {
                        for q in 0..count {
                            let g = &grads[q * nt..(q + 1) * nt];
                            for col in 0..nc {
                                let mut v: f64 = (0..nx).map(|i| g[i] * sj[i * nc + col]).sum();
                                if (nx..nt).contains(&col) {
                                    v += g[col];
                                }
                                jac[entry] = v;
                                entry += 1;
                            }
                        }
                    }
                },
            );
            if self.work.record {
                self.work.swap_trace(&mut self.traces[k]);
            }
            let next = &x[self.x(k + 1)..self.x(k + 1) + nx];
            for i in 0..nx {
                values[k * nx + i] = end[i] - next[i];
            }
            if let Some(jac) = jacobian.as_deref_mut() {
                let mut e = k * defect_entries;
                for i in 0..nx {
                    jac[e..e + nc].copy_from_slice(&sens[i * nc..(i + 1) * nc]);
                    jac[e + nc] = -1.0;
                    e += nc + 1;
                }
            }
        }
        // Terminal: D⁻¹Q_T D⁻¹ − Q̃_N − UᵀU = 0.
        let xn = self.x(self.intervals());
        let gap = self.terminal_gap(&x[xn + n..xn + nx]);
        let u = unpack_upper(n, &x[self.u()..]);
        let lmi_row = self.intervals() * nx;
        for (idx, (a, b)) in packed_pairs(n).enumerate() {
            let utu: f64 = (0..=a.min(b)).map(|c| u[c * n + a] * u[c * n + b]).sum();
            values[lmi_row + idx] = gap[a * n + b] - utu;
            if let Some(jac) = jacobian.as_deref_mut() {
                let e = lmi_first + idx * (1 + packed_len(n));
                jac[e] = -1.0;
                for (col, (c, dd)) in packed_pairs(n).enumerate() {
                    // ∂(UᵀU)_ab/∂U_c,dd = δ_a,dd U_cb + δ_b,dd U_ca.
                    let mut v = 0.0;
                    if dd == a {
                        v += u[c * n + b];
                    }
                    if dd == b {
                        v += u[c * n + a];
                    }
                    jac[e + 1 + col] = -v;
                }
            }
        }
        // State rows at X_N.
        let srows = self.tight.state_rows();
        let ns_rows = srows.len();
        let first = n_eq + self.intervals() * self.interval_rows();
        let zero_p = vec![0.0; np];
        self.tight.set_margins(&self.final_margins);
        self.tight.evaluate(
            srows,
            &x[xn..xn + nx],
            &zero_p,
            &mut values[first..first + ns_rows],
            want.then_some(&mut grads[..ns_rows * nt]),
        );
        if let Some(jac) = jacobian {
            let mut e = ineq_first + self.intervals() * interval_entries;
            for q in 0..ns_rows {
                jac[e..e + nx].copy_from_slice(&grads[q * nt..q * nt + nx]);
                e += nx;
            }
        }
        for v in &mut values[n_eq..] {
            *v += self.spec.margin;
        }
        if self.work.record {
            self.work.record = false;
            self.traced_x.clear();
            self.traced_x.extend_from_slice(x);
        }
    }

    fn lagrangian_hessians(&mut self, x: &[f64], z: &[f64], blocks: &mut [Vec<f64>]) -> bool {
        let l = self.layout;
        let (n, nx, np) = (l.ns, l.nx(), l.np());
        let (nt, nc) = (nx + np, nx + np + 1);
        let t = x[self.t()];
        let n_eq = self.n_eq();
        let (r, r_in) = self.row_counts();
        let steps = self.steps();
        if self.traced_x != x {
            let mut c = vec![0.0; self.n_eq() + self.n_ineq()];
            let mut j = vec![0.0; self.jacobian_structure().len()];
            self.constraints(x, &mut c, Some(&mut j));
        }
        let mut h = vec![0.0; nt * nt];
        let mut grads = vec![0.0; r * nt];
        let mut vals = vec![0.0; r];
        for k in 0..self.intervals() {
            let block = &mut blocks[k];
            block.clear();
            block.resize(nc * nc, 0.0);
            let (xk, pk) = (&x[self.x(k)..self.x(k) + nx], &x[self.p(k)..self.p(k) + np]);
            let row0 = n_eq + self.sample_row(k, 0);
            self.tight
                .weighted_hessian(0..r, xk, pk, &z[row0..row0 + r], &mut h);
            for a in 0..nt {
                block[a * nc..a * nc + nt]
                    .iter_mut()
                    .zip(&h[a * nt..(a + 1) * nt])
                    .for_each(|(o, v)| *o += v);
            }
            self.ode.set_omega_steps(&self.omega_n[k]);
            let tight = &self.tight;
            let lambda = &z[k * nx..(k + 1) * nx];
            let rk4 = self.rk4;
            rk4.integrated_hessian(
                &mut self.ode,
                pk,
                t,
                lambda,
                &self.traces[k],
                |j, xj| {
                    let count = if j == steps { r_in } else { r };
                    let row = row0 + j * r;
                    let mu = &z[row..row + count];
                    tight.evaluate(
                        0..count,
                        xj,
                        pk,
                        &mut vals[..count],
                        Some(&mut grads[..count * nt]),
                    );
                    let g: Vec<f64> = (0..nt)
                        .map(|c| (0..count).map(|q| mu[q] * grads[q * nt + c]).sum())
                        .collect();
                    let mut hc = vec![0.0; nt * nt];
                    tight.weighted_hessian(0..count, xj, pk, mu, &mut hc);
                    Some((g, hc))
                },
                block,
            );
        }
        // Terminal element (X_N, U): the state rows at X_N and −Σ μ (UᵀU).
        let nu = packed_len(n);
        let block = &mut blocks[self.intervals()];
        block.clear();
        block.resize((nx + nu) * (nx + nu), 0.0);
        let xn = self.x(self.intervals());
        let first = n_eq + self.intervals() * self.interval_rows();
        let srows = self.tight.state_rows();
        let zero_p = vec![0.0; np];
        self.tight.weighted_hessian(
            srows.clone(),
            &x[xn..xn + nx],
            &zero_p,
            &z[first..first + srows.len()],
            &mut h,
        );
        let w = nx + nu;
        for a in 0..nx {
            for b in 0..nx {
                block[a * w + b] += h[a * nt + b];
            }
        }
        let mu = &z[self.intervals() * nx..self.intervals() * nx + nu];
        for (i, (c, dd)) in packed_pairs(n).enumerate() {
            for (j, (e, f)) in packed_pairs(n).enumerate() {
                if c == e {
                    let v = if dd == f {
                        2.0 * mu[packed_index(n, dd, dd)]
                    } else {
                        mu[packed_index(n, dd, f)]
                    };
                    block[(nx + i) * w + nx + j] -= v;
                }
            }
        }
        true
    }

    fn elements(&self) -> Vec<Element> {
        let (nx, np) = (self.nx(), self.np());
        let n_eq = self.n_eq();
        let mut elements: Vec<Element> = (0..self.intervals())
            .map(|k| {
                let mut vars: Vec<usize> = (self.x(k)..self.x(k) + nx + np).collect();
                vars.push(self.t());
                let first = n_eq + k * self.interval_rows();
                Element {
                    vars,
                    constraints: (k * nx..(k + 1) * nx)
                        .chain(first..first + self.interval_rows())
                        .collect(),
                    objective: false,
                }
            })
            .collect();
        let xn = self.x(self.intervals());
        let nu = packed_len(self.layout.ns);
        let lmi = self.intervals() * nx;
        let first = n_eq + self.intervals() * self.interval_rows();
        elements.push(Element {
            vars: (xn..xn + nx).chain(self.u()..self.u() + nu).collect(),
            constraints: (lmi..lmi + nu)
                .chain(first..first + self.tight.state_rows().len())
                .collect(),
            objective: false,
        });
        elements
    }
}

/// The upper-triangular U (full, row-major) from its packed storage.
fn unpack_upper(n: usize, packed: &[f64]) -> Vec<f64> {
    let mut u = vec![0.0; n * n];
    for (k, (i, j)) in packed_pairs(n).enumerate() {
        u[i * n + j] = packed[k];
    }
    u
}

/// The upper-triangular U with `UᵀU = A` (A symmetric positive definite),
/// or `None`.
fn cholesky_upper(a: &[f64], n: usize) -> Option<Vec<f64>> {
    let m = nalgebra::DMatrix::from_row_slice(n, n, a);
    let l = m.cholesky()?.unpack();
    Some(l.as_slice().to_vec())
}
