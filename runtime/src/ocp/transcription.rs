//! Multiple shooting of the nominal time-optimal OCP (7) as an [`Nlp`].
//!
//! Variables `x = (s₀, v₀, s₁, v₁, …, s_{N−1}, v_{N−1}, s_N, T)`. Equalities:
//! the continuity defects `Φ(s_k, v_k, T) − s_{k+1}` (Φ: `steps` RK4 steps of
//! the time-scaled system). Inequalities ([`PathRows`]): the model's smooth
//! constraint pieces `c(s)/β ≤ 0` at the interior nodes (not at the boundary
//! nodes, whose fixed parts the scenario checks), and with
//! [`PathConstraints::Steps`] every path constraint — the pieces and the
//! finite θ, θ̇, u bounds — after every RK4 step inside each interval, as
//! functions of `(s_k, v_k, T)` through the forward sensitivity. The nodes'
//! bounds are variable bounds; given components of `s₀`, `s_N` are fixed
//! through them. v is constant on an interval, so its bounds hold everywhere.
//! Element k of the Lagrangian is `(s_k, v_k, T)` with interval k's defect and
//! its path constraints.
//!
//! **Soft rows** ([`MultipleShooting::soften`]), for re-plans from a
//! measured state that noise has pushed where the hard rows cannot hold:
//! the interior nodes' bounds become rows too, and every path row r of
//! interval k reads `row − σ_{k,r} ≤ 0` with a slack `σ_{k,r} ≥ 0` shared by
//! that row's samples in the interval (the node and every inner step). The
//! target is soft too: each given component of s_N is free within its
//! bounds, with the rows `±(s_N,i − s_T,i)/w − σ_i ≤ 0` (w the width of
//! its bound, 1 if none). The objective becomes `T + ρ Σ σ`, the exact ℓ₁
//! penalty: for ρ above the sum of a slack's row multipliers, a problem
//! whose rows can hold has the hard optimum. Where they cannot, ρ weighs
//! path excess, target error and T against each other. Only the defects
//! and the bounds of v, T and s_N stay hard, so the linearised problems are
//! seldom inconsistent and the SQP seldom needs elastic QPs or restoration.
//! Slacks come after T, the target's rows after the path rows.

use super::path::PathRows;
use super::problem::{Guess, OcpSpec, PathConstraints};
use crate::Model;
use crate::nlp::{Element, Nlp};
use crate::rk4::{Rk4, Rk4Work, Trace, n_params};

/// The multiple-shooting NLP of a model and an OCP.
pub struct MultipleShooting<'m, M: Model> {
    model: &'m M,
    spec: OcpSpec,
    rk4: Rk4,
    work: Rk4Work,
    rows: PathRows,
    /// Buffers.
    sens: Vec<f64>,
    x_end: Vec<f64>,
    /// Forward traces of every interval at `traced_x` (from the last Jacobian
    /// evaluation), reused by the exact Hessian.
    traces: Vec<Trace>,
    traced_x: Vec<f64>,
    /// Where the solver starts, if not from the default guess.
    guess: Option<Guess>,
    /// The penalty ρ of the soft rows, if soft …
    soft: Option<f64>,
    /// … and the target's soft rows: component i of s_N, its value, 1/w.
    soft_target: Vec<(usize, f64, f64)>,
}

/// Index helpers of the variable vector.
impl<M: Model> MultipleShooting<'_, M> {
    fn stride(&self) -> usize {
        self.model.ns() + self.model.nq()
    }
    /// First index of s_k.
    pub fn s(&self, k: usize) -> usize {
        k * self.stride()
    }
    /// First index of v_k.
    pub fn v(&self, k: usize) -> usize {
        k * self.stride() + self.model.ns()
    }
    /// Index of T.
    pub fn t(&self) -> usize {
        self.spec.intervals * self.stride() + self.model.ns()
    }
    /// Path-constraint rows at node k: none at the fixed start, the pieces
    /// at interior nodes, and the bounds too when soft.
    fn node_rows(&self, k: usize) -> usize {
        match self.spec.path_constraints {
            PathConstraints::Off => 0,
            _ if k == 0 => 0,
            _ if self.soft.is_some() => self.rows.at_step(),
            _ => self.rows.at_node(),
        }
    }
    /// Slacks per interval: one per kind of path row (soft rows only).
    fn slacks_per_interval(&self) -> usize {
        match (self.soft, self.spec.path_constraints) {
            (Some(_), PathConstraints::Nodes | PathConstraints::Steps) => self.rows.at_step(),
            _ => 0,
        }
    }
    /// Index of the slack of row kind r in interval k.
    fn slack(&self, k: usize, r: usize) -> usize {
        self.t() + 1 + k * self.slacks_per_interval() + r
    }
    /// Index of the slack of the target's j-th soft component.
    fn target_slack(&self, j: usize) -> usize {
        self.t() + 1 + self.spec.intervals * self.slacks_per_interval() + j
    }
    /// Path-constraint rows after each inner step `1..steps` of an interval.
    fn step_rows(&self) -> usize {
        match self.spec.path_constraints {
            PathConstraints::Steps => self.rows.at_step(),
            _ => 0,
        }
    }
    /// Path-constraint rows of interval k: at node k and after its inner steps.
    fn rows_per_interval(&self, k: usize) -> usize {
        self.node_rows(k) + (self.spec.steps_per_interval - 1) * self.step_rows()
    }
    fn first_row(&self, k: usize) -> usize {
        (0..k).map(|j| self.rows_per_interval(j)).sum()
    }
    /// The soft rows' parts: `row − σ` on every soft path row, the target's
    /// rows, and their Jacobian entries, which `jacobian_structure` puts
    /// last (`entries`).
    fn soft_parts(&self, x: &[f64], values: &mut [f64], entries: Option<&mut [f64]>) {
        let per_interval = self.slacks_per_interval();
        let n_eq = self.n_eq();
        if per_interval > 0 {
            for k in 0..self.spec.intervals {
                let first = n_eq + self.first_row(k);
                for i in 0..self.rows_per_interval(k) {
                    values[first + i] -= x[self.slack(k, i % per_interval)];
                }
            }
        }
        let row = n_eq + self.first_row(self.spec.intervals);
        let s_n = self.s(self.spec.intervals);
        for (j, &(i, target, weight)) in self.soft_target.iter().enumerate() {
            let excess = weight * (x[s_n + i] - target);
            let sigma = x[self.target_slack(j)];
            values[row + 2 * j] = excess - sigma;
            values[row + 2 * j + 1] = -excess - sigma;
        }
        if let Some(entries) = entries {
            let path = if per_interval > 0 {
                self.first_row(self.spec.intervals)
            } else {
                0
            };
            entries[..path].fill(-1.0);
            for (j, &(_, _, weight)) in self.soft_target.iter().enumerate() {
                let e = &mut entries[path + 4 * j..][..4];
                e.copy_from_slice(&[weight, -1.0, -weight, -1.0]);
            }
        }
    }
}

impl<'m, M: Model> MultipleShooting<'m, M> {
    /// Transcribes `spec` for `model`.
    pub fn new(model: &'m M, spec: OcpSpec) -> Self {
        let rk4 = Rk4 {
            steps: spec.steps_per_interval,
            h: 1.0 / (spec.intervals * spec.steps_per_interval) as f64,
        };
        let np = n_params(model);
        MultipleShooting {
            model,
            traces: vec![Trace::default(); spec.intervals],
            traced_x: Vec::new(),
            guess: None,
            soft: None,
            soft_target: Vec::new(),
            rows: PathRows::new(model, &spec),
            spec,
            rk4,
            work: Rk4Work::new(model),
            sens: vec![0.0; model.ns() * np],
            x_end: vec![0.0; model.ns()],
        }
    }

    /// Makes the path rows and the target soft with penalty ρ = `penalty`
    /// > 0 (see the module's doc); call before [`Self::warm_start`].
    pub fn soften(mut self, penalty: f64) -> Self {
        assert!(penalty > 0.0, "the penalty of soft rows must be positive");
        assert!(self.guess.is_none(), "soften before warm-starting");
        self.soft = Some(penalty);
        let bounds = self.spec.state_bounds();
        self.soft_target = (self.spec.target.iter().enumerate())
            .filter_map(|(i, value)| {
                let width = bounds[i].1 - bounds[i].0;
                let weight = if width.is_finite() && width > 0.0 {
                    1.0 / width
                } else {
                    1.0
                };
                value.map(|v| (i, v, weight))
            })
            .collect();
        self
    }

    /// The largest slacks of a point x (0 with hard rows): `(path, target)`,
    /// by how much the plan exceeds its worst path row (a fraction of the
    /// row's bound, as the row: β for a piece, the width for a state bound)
    /// and misses the target (a fraction of the component's bound width,
    /// absolute where it has none).
    pub fn largest_slacks(&self, x: &[f64]) -> (f64, f64) {
        let largest = |s: &[f64]| s.iter().fold(0.0_f64, |m, &s| m.max(s));
        let target = self.target_slack(0);
        (largest(&x[self.t() + 1..target]), largest(&x[target..]))
    }

    /// Starts the solver from `guess` (made for this problem by
    /// [`Guess::new`]) instead of the default interpolation.
    pub fn warm_start(&mut self, guess: Guess) {
        assert!(
            guess.s().len() == self.spec.intervals + 1
                && guess.s().iter().all(|s| s.len() == self.model.ns())
                && guess.v().iter().all(|v| v.len() == self.model.nq()),
            "a guess made for another problem"
        );
        self.guess = Some(guess);
    }

    /// The OCP being solved.
    pub fn spec(&self) -> &OcpSpec {
        &self.spec
    }

    /// The RK4 scheme of one interval.
    pub fn rk4(&self) -> Rk4 {
        self.rk4
    }

    /// The node states s₀…s_N, controls v₀…v_{N−1} and T of a point x.
    pub fn unpack(&self, x: &[f64]) -> (Vec<Vec<f64>>, Vec<Vec<f64>>, f64) {
        let n = self.spec.intervals;
        let s = (0..=n)
            .map(|k| x[self.s(k)..][..self.model.ns()].to_vec())
            .collect();
        let v = (0..n)
            .map(|k| x[self.v(k)..][..self.model.nq()].to_vec())
            .collect();
        (s, v, x[self.t()])
    }
}

impl<M: Model> Nlp for MultipleShooting<'_, M> {
    fn n_vars(&self) -> usize {
        self.t() + 1 + self.spec.intervals * self.slacks_per_interval() + self.soft_target.len()
    }

    fn n_eq(&self) -> usize {
        self.spec.intervals * self.model.ns()
    }

    fn n_ineq(&self) -> usize {
        self.first_row(self.spec.intervals) + 2 * self.soft_target.len()
    }

    fn bounds(&self, lb: &mut [f64], ub: &mut [f64]) {
        let (nq, sp) = (self.model.nq(), &self.spec);
        let state = sp.state_bounds();
        let backoffs = sp.backoffs.as_ref();
        for k in 0..=sp.intervals {
            let s = self.s(k);
            let sample = backoffs.map(|b| &b.states[k * sp.steps_per_interval]);
            // Soft interior nodes hold their bounds as rows (node N has none).
            let as_rows = self.soft.is_some() && k < sp.intervals && self.node_rows(k) > 0;
            for (i, &b) in state.iter().enumerate() {
                (lb[s + i], ub[s + i]) = if as_rows {
                    (f64::NEG_INFINITY, f64::INFINITY)
                } else {
                    narrowed(b, sample.map_or(0.0, |d| d[i]))
                };
            }
            if k < sp.intervals {
                for i in 0..nq {
                    let d = backoffs.map_or(0.0, |b| b.inputs[k][i]);
                    (lb[self.v(k) + i], ub[self.v(k) + i]) = narrowed(sp.v[i], d);
                }
            }
        }
        let target = (self.soft_target.is_empty()).then_some((self.s(sp.intervals), &sp.target));
        for (first, fixed) in std::iter::once((0, &sp.initial)).chain(target) {
            for (i, value) in fixed.iter().enumerate() {
                if let Some(v) = *value {
                    (lb[first + i], ub[first + i]) = (v, v);
                }
            }
        }
        let t = self.t();
        (lb[t], ub[t]) = sp.time;
        lb[t + 1..].fill(0.0);
        ub[t + 1..].fill(f64::INFINITY);
    }

    /// The warm start if given. Else a linear interpolation of θ and u
    /// between the boundary states, θ̇ = 0, `v = (u_T − u₀)/T₀`, `T = T₀`
    /// (the initial-time guess); a free boundary component takes the other
    /// end's value (0 if both are free).
    fn initial_guess(&self, x: &mut [f64]) {
        if let Some(g) = &self.guess {
            for (k, s) in g.s().iter().enumerate() {
                x[self.s(k)..][..self.model.ns()].copy_from_slice(s);
            }
            for (k, v) in g.v().iter().enumerate() {
                x[self.v(k)..][..self.model.nq()].copy_from_slice(v);
            }
            x[self.t()] = g.time();
            x[self.t() + 1..].fill(0.0);
            return;
        }
        let sp = &self.spec;
        let (nq, n) = (self.model.nq(), sp.intervals as f64);
        let [_, velocities, u] = crate::model::state_parts(self.model);
        let ends: Vec<(f64, f64)> = sp
            .initial
            .iter()
            .zip(&sp.target)
            .map(|(a, b)| (a.or(*b).unwrap_or(0.0), b.or(*a).unwrap_or(0.0)))
            .collect();
        for k in 0..=sp.intervals {
            let a = k as f64 / n;
            for (i, (s0, s1)) in ends.iter().enumerate() {
                x[self.s(k) + i] = (1.0 - a) * s0 + a * s1;
            }
            for i in velocities.clone() {
                x[self.s(k) + i] = 0.0;
            }
            if k < sp.intervals {
                for i in 0..nq {
                    let (u0, u1) = ends[u.start + i];
                    x[self.v(k) + i] = (u1 - u0) / sp.initial_time;
                }
            }
        }
        x[self.t()] = sp.initial_time;
        x[self.t() + 1..].fill(0.0);
    }

    fn objective(&mut self, x: &[f64], grad: &mut [f64]) -> f64 {
        let t = self.t();
        grad.fill(0.0);
        grad[t] = 1.0;
        let rho = self.soft.unwrap_or(0.0);
        grad[t + 1..].fill(rho);
        x[t] + rho * x[t + 1..].iter().sum::<f64>()
    }

    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let (ns, nq) = (self.model.ns(), self.model.nq());
        let t = self.t();
        let mut e = Vec::new();
        let shooting_cols = |k: usize| (self.s(k)..self.s(k) + ns + nq).chain(std::iter::once(t));
        for k in 0..self.spec.intervals {
            for i in 0..ns {
                e.extend(shooting_cols(k).map(|c| (k * ns + i, c)));
                e.push((k * ns + i, self.s(k + 1) + i));
            }
        }
        let n_eq = self.n_eq();
        for k in 0..self.spec.intervals {
            let mut row = n_eq + self.first_row(k);
            for _ in 0..self.node_rows(k) {
                e.extend((self.s(k)..self.s(k) + ns).map(|c| (row, c)));
                row += 1;
            }
            for _ in self.node_rows(k)..self.rows_per_interval(k) {
                e.extend(shooting_cols(k).map(|c| (row, c)));
                row += 1;
            }
        }
        if self.slacks_per_interval() > 0 {
            for k in 0..self.spec.intervals {
                let first = n_eq + self.first_row(k);
                for i in 0..self.rows_per_interval(k) {
                    e.push((first + i, self.slack(k, i % self.slacks_per_interval())));
                }
            }
        }
        let row = n_eq + self.first_row(self.spec.intervals);
        let s_n = self.s(self.spec.intervals);
        for (j, &(i, _, _)) in self.soft_target.iter().enumerate() {
            for side in [row + 2 * j, row + 2 * j + 1] {
                e.extend([(side, s_n + i), (side, self.target_slack(j))]);
            }
        }
        e
    }

    fn constraints(&mut self, x: &[f64], values: &mut [f64], mut jacobian: Option<&mut [f64]>) {
        let (ns, nq) = (self.model.ns(), self.model.nq());
        let np = n_params(self.model);
        let t = x[self.t()];
        let n_eq = self.n_eq();
        // Jacobian entries are written in `jacobian_structure` order: first
        // every defect row, then every path row; track both cursors.
        let mut defect_entry = 0;
        let mut path_entry = self.spec.intervals * ns * (np + 1);
        let steps = self.spec.steps_per_interval;
        let step_rows = self.step_rows();
        self.work.record = jacobian.is_some();
        for k in 0..self.spec.intervals {
            let s_k = &x[self.s(k)..self.s(k) + ns];
            let v_k = &x[self.v(k)..self.v(k) + nq];
            let mut row = n_eq + self.first_row(k);
            let node_rows = self.node_rows(k);
            if node_rows > 0 {
                let rows = &mut self.rows;
                let backoff = self.spec.backoffs.as_ref().map(|b| {
                    let sample = k * steps;
                    (&b.pieces[sample][..], &b.states[sample][..])
                });
                let bounds = self.soft.is_some();
                let out = &mut values[row..row + node_rows];
                rows.values(self.model, s_k, bounds, backoff, out);
                if let Some(jac) = jacobian.as_deref_mut() {
                    let n = node_rows * ns;
                    let out = &mut jac[path_entry..path_entry + n];
                    rows.jacobian(self.model, s_k, None, bounds, out);
                    path_entry += n;
                }
                row += node_rows;
            }
            // Integrate the interval; the rows after the inner steps.
            let sens = jacobian.is_some().then_some(&mut self.sens[..]);
            let (model, rows, jac_ref) = (self.model, &mut self.rows, &mut jacobian);
            let backoffs = self.spec.backoffs.as_ref();
            self.rk4.interval(
                model,
                s_k,
                v_k,
                t,
                &mut self.x_end,
                sens,
                &mut self.work,
                |j, xj, sj| {
                    if step_rows == 0 || j == steps {
                        return;
                    }
                    let backoff = backoffs.map(|b| {
                        let sample = k * steps + j;
                        (&b.pieces[sample][..], &b.states[sample][..])
                    });
                    rows.values(model, xj, true, backoff, &mut values[row..row + step_rows]);
                    if let (Some(jac), Some(sj)) = (jac_ref.as_deref_mut(), sj) {
                        let n = step_rows * np;
                        let out = &mut jac[path_entry..path_entry + n];
                        rows.jacobian(model, xj, Some(sj), true, out);
                        path_entry += n;
                    }
                    row += step_rows;
                },
            );
            if self.work.record {
                self.work.swap_trace(&mut self.traces[k]);
            }
            let s_next = &x[self.s(k + 1)..self.s(k + 1) + ns];
            for i in 0..ns {
                values[k * ns + i] = self.x_end[i] - s_next[i];
            }
            if let Some(jac) = jacobian.as_deref_mut() {
                for i in 0..ns {
                    jac[defect_entry..defect_entry + np]
                        .copy_from_slice(&self.sens[i * np..(i + 1) * np]);
                    jac[defect_entry + np] = -1.0;
                    defect_entry += np + 1;
                }
            }
        }
        self.soft_parts(x, values, jacobian.map(|jac| &mut jac[path_entry..]));
        if self.work.record {
            self.work.record = false;
            self.traced_x.clear();
            self.traced_x.extend_from_slice(x);
        }
    }

    /// Per interval: the second-order adjoint of RK4 with the defect
    /// multipliers and the path rows after the inner steps
    /// ([`Rk4::lagrangian_hessian`]), plus the generated constraint Hessians
    /// at the node.
    fn lagrangian_hessians(&mut self, x: &[f64], z: &[f64], blocks: &mut [Vec<f64>]) -> bool {
        let ns = self.model.ns();
        let np = n_params(self.model);
        let t = x[self.t()];
        let n_eq = self.n_eq();
        if self.traced_x != x {
            let mut c = vec![0.0; self.n_eq() + self.n_ineq()];
            let mut j = vec![0.0; self.jacobian_structure().len()];
            self.constraints(x, &mut c, Some(&mut j));
        }
        let step_rows = self.step_rows();
        for k in 0..self.spec.intervals {
            let block = &mut blocks[k];
            block.clear();
            block.resize(np * np, 0.0);
            let s_k = &x[self.s(k)..self.s(k) + ns];
            let first = n_eq + self.first_row(k);
            let node_rows = self.node_rows(k);
            if node_rows > 0 {
                let mu = &z[first..first + node_rows];
                let (_, h) = self.rows.weighted(self.model, s_k, false, mu);
                for a in 0..ns {
                    for b in 0..ns {
                        block[a * np + b] += h[a * ns + b];
                    }
                }
            }
            let lambda = &z[k * ns..(k + 1) * ns];
            let step_first = first + node_rows;
            let (model, rows) = (self.model, &mut self.rows);
            self.rk4.lagrangian_hessian(
                model,
                t,
                lambda,
                &self.traces[k],
                |j, xj| {
                    (step_rows > 0).then(|| {
                        let mu = &z[step_first + (j - 1) * step_rows..][..step_rows];
                        rows.weighted(model, xj, true, mu)
                    })
                },
                block,
            );
        }
        true
    }

    fn elements(&self) -> Vec<Element> {
        let (ns, nq) = (self.model.ns(), self.model.nq());
        let n_eq = self.n_eq();
        (0..self.spec.intervals)
            .map(|k| {
                let mut vars: Vec<usize> = (self.s(k)..self.s(k) + ns + nq).collect();
                vars.push(self.t());
                let first = n_eq + self.first_row(k);
                let constraints = (k * ns..(k + 1) * ns)
                    .chain(first..first + self.rows_per_interval(k))
                    .collect();
                Element {
                    vars,
                    constraints,
                    objective: false,
                }
            })
            .collect()
    }
}

/// `[lo + d, hi − d]` (an infinite side stays infinite); if that is empty,
/// its midpoint (the zero-order scheme reports such backoffs before it
/// solves).
fn narrowed((lo, hi): (f64, f64), d: f64) -> (f64, f64) {
    let (lo, hi) = (lo + d, hi - d);
    if lo <= hi {
        (lo, hi)
    } else {
        let mid = 0.5 * (lo + hi);
        (mid, mid)
    }
}
