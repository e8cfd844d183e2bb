//! Multiple shooting of the nominal time-optimal OCP (7) as an [`Nlp`].
//!
//! Variables `x = (s₀, v₀, s₁, v₁, …, s_{N−1}, v_{N−1}, s_N, T)`. Equalities:
//! the continuity defects `Φ(s_k, v_k, T) − s_{k+1}` (Φ: `steps` RK4 steps of
//! the time-scaled system). Inequalities: the model's smooth constraint
//! pieces `c(s)/β ≤ 0` (β = the constraint's bound, for scaling) at the
//! interior nodes, and with [`PathConstraints::Steps`] also after every RK4
//! step inside each piece (not at the boundary nodes, whose fixed parts the
//! scenario checks). Given components of `s₀`, `s_N` are fixed through their
//! bounds.
//! Element k of the Lagrangian is `(s_k, v_k, T)` with piece k's defect and
//! its path constraints.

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
    /// 1/β for each constraint piece.
    piece_scale: Vec<f64>,
    /// Buffers.
    sens: Vec<f64>,
    x_end: Vec<f64>,
    c_buf: Vec<f64>,
    cjac_buf: Vec<f64>,
    /// Forward traces of every piece at `traced_x` (from the last Jacobian
    /// evaluation), reused by the exact Hessian.
    traces: Vec<Trace>,
    traced_x: Vec<f64>,
    /// Where the solver starts, if not from the default guess.
    guess: Option<Guess>,
}

/// Index helpers of the variable vector.
impl<M: Model> MultipleShooting<'_, M> {
    fn stride() -> usize {
        M::NS + M::NQ
    }
    /// First index of s_k.
    pub fn s(k: usize) -> usize {
        k * Self::stride()
    }
    /// First index of v_k.
    pub fn v(k: usize) -> usize {
        k * Self::stride() + M::NS
    }
    /// Index of T.
    pub fn t(&self) -> usize {
        self.spec.pieces * Self::stride() + M::NS
    }
    fn n_pieces(&self) -> usize {
        M::CONSTRAINTS.len()
    }
    /// Path-constraint rows of piece k: at node k (k ≥ 1) and after steps
    /// `1..steps` inside the piece.
    fn rows_per_piece(&self, k: usize) -> usize {
        let nc = self.n_pieces();
        match self.spec.path_constraints {
            PathConstraints::Off => 0,
            PathConstraints::Nodes => usize::from(k > 0) * nc,
            PathConstraints::Steps => {
                usize::from(k > 0) * nc + (self.spec.steps_per_piece - 1) * nc
            }
        }
    }
    fn first_row(&self, k: usize) -> usize {
        (0..k).map(|j| self.rows_per_piece(j)).sum()
    }
}

impl<'m, M: Model> MultipleShooting<'m, M> {
    /// Transcribes `spec` for `model`.
    pub fn new(model: &'m M, spec: OcpSpec) -> Self {
        let mut bounds = vec![0.0; M::MEASURES.len()];
        model.bounds(&vec![0.0; M::NS], &vec![0.0; M::NW], &mut bounds);
        let piece_scale = M::CONSTRAINTS
            .iter()
            .map(|p| {
                let name = p.split('[').next().unwrap_or(p);
                let k = M::MEASURES
                    .iter()
                    .position(|m| *m == name)
                    .expect("piece of a constraint");
                1.0 / bounds[k].abs().max(1e-300)
            })
            .map(|s| if s.is_finite() && s > 0.0 { s } else { 1.0 })
            .collect();
        let rk4 = Rk4 {
            steps: spec.steps_per_piece,
            h: 1.0 / (spec.pieces * spec.steps_per_piece) as f64,
        };
        let np = n_params::<M>();
        MultipleShooting {
            model,
            traces: vec![Trace::default(); spec.pieces],
            traced_x: Vec::new(),
            guess: None,
            spec,
            rk4,
            work: Rk4Work::new::<M>(),
            piece_scale,
            sens: vec![0.0; M::NS * np],
            x_end: vec![0.0; M::NS],
            c_buf: vec![0.0; M::CONSTRAINTS.len()],
            cjac_buf: vec![0.0; M::CONSTRAINTS.len() * M::NS],
        }
    }

    /// Starts the solver from `guess` (made for this problem by
    /// [`Guess::new`]) instead of the default interpolation.
    pub fn warm_start(&mut self, guess: Guess) {
        assert!(
            guess.s().len() == self.spec.pieces + 1
                && guess.s().iter().all(|s| s.len() == M::NS)
                && guess.v().iter().all(|v| v.len() == M::NQ),
            "a guess made for another problem"
        );
        self.guess = Some(guess);
    }

    /// The OCP being solved.
    pub fn spec(&self) -> &OcpSpec {
        &self.spec
    }

    /// The RK4 scheme of one piece.
    pub fn rk4(&self) -> Rk4 {
        self.rk4
    }
}

impl<M: Model> Nlp for MultipleShooting<'_, M> {
    fn n_vars(&self) -> usize {
        self.t() + 1
    }

    fn n_eq(&self) -> usize {
        self.spec.pieces * M::NS
    }

    fn n_ineq(&self) -> usize {
        self.first_row(self.spec.pieces)
    }

    fn bounds(&self, lb: &mut [f64], ub: &mut [f64]) {
        let (nq, sp) = (M::NQ, &self.spec);
        for k in 0..=sp.pieces {
            let s = Self::s(k);
            for i in 0..nq {
                for (off, b) in [(0, sp.theta[i]), (nq, sp.theta_dot[i]), (2 * nq, sp.u[i])] {
                    (lb[s + off + i], ub[s + off + i]) = b;
                }
            }
            if k < sp.pieces {
                for i in 0..nq {
                    (lb[Self::v(k) + i], ub[Self::v(k) + i]) = sp.v[i];
                }
            }
        }
        for (first, fixed) in [(0, &sp.initial), (Self::s(sp.pieces), &sp.target)] {
            for (i, value) in fixed.iter().enumerate() {
                if let Some(v) = *value {
                    (lb[first + i], ub[first + i]) = (v, v);
                }
            }
        }
        let t = self.t();
        (lb[t], ub[t]) = sp.time;
    }

    /// The warm start if given. Else a linear interpolation of θ and u
    /// between the boundary states, θ̇ = 0, `v = (u_T − u₀)/T₀`, `T = T₀`
    /// (the initial-time guess); a free boundary component takes the other
    /// end's value (0 if both are free).
    fn initial_guess(&self, x: &mut [f64]) {
        if let Some(g) = &self.guess {
            for (k, s) in g.s().iter().enumerate() {
                x[Self::s(k)..][..M::NS].copy_from_slice(s);
            }
            for (k, v) in g.v().iter().enumerate() {
                x[Self::v(k)..][..M::NQ].copy_from_slice(v);
            }
            x[self.t()] = g.time();
            return;
        }
        let sp = &self.spec;
        let (nq, n) = (M::NQ, sp.pieces as f64);
        let ends: Vec<(f64, f64)> = sp
            .initial
            .iter()
            .zip(&sp.target)
            .map(|(a, b)| (a.or(*b).unwrap_or(0.0), b.or(*a).unwrap_or(0.0)))
            .collect();
        for k in 0..=sp.pieces {
            let a = k as f64 / n;
            for (i, (s0, s1)) in ends.iter().enumerate() {
                x[Self::s(k) + i] = (1.0 - a) * s0 + a * s1;
            }
            for i in nq..2 * nq {
                x[Self::s(k) + i] = 0.0;
            }
            if k < sp.pieces {
                for i in 0..nq {
                    let (u0, u1) = ends[2 * nq + i];
                    x[Self::v(k) + i] = (u1 - u0) / sp.initial_time;
                }
            }
        }
        x[self.t()] = sp.initial_time;
    }

    fn objective(&mut self, x: &[f64], grad: &mut [f64]) -> f64 {
        grad.fill(0.0);
        grad[self.t()] = 1.0;
        x[self.t()]
    }

    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let (ns, nq) = (M::NS, M::NQ);
        let t = self.t();
        let mut e = Vec::new();
        let shooting_cols = |k: usize| (Self::s(k)..Self::s(k) + ns + nq).chain(std::iter::once(t));
        for k in 0..self.spec.pieces {
            for i in 0..ns {
                e.extend(shooting_cols(k).map(|c| (k * ns + i, c)));
                e.push((k * ns + i, Self::s(k + 1) + i));
            }
        }
        let n_eq = self.n_eq();
        let nc = self.n_pieces();
        for k in 0..self.spec.pieces {
            let mut row = n_eq + self.first_row(k);
            let node_rows = if k > 0 && self.spec.path_constraints != PathConstraints::Off {
                nc
            } else {
                0
            };
            for _ in 0..node_rows {
                e.extend((Self::s(k)..Self::s(k) + ns).map(|c| (row, c)));
                row += 1;
            }
            for _ in node_rows..self.rows_per_piece(k) {
                e.extend(shooting_cols(k).map(|c| (row, c)));
                row += 1;
            }
        }
        e
    }

    fn constraints(&mut self, x: &[f64], values: &mut [f64], mut jacobian: Option<&mut [f64]>) {
        let (ns, nq, nc) = (M::NS, M::NQ, self.n_pieces());
        let np = n_params::<M>();
        let t = x[self.t()];
        let n_eq = self.n_eq();
        let zero_w = vec![0.0; M::NW];
        // Jacobian entries are written in `jacobian_structure` order: first
        // every defect row, then every path row; track both cursors.
        let mut defect_entry = 0;
        let mut path_entry = self.spec.pieces * ns * (np + 1);
        let steps = self.spec.steps_per_piece;
        let mode = self.spec.path_constraints;
        self.work.record = jacobian.is_some();
        for k in 0..self.spec.pieces {
            let s_k = &x[Self::s(k)..Self::s(k) + ns];
            let v_k = &x[Self::v(k)..Self::v(k) + nq];
            let mut row = n_eq + self.first_row(k);
            // Node constraints at s_k (k ≥ 1).
            if k > 0 && mode != PathConstraints::Off {
                self.model.constraints(s_k, &zero_w, &mut self.c_buf);
                for i in 0..nc {
                    values[row + i] = self.c_buf[i] * self.piece_scale[i];
                }
                if let Some(jac) = jacobian.as_deref_mut() {
                    self.model.constraint_jac(s_k, &zero_w, &mut self.cjac_buf);
                    for i in 0..nc {
                        for j in 0..ns {
                            jac[path_entry] = self.cjac_buf[i * ns + j] * self.piece_scale[i];
                            path_entry += 1;
                        }
                    }
                }
                row += nc;
            }
            // Integrate the piece; constraints after the inner steps.
            let want_sens = jacobian.is_some();
            let (model, scale, c_buf, cjac_buf) = (
                self.model,
                &self.piece_scale,
                &mut self.c_buf,
                &mut self.cjac_buf,
            );
            let jac_ref = &mut jacobian;
            let sens = want_sens.then_some(&mut self.sens[..]);
            let rk4 = self.rk4;
            rk4.piece(
                model,
                s_k,
                v_k,
                t,
                &mut self.x_end,
                sens,
                &mut self.work,
                |j, xj, sj| {
                    if mode != PathConstraints::Steps || j == steps {
                        return;
                    }
                    model.constraints(xj, &zero_w, c_buf);
                    for i in 0..nc {
                        values[row + i] = c_buf[i] * scale[i];
                    }
                    if let (Some(jac), Some(sj)) = (jac_ref.as_deref_mut(), sj) {
                        model.constraint_jac(xj, &zero_w, cjac_buf);
                        for i in 0..nc {
                            for col in 0..np {
                                let d: f64 = (0..ns)
                                    .map(|l| cjac_buf[i * ns + l] * sj[l * np + col])
                                    .sum();
                                jac[path_entry] = d * scale[i];
                                path_entry += 1;
                            }
                        }
                    }
                    row += nc;
                },
            );
            if self.work.record {
                self.work.swap_trace(&mut self.traces[k]);
            }
            let s_next = &x[Self::s(k + 1)..Self::s(k + 1) + ns];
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
        if self.work.record {
            self.work.record = false;
            self.traced_x.clear();
            self.traced_x.extend_from_slice(x);
        }
    }

    /// Per piece: the second-order adjoint of RK4 with the defect
    /// multipliers ([`Rk4::lagrangian_hessian`]) plus the generated
    /// constraint Hessians at the node and inner steps.
    fn lagrangian_hessians(&mut self, x: &[f64], z: &[f64], blocks: &mut [Vec<f64>]) -> bool {
        let (ns, nc, nz) = (M::NS, self.n_pieces(), M::NS + M::NW);
        let np = n_params::<M>();
        let t = x[self.t()];
        let n_eq = self.n_eq();
        let zero_w = vec![0.0; M::NW];
        let mut chess = vec![0.0; nc * nz * nz];
        let mode = self.spec.path_constraints;
        if self.traced_x != x {
            let mut c = vec![0.0; self.n_eq() + self.n_ineq()];
            let mut j = vec![0.0; self.jacobian_structure().len()];
            self.constraints(x, &mut c, Some(&mut j));
        }
        let node_rows = |k: usize| {
            if k > 0 && mode != PathConstraints::Off {
                nc
            } else {
                0
            }
        };
        // Σᵢ μᵢ βᵢ ∇c, ∇²c (s-block) at a state.
        let weighted = |model: &M,
                        s: &[f64],
                        mu: &[f64],
                        scale: &[f64],
                        chess: &mut Vec<f64>,
                        cjac: &mut Vec<f64>| {
            model.constraint_hessians(s, &zero_w, chess);
            model.constraint_jac(s, &zero_w, cjac);
            let (mut g, mut h) = (vec![0.0; ns], vec![0.0; ns * ns]);
            for i in 0..nc {
                let w = mu[i] * scale[i];
                for a in 0..ns {
                    g[a] += w * cjac[i * ns + a];
                    for b in 0..ns {
                        h[a * ns + b] += w * chess[i * nz * nz + a * nz + b];
                    }
                }
            }
            (g, h)
        };
        for k in 0..self.spec.pieces {
            let block = &mut blocks[k];
            block.clear();
            block.resize(np * np, 0.0);
            let s_k = &x[Self::s(k)..Self::s(k) + ns];
            let first = n_eq + self.first_row(k);
            if node_rows(k) > 0 {
                let mu = &z[first..first + nc];
                let (_, h) = weighted(
                    self.model,
                    s_k,
                    mu,
                    &self.piece_scale,
                    &mut chess,
                    &mut self.cjac_buf,
                );
                for a in 0..ns {
                    for b in 0..ns {
                        block[a * np + b] += h[a * ns + b];
                    }
                }
            }
            let rk4 = self.rk4;
            let lambda = &z[k * ns..(k + 1) * ns];
            let step_first = first + node_rows(k);
            let (model, scale, cjac) = (self.model, &self.piece_scale, &mut self.cjac_buf);
            rk4.lagrangian_hessian(
                model,
                t,
                lambda,
                &self.traces[k],
                |j, xj| {
                    (mode == PathConstraints::Steps).then(|| {
                        let mu = &z[step_first + (j - 1) * nc..step_first + j * nc];
                        weighted(model, xj, mu, scale, &mut chess, cjac)
                    })
                },
                block,
            );
        }
        true
    }

    fn elements(&self) -> Vec<Element> {
        let (ns, nq) = (M::NS, M::NQ);
        let n_eq = self.n_eq();
        (0..self.spec.pieces)
            .map(|k| {
                let mut vars: Vec<usize> = (Self::s(k)..Self::s(k) + ns + nq).collect();
                vars.push(self.t());
                let first = n_eq + self.first_row(k);
                let constraints = (k * ns..(k + 1) * ns)
                    .chain(first..first + self.rows_per_piece(k))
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
