#!/usr/bin/env python3
"""The robust tube OCP (14) of docs/robust.md in CasADi + IPOPT.

The independent baseline of Vitrum's `vitrum robust --refine` on the case
study: the same problem, the same start, another solver (IPOPT with the exact
Hessian by CasADi's AD), to compare the time per iteration, where each solver
is after a time limit and whether it converges. The model is not written
again: ``YoubotGlassModel`` (bench/casadi/youbot_model.py, from docs/model.md)
gives f, the strain terms and the boundary states through ``nominal_ocp.py``.

Transcription (that of runtime/src/tube/transcription.rs)
---------------------------------------------------------
* Tube ODE (Theorem 1) in scaled variables, ``Q = D Q̃ D``, ``K̃ = K D``,
  D = √diag(Q_T)::

      q̇  = f(q, 0) + G v_ref
      Q̃̇  = M Q̃ + Q̃ Mᵀ + (λ + κ) Q̃ + (1/λ) B̃ Q_w B̃ᵀ + (1/κ) Ω̃
      M = D⁻¹ A D + D⁻¹ G K̃,  B̃ = D⁻¹ B,  Ω̃ = D⁻¹ Ω_n D⁻¹

  with ``A = ∂f/∂s(q, 0)`` and ``B = ∂f/∂w(q, 0)`` (CasADi jacobians of the
  model's f), time scaled to τ ∈ [0, 1] (rates times T).
* Variables ``(X₀, P₀, …, X_{N−1}, P_{N−1}, X_N, T, U)``: ``X_k = (q_k, Q̃_k)``
  (Q̃ by its upper triangle, row by row: 9 + 45), ``P_k = (v_ref, K̃ (3 × 9,
  row-major), λ, κ)`` (32), T, and the packed upper-triangular U of
  ``D⁻¹ Q_T D⁻¹ − Q̃_N = UᵀU`` (45): 960 variables for N = 10.
* N intervals of ``steps`` RK4 steps (robust.json's; the case study: 10 and 10,
  h = 0.01 in τ); P_k constant on an interval.
* Equalities: the continuity defects ``Φ(X_k, P_k, T) − X_{k+1}`` (54 per
  interval), then the terminal condition (45).
* Inequalities (``runtime/src/tube/tightening.rs``), each scaled to O(1) and
  imposed ≤ −margin (margin 3e-3, ``REFINE_MARGIN`` of cli/src/robust.rs):
  per interval the 26 tightened rows at the node and after each of the first
  9 steps, the 6 input rows also after the 10th, then the 20 state rows at
  X_N (2 680 rows). In order:

  - inputs (11): ``(v_i + σ_i − hi)/w``, ``(lo − v_i + σ_i)/w``,
    ``σ_i = √(K̃_i Q̃ K̃_iᵀ)``, w the half-width (20 N·m/s);
  - states: ``(q_j + d_j √Q̃_jj − hi)/w``, ``(lo − q_j + d_j √Q̃_jj)/w`` for θ
    and u (θ̇ is unbounded);
  - the 8 strain pieces (12), (13): ``(c + √(g̃ᵀ Q̃ g̃) + Ω_c)/τ``, ``g̃ = D ∇c``,
    c = ±a ± b − τ in the order of ``nominal_ocp.strain_pieces``.

  Every square root's argument is floored at 1e-14 as in Vitrum.
* Bounds: q within the θ, u boxes; ``Q̃_jj ≥ 0``; ``|v_ref| ≤ 20``;
  ``|K̃_ij| ≤ 100`` (``GAIN_BOUND``); λ, κ ∈ [1e-3, 30] (the scenario
  default); T ∈ [0.05, 10]; ``U_jj ≥ 0``. ``X₀ = (s₀, ε D⁻²)`` and
  ``q_N = s_T`` are fixed through their bounds.

Data and start from a Vitrum ``robust.json`` (the zero-order solution) and
the ``robust_tube.csv`` written beside it:
Q_w, Q_T, ε, τ, the node tube ``nodes[k].q``, ``.Q``, the law
``intervals[k].v_ref``, ``.K``, ``.lambda``, ``.kappa`` (the interval means of
the tube's λ, κ, clamped to their bounds) and T; U is the Cholesky factor of
the terminal gap, as in ``TubeShooting::warm_start``. The start is then
clamped into the bounds, as Vitrum's SQP clamps its guess: the zero-order
gains exceed ``GAIN_BOUND`` (|K̃| up to ≈ 150), so both solvers start from
the clamped law, whose nodes no longer continue each other exactly.

Simplifications against Vitrum
------------------------------
* Ω: Vitrum's (14) has Ω_n per RK4 step and Ω_c per sample, those of the
  zero-order tube's steps (``TubeShooting::set_omega``: sample j of interval k
  takes step ``min(k·steps + j, N·steps − 1)``'s). robust.json has them at
  the nodes only, i.e. at the steps ``k·steps`` (node N: the last step).
  Ω_n of every step is recovered exactly from the tube's semi-axes in
  robust_tube.csv (``_recover_omega_n``; it reproduces robust.json's Ω_n at
  the nodes to ~1e-12 and its Q to ~1e-15). Ω_c of the other samples is
  interpolated linearly in the step index between the nodes' values (exact
  at the nodes); it enters the strain rows only.
* The NLP is an MX graph of calls to two SX Functions (the tube rate and the
  tightened rows), evaluated by CasADi's virtual machines (no code
  generation); IPOPT runs with the options of ``nominal_ocp.IPOPT_OPTIONS``
  (tol 1e-10, acceptable termination off) plus ``max_wall_time`` and
  ``max_iter``.

Usage::

    python3 bench/ipopt/robust_ocp.py --robust-json out/robust.json
        [--time-limit 600] [--max-iter 3000] [--check-only] [--json]

Before solving it evaluates the constraints at the (clamped) start and
reports Vitrum's measure of the violation there, ``max(‖eq‖∞, ‖(ineq +
margin)⁺‖∞)`` (the ``violation`` of the first line of ``vitrum robust
--refine``'s SQP log), with its parts; ``--check-only`` stops there.
``--json`` prints one JSON object (keys in bench/ipopt/README.md).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import nominal_ocp as no  # noqa: E402  (puts bench/casadi on the path)
from nominal_ocp import ca, np  # noqa: E402

NS, NV, NW = 9, 3, 3
NPACK = NS * (NS + 1) // 2
NX = NS + NPACK               # tube state (q, Q̃)
NP = NV + NV * NS + 2         # interval parameters (v_ref, K̃, λ, κ)
N_INPUT_ROWS = 2 * NV
MARGIN = 3e-3                 # cli/src/robust.rs REFINE_MARGIN
GAIN_BOUND = 100.0            # cli/src/robust.rs GAIN_BOUND
RATE_BOUNDS = (1e-3, 30.0)    # scenario default of `lambda` and `kappa`
ROOT_FLOOR = 1e-14            # runtime/src/tube/tightening.rs
STATE_BOUNDS = list(no.THETA_BOUNDS) + [(-np.inf, np.inf)] * 3 + list(no.U_BOUNDS)


def packed_pairs(n=NS):
    """The pairs (i, j), i ≤ j, in storage order (runtime/src/tube/packed.rs)."""
    return [(i, j) for i in range(n) for j in range(i, n)]


def pack(full):
    """The entries of a symmetric matrix's upper triangle, row by row (a list)."""
    return [full[i, j] for i, j in packed_pairs()]


def unpack(packed):
    """The symmetric SX matrix of a packed SX vector."""
    full = ca.SX.zeros(NS, NS)
    for k, (i, j) in enumerate(packed_pairs()):
        full[i, j] = packed[k]
        full[j, i] = packed[k]
    return full


def half_width(lo, hi):
    """A bound row's scale, as in tightening.rs."""
    return 0.5 * (hi - lo) if np.isfinite(lo) and np.isfinite(hi) and hi > lo else 1.0


class TubeFunctions:
    """The tube rate and the tightened rows as SX Functions of (x, p, data).

    ``rate(x, p, Ω̃)``: dx/dτ / T of the tube state (54); ``rows(x, p, Ω_c)``:
    the 26 tightened rows of a sample; ``input_rows(x, p)``: its first 6;
    ``state_rows(x, Ω_c)``: its last 20.
    """

    def __init__(self, model, fns, d, q_w, tau):
        s, w = model.s, model.w
        x = ca.SX.sym("x", NX)
        p = ca.SX.sym("p", NP)
        omega = ca.SX.sym("omega_scaled", NS, NS)
        omega_c = ca.SX.sym("omega_c", 8)
        q, qt = x[:NS], unpack(x[NS:])
        v_ref = p[:NV]
        k_t = ca.reshape(p[NV:NV + NV * NS], NS, NV).T     # row-major K̃ (3 × 9)
        lam, kap = p[NP - 2], p[NP - 1]
        zero_w = ca.SX.zeros(NW)
        at_q = lambda e: ca.substitute(ca.substitute(e, w, zero_w), s, q)  # noqa: E731
        f0 = at_q(model.f_expr)
        a = at_q(ca.jacobian(model.f_expr, s))
        b = at_q(ca.jacobian(model.f_expr, w))
        d_inv = ca.DM(np.diag(1.0 / d))
        g = ca.DM(np.vstack([np.zeros((NS - NV, NV)), np.eye(NV)]))
        m = d_inv @ a @ ca.DM(np.diag(d)) + d_inv @ g @ k_t
        b_t = d_inv @ b
        q_dot = f0 + g @ v_ref
        qt_dot = (m @ qt + qt @ m.T + (lam + kap) * qt
                  + b_t @ ca.DM(q_w) @ b_t.T / lam + omega / kap)
        self.rate = ca.Function("tube_rate", [x, p, omega], [ca.vertcat(q_dot, *pack(qt_dot))],
                                ["x", "p", "omega_scaled"], ["rate"], {"cse": True})

        root = lambda e: ca.sqrt(ca.fmax(e, ROOT_FLOOR))  # noqa: E731
        inputs = []
        for i, (lo, hi) in enumerate([(-no.K_L, no.K_L)] * NV):
            sigma = root(k_t[i, :] @ qt @ k_t[i, :].T)
            wdt = half_width(lo, hi)
            inputs += [(v_ref[i] + sigma - hi) / wdt, (lo - v_ref[i] + sigma) / wdt]
        states = []
        for j, (lo, hi) in enumerate(STATE_BOUNDS):
            spread = d[j] * root(qt[j, j])
            wdt = half_width(lo, hi)
            if np.isfinite(hi):
                states.append((q[j] + spread - hi) / wdt)
            if np.isfinite(lo):
                states.append((lo - q[j] + spread) / wdt)
        c = at_q(tau * no.strain_pieces(fns["strain_terms"](s), tau))
        grad_c = ca.jacobian(c, q)                         # 8 × 9
        for r in range(8):
            g_t = grad_c[r, :].T * d
            states.append((c[r] + root(g_t.T @ qt @ g_t) + omega_c[r]) / tau)
        inputs, states = ca.vertcat(*inputs), ca.vertcat(*states)
        opts = {"cse": True}
        self.rows = ca.Function("rows", [x, p, omega_c], [ca.vertcat(inputs, states)], opts)
        self.input_rows = ca.Function("input_rows", [x, p], [inputs], opts)
        self.state_rows = ca.Function("state_rows", [x, omega_c], [states], opts)
        self.n_rows = self.rows.size1_out(0)


def interpolate(known, values, n):
    """Values at the indices 0..n−1, linear in the index between ``values``
    (arrays of any one shape) at the increasing indices ``known``."""
    values = np.array(values, dtype=float)
    flat = values.reshape(len(known), -1)
    out = np.column_stack([np.interp(np.arange(n), known, col) for col in flat.T])
    return out.reshape((n,) + values.shape[1:])


class RobustData:
    """What (14) takes from a Vitrum robust.json: the data and the start."""

    def __init__(self, path):
        with open(path) as fh:
            r = json.load(fh)
        if r.get("status") != "solved" or not r.get("nodes"):
            raise SystemExit(f"{path}: needs a solved zero-order result (status {r.get('status')!r})")
        if "omega_c" not in r["nodes"][0]:
            raise SystemExit(f"{path}: nodes have no omega_c (a robust.json of an older vitrum)")
        self.path = path
        self.q_w = np.array(r["Q_w"], dtype=float)
        self.q_T = np.array(r["Q_T"], dtype=float)
        self.epsilon = float(r["epsilon"])
        self.tau = float(r["tau"])
        self.time = float(r["T"])
        nodes, intervals = r["nodes"], r["intervals"]
        self.q = np.array([n["q"] for n in nodes], dtype=float)
        self.shape = np.array([n["Q"] for n in nodes], dtype=float)
        self.intervals, self.steps = len(intervals), len(intervals[0]["lambda_steps"])
        n_steps = self.intervals * self.steps
        # Node k holds step min(k·steps, last)'s Ω; Ω_c of the other steps
        # by interpolation, Ω_n recovered from the tube (RobustOCP).
        self.known_steps = np.minimum(np.arange(self.intervals + 1) * self.steps, n_steps - 1)
        self.node_omega_n = np.array([n["omega_n"] for n in nodes], dtype=float)
        self.omega_c = interpolate(self.known_steps, [n["omega_c"] for n in nodes], n_steps)
        csv = os.path.join(os.path.dirname(path), "robust_tube.csv")
        table = np.genfromtxt(csv, delimiter=",", names=True)
        self.semi_axes = np.column_stack([table[f"semi_axis{i}"] for i in range(NS)])
        if len(self.semi_axes) != n_steps + 1:
            raise SystemExit(f"{csv}: needs {n_steps + 1} samples, has {len(self.semi_axes)}")
        self.v_ref = np.array([p["v_ref"] for p in intervals], dtype=float)
        self.gain = np.array([p["K"] for p in intervals], dtype=float)
        self.rates = np.clip(np.array([[p["lambda"], p["kappa"]] for p in intervals], dtype=float),
                             *RATE_BOUNDS)
        self.step_rates = np.clip(np.array([np.transpose([p["lambda_steps"], p["kappa_steps"]])
                                            for p in intervals], dtype=float), *RATE_BOUNDS)

    def omega_c_at(self, k, j):
        """Ω_c of sample j (0..steps) of interval k, as Vitrum's set_omega takes it."""
        return self.omega_c[min(k * self.steps + j, len(self.omega_c) - 1)]


class RobustOCP:
    """The NLP of (14) on the data of a robust.json, its bounds, start and solver."""

    def __init__(self, data: RobustData, ipopt_options=None):
        t0 = time.perf_counter()
        self.data, self.N, self.steps = data, data.intervals, data.steps
        model = no.YoubotGlassModel(h_mode="jtimes")
        fns = no.build_model_functions(model)
        self.d = np.sqrt(np.diag(data.q_T))
        self.tube = TubeFunctions(model, fns, self.d, data.q_w, data.tau)
        self.s0, self.sN = no.boundary_states(fns)
        self.nx = self.N * (NX + NP) + NX + 1 + NPACK
        self._bounds_and_start()
        self.omega_n, self.recovery = self._recover_omega_n(substeps=10)
        steps = self.steps
        h = 1.0 / (self.N * steps)
        scale = np.outer(self.d, self.d)

        X = [ca.MX.sym(f"X{k}", NX) for k in range(self.N + 1)]
        P = [ca.MX.sym(f"P{k}", NP) for k in range(self.N)]
        T = ca.MX.sym("T")
        U = ca.MX.sym("U", NPACK)
        defects, rows = [], []
        for k in range(self.N):
            x = X[k]
            rows.append(self.tube.rows(x, P[k], ca.DM(data.omega_c_at(k, 0))))
            for j in range(steps):
                omega = ca.DM(self.omega_n[k * steps + j] / scale)
                k1 = T * self.tube.rate(x, P[k], omega)
                k2 = T * self.tube.rate(x + 0.5 * h * k1, P[k], omega)
                k3 = T * self.tube.rate(x + 0.5 * h * k2, P[k], omega)
                k4 = T * self.tube.rate(x + h * k3, P[k], omega)
                x = x + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
                rows.append(self.tube.rows(x, P[k], ca.DM(data.omega_c_at(k, j + 1)))
                            if j < steps - 1 else self.tube.input_rows(x, P[k]))
            defects.append(x - X[k + 1])
        u_full = ca.MX.zeros(NS, NS)
        for idx, (i, j) in enumerate(packed_pairs()):
            u_full[i, j] = U[idx]
        utu = u_full.T @ u_full
        terminal = ca.DM(pack(data.q_T / scale)) - X[self.N][NS:] - ca.vertcat(*pack(utu))
        rows.append(self.tube.state_rows(X[self.N], ca.DM(data.omega_c[-1])))
        xs = []
        for k in range(self.N):
            xs += [X[k], P[k]]
        x_all = ca.vertcat(*xs, X[self.N], T, U)
        eq = ca.vertcat(*defects, terminal)
        ineq = ca.vertcat(*rows)
        g = ca.vertcat(eq, ineq)
        assert x_all.shape[0] == self.nx, "the layout of x"
        self.n_eq, self.ng = eq.shape[0], g.shape[0]
        self.lbg = np.concatenate([np.zeros(self.n_eq), np.full(self.ng - self.n_eq, -np.inf)])
        self.ubg = np.concatenate([np.zeros(self.n_eq), np.full(self.ng - self.n_eq, -MARGIN)])
        self.g_fun = ca.Function("g", [x_all], [g])
        self.nlp = {"x": x_all, "f": T, "g": g}
        self.options = dict(no.IPOPT_OPTIONS, **(ipopt_options or {}))
        self.solver = None
        self.construct_seconds = time.perf_counter() - t0

    def build_solver(self):
        """The IPOPT solver (its construction, the Hessian's graph above all,
        is added to ``construct_seconds``)."""
        t0 = time.perf_counter()
        self.solver = ca.nlpsol("robust_ocp", "ipopt", self.nlp, self.options)
        self.construct_seconds += time.perf_counter() - t0

    # -- layout -------------------------------------------------------------------
    def x_index(self, k):
        """First index of X_k."""
        return k * (NX + NP)

    def p_index(self, k):
        """First index of P_k."""
        return self.x_index(k) + NX

    @property
    def t_index(self):
        return self.x_index(self.N) + NX

    def _bounds_and_start(self):
        """Bounds (TubeShooting::bounds) and the start (TubeShooting::warm_start)."""
        data, d = self.data, self.d
        lbx, ubx = np.full(self.nx, -np.inf), np.full(self.nx, np.inf)
        x0 = np.zeros(self.nx)
        scale = np.outer(d, d)
        diag = [idx for idx, (i, j) in enumerate(packed_pairs()) if i == j]
        for k in range(self.N + 1):
            at = self.x_index(k)
            lbx[at:at + NS], ubx[at:at + NS] = np.array(STATE_BOUNDS).T
            lbx[at + NS + np.array(diag)] = 0.0
            x0[at:at + NS] = data.q[k]
            x0[at + NS:at + NX] = pack(data.shape[k] / scale)
            if k < self.N:
                p = self.p_index(k)
                lbx[p:p + NV], ubx[p:p + NV] = -no.K_L, no.K_L
                lbx[p + NV:p + NP - 2], ubx[p + NV:p + NP - 2] = -GAIN_BOUND, GAIN_BOUND
                lbx[p + NP - 2:p + NP], ubx[p + NP - 2:p + NP] = RATE_BOUNDS
                x0[p:p + NV] = data.v_ref[k]
                x0[p + NV:p + NP - 2] = (data.gain[k] * d).ravel()
                x0[p + NP - 2:p + NP] = data.rates[k]
        at0, atN = self.x_index(0), self.x_index(self.N)
        lbx[at0:at0 + NS] = ubx[at0:at0 + NS] = self.s0
        lbx[atN:atN + NS] = ubx[atN:atN + NS] = self.sN
        lbx[at0 + NS:at0 + NX] = ubx[at0 + NS:at0 + NX] = pack(np.diag(data.epsilon / d**2))
        t = self.t_index
        lbx[t], ubx[t] = no.T_BOUNDS
        x0[t] = data.time
        u = t + 1
        lbx[u + np.array(diag)] = 0.0
        gap = data.q_T / scale - data.shape[self.N] / scale
        try:
            x0[u:] = pack(np.linalg.cholesky(gap).T)
        except np.linalg.LinAlgError:
            x0[u:] = pack(np.diag(np.sqrt(np.maximum(np.diag(gap), 1e-4))))
        self.lbx, self.ubx, self.zero_order = lbx, ubx, x0
        self.x0 = np.clip(x0, lbx, ubx)

    # -- Ω_n of every step ---------------------------------------------------------------
    def _recover_omega_n(self, substeps):
        """Ω_n of every step of the zero-order tube, recovered from that tube.

        The bounder's Ω_n is diagonal (``Bounder::omega``), nonzero on the
        rows r of the remainder (θ̈: those nonzero at the nodes). Vitrum
        integrated the tube along the zero-order law (unclamped) with
        ``substeps`` RK4 substeps per step, λ, κ of each step and one Ω_n per
        step, and wrote √Q_ii at every sample (robust_tube.csv). The step's
        end is affine in Ω_n (Q̃̇ is linear in Q̃ and affine in Ω̃, q̇ free of
        both), ``x₊(ω) = x₊(0) + Σ_r ω_r e_r``, so the diagonal entries
        Q̃_rr(x₊) = semi_axis_r²/d_r² give ω by one small linear solve per
        step. Returns Ω_n per step and, as checks, the largest relative gap
        of the recovered Ω_n to robust.json's at the nodes and of the
        recovered Q to the nodes' Q.
        """
        data, d, steps = self.data, self.d, self.steps
        rows = np.nonzero(np.any(np.diagonal(data.node_omega_n, axis1=1, axis2=2) != 0, axis=0))[0]
        diag = [idx for idx, (i, j) in enumerate(packed_pairs()) if i == j]
        h = 1.0 / (self.N * steps * substeps)
        t = self.zero_order[self.t_index]
        scale = np.outer(d, d)
        x = self.zero_order[self.x_index(0):self.x_index(0) + NX].copy()
        omegas, node_gap, omega_gap = [], 0.0, 0.0
        for k in range(self.N):
            p = self.zero_order[self.p_index(k):self.p_index(k) + NP].copy()
            for j in range(steps):
                p[NP - 2:] = data.step_rates[k][j]

                def step_end(omega_diag):
                    omega = np.diag(omega_diag) / scale
                    y = x.copy()
                    for _ in range(substeps):
                        k1 = t * np.asarray(self.tube.rate(y, p, omega)).ravel()
                        k2 = t * np.asarray(self.tube.rate(y + 0.5 * h * k1, p, omega)).ravel()
                        k3 = t * np.asarray(self.tube.rate(y + 0.5 * h * k2, p, omega)).ravel()
                        k4 = t * np.asarray(self.tube.rate(y + h * k3, p, omega)).ravel()
                        y = y + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
                    return y

                base = step_end(np.zeros(NS))
                columns = np.column_stack([step_end(np.eye(NS)[r]) - base for r in rows])
                sample = k * steps + j + 1
                target = data.semi_axes[sample, rows] ** 2 / d[rows] ** 2
                at = NS + np.array(diag)[rows]
                w = np.linalg.solve(columns[at], target - base[at])
                x = base + columns @ w
                omega = np.zeros((NS, NS))
                omega[rows, rows] = w
                omegas.append(omega)
                step = k * steps + j
                if step in data.known_steps:
                    node = data.node_omega_n[list(data.known_steps).index(step)]
                    omega_gap = max(omega_gap, np.max(np.abs(omega - node)) / np.max(np.abs(node)))
            node = self.zero_order[self.x_index(k + 1) + NS:self.x_index(k + 1) + NX]
            node_gap = max(node_gap, np.max(np.abs(x[NS:] - node)) / np.max(np.abs(node)))
        return np.array(omegas), {"omega_n_at_nodes": float(omega_gap), "Q_at_nodes": float(node_gap)}

    # -- the check at the start --------------------------------------------------------
    def violation(self, x):
        """Vitrum's measure at x: ``max(‖eq‖∞, ‖(ineq + margin)⁺‖∞)`` (x within
        its bounds), and the constraint values g."""
        g = np.asarray(self.g_fun(x)).ravel()
        rows = g[self.n_eq:] + MARGIN
        return max(float(np.max(np.abs(g[:self.n_eq]))), float(np.max(rows)), 0.0), g

    def start_check(self):
        """Constraint values at the (clamped) start: Vitrum's violation measure,
        the largest continuity defects (q and Q̃ parts, absolute) and their
        interval, the terminal defect, the largest tightened row plus the margin
        (≤ 0: met) and how many start values were clamped into their bounds.

        ``zero_order_defects``: the zero-order law itself (unclamped) integrated
        as Vitrum integrated its tube (10 RK4 substeps per step, λ, κ of each
        step) over this script's Ω, against robust.json's nodes: what the
        interpolation of Ω misses (zero if Ω were Vitrum's).
        """
        violation, g = self.violation(self.x0)
        defects = g[:self.N * NX].reshape(self.N, NX)
        rows = g[self.n_eq:] + MARGIN
        return {
            "violation": violation,
            "max_defect_q": float(np.max(np.abs(defects[:, :NS]))),
            "max_defect_Q_scaled": float(np.max(np.abs(defects[:, NS:]))),
            "max_defect_interval": int(np.argmax(np.max(np.abs(defects), axis=1))),
            "max_terminal_defect": float(np.max(np.abs(g[self.N * NX:self.n_eq]))),
            "max_row_plus_margin": float(np.max(rows)),
            "rows_above_minus_margin": int(np.sum(rows > 0)),
            "rows_within_1e-2_of_bound": int(np.sum(rows > -1e-2)),
            "clamped_start_values": int(np.sum(self.x0 != self.zero_order)),
            "zero_order_defects": self.zero_order_defects(substeps=10),
        }

    def zero_order_defects(self, substeps):
        """Max continuity defects (q, Q̃) of the unclamped zero-order start with
        ``substeps`` RK4 substeps per step and Vitrum's λ, κ of each step."""
        h = 1.0 / (self.N * self.steps * substeps)
        x_all = self.zero_order
        t = x_all[self.t_index]
        scale = np.outer(self.d, self.d)
        worst = np.zeros(2)
        for k in range(self.N):
            x = x_all[self.x_index(k):self.x_index(k) + NX].copy()
            p = x_all[self.p_index(k):self.p_index(k) + NP].copy()
            for j in range(self.steps):
                p[NP - 2:] = self.data.step_rates[k][j]
                omega = self.omega_n[k * self.steps + j] / scale
                rate = lambda y: t * np.asarray(self.tube.rate(y, p, omega)).ravel()  # noqa: E731
                for _ in range(substeps):
                    k1 = rate(x)
                    k2 = rate(x + 0.5 * h * k1)
                    k3 = rate(x + 0.5 * h * k2)
                    k4 = rate(x + h * k3)
                    x = x + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
            gap = np.abs(x - x_all[self.x_index(k + 1):self.x_index(k + 1) + NX])
            worst = np.maximum(worst, [gap[:NS].max(), gap[NS:].max()])
        return {"max_defect_q": float(worst[0]), "max_defect_Q_scaled": float(worst[1])}

    # -- solve ---------------------------------------------------------------------------
    def solve(self):
        """IPOPT from the start: its outcome (keys in bench/ipopt/README.md)."""
        if self.solver is None:
            self.build_solver()
        t0 = time.perf_counter()
        sol = self.solver(x0=self.x0, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
        seconds = time.perf_counter() - t0
        stats = self.solver.stats()
        x = np.asarray(sol["x"]).ravel()
        g = np.asarray(sol["g"]).ravel()
        violation = max(float(np.max(np.abs(g[:self.n_eq]))),
                        float(np.max(g[self.n_eq:] - self.ubg[self.n_eq:])),
                        float(np.max(np.concatenate([self.lbx - x, x - self.ubx]))), 0.0)
        its = stats["iterations"]
        iterations = int(stats["iter_count"])
        return {
            "status": stats["return_status"],
            "iterations": iterations,
            "T": float(x[self.t_index]),
            "T_start": self.data.time,
            "constraint_violation": violation,
            "ipopt_inf_pr": float(its["inf_pr"][-1]),
            "ipopt_inf_du": float(its["inf_du"][-1]),
            "seconds": seconds,
            "seconds_per_iteration": seconds / max(iterations, 1),
            "t_proc_total": float(stats.get("t_proc_total", float("nan"))),
            "t_wall_functions": {name: float(stats.get(f"t_wall_nlp_{name}", float("nan")))
                                 for name in ("f", "grad_f", "g", "jac_g", "hess_l")},
            "T_history": [float(v) for v in its["obj"]],
            "inf_pr_history": [float(v) for v in its["inf_pr"]],
            "inf_du_history": [float(v) for v in its["inf_du"]],
        }


def parse_option(text):
    """``name=value`` for IPOPT (value as a number when it reads as one)."""
    name, _, value = text.partition("=")
    try:
        value = int(value) if value.lstrip("-").isdigit() else float(value)
    except ValueError:
        pass
    return f"ipopt.{name}", value


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robust-json", required=True, help="a robust.json of `vitrum robust`")
    ap.add_argument("--time-limit", type=float, default=600.0, help="IPOPT max_wall_time (s)")
    ap.add_argument("--max-iter", type=int, default=3000, help="IPOPT max_iter")
    ap.add_argument("--option", action="append", default=[], metavar="NAME=VALUE",
                    help="another IPOPT option (repeatable)")
    ap.add_argument("--check-only", action="store_true", help="only the check at the start")
    ap.add_argument("--json", action="store_true", help="one JSON object on stdout")
    args = ap.parse_args()
    options = {"ipopt.max_wall_time": args.time_limit, "ipopt.max_iter": args.max_iter}
    options.update(parse_option(o) for o in args.option)
    ocp = RobustOCP(RobustData(args.robust_json), ipopt_options=options)
    check = ocp.start_check()
    out = {"n_variables": ocp.nx, "n_constraints": ocp.ng, "n_equalities": ocp.n_eq,
           "time_limit": args.time_limit, "omega_recovery": ocp.recovery, "start": check}
    if not args.json:
        zero = check["zero_order_defects"]
        print(f"(14): {ocp.nx} variables, {ocp.ng} constraints ({ocp.n_eq} equalities)")
        print(f"start (zero-order, T = {ocp.data.time:.6f} s, {check['clamped_start_values']} values"
              f" clamped into their bounds): violation {check['violation']:.3e}; max defect"
              f" q {check['max_defect_q']:.2e}, Q̃ {check['max_defect_Q_scaled']:.2e}"
              f" (interval {check['max_defect_interval']}), terminal {check['max_terminal_defect']:.2e};"
              f" largest row + margin {check['max_row_plus_margin']:+.2e}"
              f" ({check['rows_above_minus_margin']} rows above −margin,"
              f" {check['rows_within_1e-2_of_bound']} within 1e-2)")
        print(f"Ω_n recovered from the tube: against robust.json's at the nodes"
              f" {ocp.recovery['omega_n_at_nodes']:.1e}, its Q against the nodes'"
              f" {ocp.recovery['Q_at_nodes']:.1e} (relative); the zero-order law unclamped, as"
              f" Vitrum integrated its tube: max defect q {zero['max_defect_q']:.2e},"
              f" Q̃ {zero['max_defect_Q_scaled']:.2e}", flush=True)
    if not args.check_only:
        out.update(ocp.solve())
        if not args.json:
            print(f"IPOPT solver built in {ocp.construct_seconds:.1f} s (graph and Hessian)")
            print(f"IPOPT: {out['status']} after {out['iterations']} iterations, {out['seconds']:.1f} s"
                  f" ({out['seconds_per_iteration']:.2f} s/iteration): T = {out['T']:.6f} s,"
                  f" violation {out['constraint_violation']:.2e}, inf_du {out['ipopt_inf_du']:.2e}")
    out["construct_seconds"] = ocp.construct_seconds
    if args.json:
        print(json.dumps(out))


if __name__ == "__main__":
    main()
