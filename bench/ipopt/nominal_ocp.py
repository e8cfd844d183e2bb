#!/usr/bin/env python3
"""Nominal time-optimal OCP (7) of docs/problems.md in CasADi + IPOPT.

This is the independent baseline (correctness and speed) for Vitrum's Rust SQP
solver. The model is *not* re-implemented here: it is imported from
``bench/casadi/youbot_model.py`` (``YoubotGlassModel``), which was written from
docs/model.md alone.

Transcription (the Rust side uses the same one)
-----------------------------------------------
* State ``s = (θ, θ̇, u) ∈ R⁹``, control ``v = u̇ ∈ R³``,
  ``ṡ = f(s, 0) + G v``, ``f = (θ̇, Γ⁻¹(h + u), 0)``, ``G = [0; 0; I₃]``.
* Time scaled to ``τ ∈ [0, 1]``: ``ds/dτ = T (f(s, 0) + G v)``; ``T`` is a
  decision variable, ``T ∈ [0.05, 10]`` s.
* Multiple shooting, ``N = 10`` intervals, ``v`` piecewise constant; each
  interval is integrated by 10 explicit RK4 steps of size ``1/(N·10)`` in τ.
  Decision vector (this order)::

      x = (s_0, v_0, s_1, v_1, …, s_{N−1}, v_{N−1}, s_N, T)      (9(N+1) + 3N + 1 = 130)

  Constraints (this order), for k = 0..N−1::

      g = (Φ(s_k, v_k, T) − s_{k+1} = 0   [9],
           strain pieces at node k+1 ≤ 0  [8, only for 1 ≤ k+1 ≤ N−1])

* Boundary nodes fixed through the variable bounds (``lbx = ubx``):
  ``s_0 = (θ0, 0, u0)``, ``s_N = (θT, 0, uT)``, ``θ0 = (0, 0, 0.5)``,
  ``θT = (π/2, 0, π/2)``, ``u = −h(θ, 0)`` (gravity-holding torque).
  IPOPT's default ``fixed_variable_treatment = make_parameter`` removes them.
* Bounds at every node: θ and u boxes of docs/model.md, θ̇ free, ``|vᵢ| ≤ 20``.
* Strain pieces at the interior nodes k = 1..N−1, scaled by 1/τ::

      (±Mx/S₁ ± Fy/A₁)/τ − 1 ≤ 0,   (±My/S₂ ± Fx/A₂)/τ − 1 ≤ 0

  in the order (+,+), (+,−), (−,+), (−,−), first the four σx pieces, then the
  four σy pieces.
* Objective ``min T``. Exact Hessian (CasADi AD), IPOPT defaults except
  ``tol = 1e-10`` and ``acceptable_iter = 0`` (acceptable termination off).
* Initial guess: ``T = 1``; θ and u linearly interpolated between the boundary
  values over the nodes, θ̇ = 0; ``v_k = (uT − u0)/T``.

Variants: ``a`` (τ = 45 kPa, with strain), ``b`` (no strain), ``c`` (the
``table`` scenario, τ = 45 MPa).

Usage::

    python3 bench/ipopt/nominal_ocp.py                 # all variants, writes nominal_reference.json
    python3 bench/ipopt/nominal_ocp.py --variant a     # one variant (no JSON written)
    python3 bench/ipopt/nominal_ocp.py --no-strain     # = --variant b
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import casadi as ca
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "casadi"))

from youbot_model import EX, EY, THETA_BOUNDS, U_BOUNDS, YoubotGlassModel  # noqa: E402

DEFAULT_OUT = os.path.join(HERE, "nominal_reference.json")
BUILD_DIR = os.path.join(HERE, "build")

# --- problem data (docs/model.md, docs/problems.md) ----------------------------
N_INTERVALS = 10
RK4_STEPS = 10
T_BOUNDS = (0.05, 10.0)
T_GUESS = 1.0
K_L = 20.0
THETA0 = (0.0, 0.0, 0.5)
THETAT = (np.pi / 2, 0.0, np.pi / 2)
TAU_CASE = 45e3    # Pa, the case study
TAU_TABLE = 45e6   # Pa, Table I ("table" scenario)

VARIANTS = {
    "a": {"strain": True, "tau": TAU_CASE,
          "description": "with strain constraints, tau = 45 kPa (case study)"},
    "b": {"strain": False, "tau": TAU_CASE,
          "description": "without strain constraints (--no-strain)"},
    "c": {"strain": True, "tau": TAU_TABLE,
          "description": "table scenario: with strain constraints, tau = 45 MPa"},
}

IPOPT_OPTIONS = {
    "ipopt.tol": 1e-10,
    "ipopt.acceptable_iter": 0,   # acceptable termination off
    "ipopt.print_level": 0,
    "print_time": False,
    "record_time": True,          # t_wall_total / t_proc_total in stats()
}


# --- model pieces ---------------------------------------------------------------

def build_model_functions(model: YoubotGlassModel):
    """CasADi Functions (SX) on top of the imported model.

    ``ode(s, v) = f(s, 0) + G v``; ``strain(s) = (Mx/S₁, Fy/A₁, My/S₂, Fx/A₂)``
    (signed, Pa); ``sigma(s) = (σx, σy)`` from the model.
    """
    s = model.s
    v = ca.SX.sym("v", 3)
    f0 = ca.substitute(model.f_expr, model.w, ca.SX.zeros(3))
    ode = ca.Function("ode", [s, v], [f0 + ca.vertcat(ca.SX.zeros(6), v)], {"cse": True})

    p = model.params
    ex_g, ey_g = model.S123 @ EX, model.S123 @ EY
    Mx, My = ca.dot(model.M, ex_g), ca.dot(model.M, ey_g)
    Fx, Fy = ca.dot(model.F, ex_g), ca.dot(model.F, ey_g)
    c2, cxp, cyp = p["c2"], p["cxp"], p["cyp"]
    A1, S1 = cxp * c2, cxp * c2**2 / 6
    A2, S2 = cyp * c2, cyp * c2**2 / 6
    terms = ca.Function("strain_terms", [s], [ca.vertcat(Mx / S1, Fy / A1, My / S2, Fx / A2)],
                        {"cse": True})
    return {"ode": ode, "strain_terms": terms, "sigma": model.functions["sigma"],
            "h": model.functions["h"]}


def strain_pieces(terms, tau):
    """The 8 smooth pieces ``(±a ± b)/τ − 1`` from ``terms = (a_x, b_x, a_y, b_y)``."""
    out = []
    for a, b in ((terms[0], terms[1]), (terms[2], terms[3])):
        for sa, sb in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
            out.append((sa * a + sb * b) / tau - 1.0)
    return ca.vertcat(*out)


def rk4_interval(ode, n_steps, dtau, sym=ca.MX):
    """Φ(s, v, T): ``n_steps`` RK4 steps of size ``dtau`` for ds/dτ = T·ode(s, v).

    With ``sym=ca.MX`` (used in the NLP) the steps are an MX graph of calls to
    the SX Function ``ode`` (the model); with ``sym=ca.SX`` everything is
    inlined into one SX Function (used for the fine re-simulation).
    """
    s = sym.sym("s", 9)
    v = sym.sym("v", 3)
    T = sym.sym("T")
    x = s
    for _ in range(n_steps):
        k1 = T * ode(x, v)
        k2 = T * ode(x + 0.5 * dtau * k1, v)
        k3 = T * ode(x + 0.5 * dtau * k2, v)
        k4 = T * ode(x + dtau * k3, v)
        x = x + (dtau / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
    opts = {"cse": True} if sym is ca.SX else {}
    return ca.Function("Phi", [s, v, T], [x], ["s", "v", "T"], ["s_next"], opts)


def boundary_states(fns, theta0=THETA0, thetaT=THETAT):
    """``s_0``, ``s_N`` at rest with the gravity-holding torques ``u = −h(θ, 0)``."""
    out = []
    for theta in (theta0, thetaT):
        st = np.concatenate([theta, np.zeros(6)])
        st[6:] = -np.asarray(fns["h"](st)).ravel()
        out.append(st)
    return out


# --- the NLP -----------------------------------------------------------------------

class NominalOCP:
    """The NLP of OCP (7) and its IPOPT solver (built once)."""

    def __init__(self, strain=True, tau=TAU_CASE, n_intervals=N_INTERVALS, rk4_steps=RK4_STEPS,
                 model=None, h_mode="jtimes", expand=False, ipopt_options=None):
        self.strain, self.tau, self.N, self.M = strain, tau, n_intervals, rk4_steps
        t0 = time.perf_counter()
        if model is None:
            model = YoubotGlassModel(h_mode=h_mode)
        self.model = model
        self.fns = build_model_functions(model)
        N = n_intervals
        self.dtau = 1.0 / (N * rk4_steps)
        self.Phi = rk4_interval(self.fns["ode"], rk4_steps, self.dtau)

        st = ca.SX.sym("s", 9)
        self.strain_fun = ca.Function(
            "strain_g", [st], [strain_pieces(self.fns["strain_terms"](st), tau)], {"cse": True})

        # decision variables
        S = [ca.MX.sym(f"s{k}", 9) for k in range(N + 1)]
        V = [ca.MX.sym(f"v{k}", 3) for k in range(N)]
        T = ca.MX.sym("T")
        xs, g = [], []
        for k in range(N):
            xs += [S[k], V[k]]
            g.append(self.Phi(S[k], V[k], T) - S[k + 1])
            if strain and 1 <= k + 1 <= N - 1:
                g.append(self.strain_fun(S[k + 1]))
        xs += [S[N], T]
        x = ca.vertcat(*xs)
        g = ca.vertcat(*g)
        self.nx, self.ng = x.shape[0], g.shape[0]
        self.set_poses(THETA0, THETAT)
        self.lbg = np.zeros(self.ng)
        self.ubg = np.zeros(self.ng)
        # strain rows: -inf <= g <= 0
        row = 0
        for k in range(N):
            row += 9
            if strain and 1 <= k + 1 <= N - 1:
                self.lbg[row:row + 8] = -np.inf
                row += 8

        opts = dict(IPOPT_OPTIONS)
        if ipopt_options:
            opts.update(ipopt_options)
        if expand:
            opts["expand"] = True
        self.solver = ca.nlpsol("nominal_ocp", "ipopt", {"x": x, "f": T, "g": g}, opts)
        self.build_seconds = time.perf_counter() - t0

    def set_poses(self, theta0, thetaT):
        """The boundary poses θ(0), θ(T), at rest with gravity-holding torques:
        they enter through the variable bounds and the guess only, so one
        (compiled) solver serves every pose pair."""
        self.s0, self.sN = boundary_states(self.fns, theta0, thetaT)
        N = self.N
        lbx, ubx, x0 = [], [], []
        th_lo, th_hi = [b[0] for b in THETA_BOUNDS], [b[1] for b in THETA_BOUNDS]
        u_lo, u_hi = [b[0] for b in U_BOUNDS], [b[1] for b in U_BOUNDS]
        free_lo, free_hi = [-np.inf] * 3, [np.inf] * 3
        u0, uT = self.s0[6:], self.sN[6:]
        th0, thT = np.array(theta0), np.array(thetaT)
        v_guess = (uT - u0) / T_GUESS
        for k in range(N + 1):
            if k == 0:
                lbx += list(self.s0); ubx += list(self.s0)
            elif k == N:
                lbx += list(self.sN); ubx += list(self.sN)
            else:
                lbx += th_lo + free_lo + u_lo
                ubx += th_hi + free_hi + u_hi
            a = k / N
            x0 += list((1 - a) * th0 + a * thT) + [0.0] * 3 + list((1 - a) * u0 + a * uT)
            if k < N:
                lbx += [-K_L] * 3; ubx += [K_L] * 3
                x0 += list(v_guess)
        lbx.append(T_BOUNDS[0]); ubx.append(T_BOUNDS[1]); x0.append(T_GUESS)
        self.lbx, self.ubx, self.x0 = (np.array(z, dtype=float) for z in (lbx, ubx, x0))

    # -- layout helpers ------------------------------------------------------------
    def unpack(self, x):
        """(S [N+1, 9], V [N, 3], T) from the decision vector."""
        x = np.asarray(x, dtype=float).ravel()
        N = self.N
        S, V = np.zeros((N + 1, 9)), np.zeros((N, 3))
        i = 0
        for k in range(N + 1):
            S[k] = x[i:i + 9]; i += 9
            if k < N:
                V[k] = x[i:i + 3]; i += 3
        return S, V, float(x[i])

    def guess(self, t0=T_GUESS):
        """The prescribed initial guess with T = t0 and v = (u(T) − u(0)) / t0:
        Vitrum's guess for a scenario with ``initial_time = t0``."""
        x0 = self.x0.copy()
        x0[-1] = t0
        for k in range(self.N):
            v = slice(12 * k + 9, 12 * k + 12)
            x0[v] = self.x0[v] * T_GUESS / t0
        return x0

    def solve(self, x0=None):
        x0 = self.x0 if x0 is None else x0
        t0 = time.perf_counter()
        sol = self.solver(x0=x0, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
        wall = time.perf_counter() - t0
        return sol, self.solver.stats(), wall

    # -- checks ---------------------------------------------------------------------
    def violations(self, sol):
        """Max bound / constraint violation and the KKT stationarity at ``sol``.

        Computed in the unscaled problem from the returned primal-dual point
        (IPOPT's own final ``inf_pr`` / ``inf_du`` are reported from
        ``stats()['iterations']`` too).
        """
        x = np.asarray(sol["x"]).ravel()
        g = np.asarray(sol["g"]).ravel()
        viol_g = float(np.max(np.concatenate([self.lbg - g, g - self.ubg, [0.0]])))
        viol_x = float(np.max(np.concatenate([self.lbx - x, x - self.ubx, [0.0]])))
        lam_g = np.asarray(sol["lam_g"]).ravel()
        lam_x = np.asarray(sol["lam_x"]).ravel()
        # ∇f + Jgᵀλg + λx = 0 (CasADi's sign convention)
        xs = ca.MX.sym("x", self.nx)
        jac = ca.Function("jg", [xs], [ca.jacobian(self.solver_g(xs), xs)])
        J = np.asarray(jac(x))
        grad_f = np.zeros(self.nx); grad_f[-1] = 1.0
        stat = grad_f + J.T @ lam_g + lam_x
        # complementarity of the inequality rows (strain pieces): λ·g
        ineq = np.isinf(self.lbg)
        comp = float(np.max(np.abs(lam_g[ineq] * g[ineq]))) if np.any(ineq) else 0.0
        return {"max_constraint_violation": max(viol_g, viol_x),
                "max_eq_constraint_violation": float(np.max(np.abs(g[~ineq]))),
                "max_stationarity": float(np.max(np.abs(stat))),
                "max_complementarity": comp}

    def solver_g(self, x):
        """The constraint vector g(x) (same expression as in the NLP)."""
        S, V, T = self._split_sym(x)
        g = []
        for k in range(self.N):
            g.append(self.Phi(S[k], V[k], T) - S[k + 1])
            if self.strain and 1 <= k + 1 <= self.N - 1:
                g.append(self.strain_fun(S[k + 1]))
        return ca.vertcat(*g)

    def _split_sym(self, x):
        S, V, i = [], [], 0
        for k in range(self.N + 1):
            S.append(x[i:i + 9]); i += 9
            if k < self.N:
                V.append(x[i:i + 3]); i += 3
        return S, V, x[i]

    def resimulate(self, S, V, T, substeps=100):
        """Fine re-simulation of the solution: ``substeps`` RK4 steps per interval.

        Two trajectories: (i) per interval, restarted from each node s_k (what the
        multiple-shooting solution claims between nodes), (ii) one continuous
        simulation from s_0 with the optimal v (the open-loop trajectory).
        Returns the strain maxima along (i) and the integration gaps.
        """
        N = self.N
        fine = rk4_interval(self.fns["ode"], 1, 1.0 / (N * substeps), sym=ca.SX)
        sig = self.fns["sigma"]
        t_grid, sx_all, sy_all = [], [], []
        node_gap = 0.0
        for k in range(N):
            x = S[k].copy()
            for j in range(substeps + (1 if k == N - 1 else 0)):
                if j > 0:
                    x = np.asarray(fine(x, V[k], T)).ravel()
                sx, sy = (float(z) for z in sig(x))
                t_grid.append(T * (k + j / substeps) / N)
                sx_all.append(sx); sy_all.append(sy)
            if k < N - 1:
                x = np.asarray(fine(x, V[k], T)).ravel()
                node_gap = max(node_gap, float(np.max(np.abs(x - S[k + 1]))))
            else:
                node_gap = max(node_gap, float(np.max(np.abs(x - S[N]))))
        # continuous simulation from s_0
        x = S[0].copy()
        sx_c, sy_c = [], []
        for k in range(N):
            for j in range(substeps):
                sx, sy = (float(z) for z in sig(x))
                sx_c.append(sx); sy_c.append(sy)
                x = np.asarray(fine(x, V[k], T)).ravel()
        sx_c.append(float(sig(x)[0])); sy_c.append(float(sig(x)[1]))
        end_gap = float(np.max(np.abs(x - S[N])))
        sx_all, sy_all = np.array(sx_all), np.array(sy_all)
        ix, iy = int(np.argmax(sx_all)), int(np.argmax(sy_all))
        return {
            "substeps_per_interval": substeps,
            "max_sigma_x": float(sx_all[ix]), "t_max_sigma_x": t_grid[ix],
            "max_sigma_y": float(sy_all[iy]), "t_max_sigma_y": t_grid[iy],
            "max_sigma_x_continuous": float(np.max(sx_c)),
            "max_sigma_y_continuous": float(np.max(sy_c)),
            "max_node_gap_fine_vs_transcription": node_gap,
            "end_state_gap_continuous": end_gap,
        }


def compiled_solver(ocp, build_dir=BUILD_DIR, cc="gcc", flags=("-O1",), verbose=True):
    """The same NLP with its functions code-generated and compiled.

    ``solver.generate_dependencies`` writes C for the NLP functions (f, g, their
    derivatives, the exact Hessian of the Lagrangian), which is compiled into
    a shared library and loaded with ``nlpsol(..., "ipopt", "x.so")``. The
    library is cached in ``build_dir`` under a hash of the C source. The
    compile of the ~12 MB of C takes several minutes with gcc -O1.
    """
    import hashlib
    import subprocess
    os.makedirs(build_dir, exist_ok=True)
    tag = f"nominal_{'strain' if ocp.strain else 'nostrain'}"
    c_file = os.path.join(build_dir, tag + ".c")
    cwd = os.getcwd()
    try:
        os.chdir(build_dir)
        ocp.solver.generate_dependencies(tag + ".c")
    finally:
        os.chdir(cwd)
    with open(c_file, "rb") as fh:
        digest = hashlib.sha256(fh.read() + " ".join([cc, *flags]).encode()).hexdigest()[:16]
    so_file = os.path.join(build_dir, f"{tag}_{digest}.so")
    compile_seconds = 0.0
    if not os.path.exists(so_file):
        if verbose:
            print(f"compiling {os.path.relpath(c_file)} ({os.path.getsize(c_file) / 1e6:.1f} MB) "
                  f"with {cc} {' '.join(flags)} ...", file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        subprocess.run([cc, *flags, "-fPIC", "-shared", c_file, "-o", so_file + ".tmp", "-lm"],
                       check=True)
        os.replace(so_file + ".tmp", so_file)
        compile_seconds = time.perf_counter() - t0
    solver = ca.nlpsol("nominal_ocp_compiled", "ipopt", so_file, dict(IPOPT_OPTIONS))
    return solver, compile_seconds


def node_sigmas(ocp, S):
    out = np.array([[float(z) for z in ocp.fns["sigma"](S[k])] for k in range(S.shape[0])])
    return out[:, 0], out[:, 1]


def run_variant(name, model=None, verbose=True, substeps=100):
    cfg = VARIANTS[name]
    ocp = NominalOCP(strain=cfg["strain"], tau=cfg["tau"], model=model)
    sol, stats, wall = ocp.solve()
    S, V, T = ocp.unpack(sol["x"])
    sx, sy = node_sigmas(ocp, S)
    viol = ocp.violations(sol)
    it = stats["iterations"]
    fine = ocp.resimulate(S, V, T, substeps=substeps)
    n_active = None
    if cfg["strain"]:
        g = np.asarray(sol["g"]).ravel()
        ineq = np.isinf(ocp.lbg)
        lam = np.asarray(sol["lam_g"]).ravel()[ineq]
        n_active = int(np.sum(g[ineq] > -1e-6))
        max_lam = float(np.max(lam))
    res = {
        "description": cfg["description"],
        "strain_constraints": cfg["strain"],
        "tau_Pa": cfg["tau"],
        "T_star": T,
        "status": stats["return_status"],
        "success": bool(stats["success"]),
        "iterations": int(stats["iter_count"]),
        "ipopt_inf_pr": float(it["inf_pr"][-1]),
        "ipopt_inf_du": float(it["inf_du"][-1]),
        **viol,
        "max_node_sigma_x": float(np.max(sx)),
        "max_node_sigma_y": float(np.max(sy)),
        "max_interior_node_sigma_x": float(np.max(sx[1:-1])),
        "max_interior_node_sigma_y": float(np.max(sy[1:-1])),
        "active_strain_pieces": n_active,
        "between_nodes": fine,
        "s": S.tolist(),
        "v": V.tolist(),
        "_wall": wall,
        "_t_wall_total": float(stats.get("t_wall_total", float("nan"))),
        "_build": ocp.build_seconds,
    }
    if cfg["strain"]:
        res["max_strain_multiplier"] = max_lam
    if verbose:
        print(f"variant {name} ({cfg['description']})")
        print(f"  T* = {T:.12f} s   status = {res['status']}   iterations = {res['iterations']}"
              f"   solve = {wall:.3f} s (t_wall_total {res['_t_wall_total']:.3f} s,"
              f" build {ocp.build_seconds:.2f} s)")
        print(f"  constraint violation = {res['max_constraint_violation']:.2e}, "
              f"stationarity = {res['max_stationarity']:.2e}, IPOPT inf_pr = {res['ipopt_inf_pr']:.2e},"
              f" inf_du = {res['ipopt_inf_du']:.2e}")
        print(f"  nodes: max σx = {res['max_node_sigma_x']:.3f} Pa, max σy = {res['max_node_sigma_y']:.3f} Pa"
              + (f", active strain pieces = {n_active}, max multiplier = {max_lam:.3e}"
                 if cfg["strain"] else ""))
        print(f"  between nodes ({substeps} RK4 substeps/interval): max σx = {fine['max_sigma_x']:.3f} Pa"
              f" (t = {fine['t_max_sigma_x']:.4f} s), max σy = {fine['max_sigma_y']:.3f} Pa;"
              f" overshoot of τ: σx {fine['max_sigma_x'] / cfg['tau'] - 1:+.4%}")
        print(f"  node gap fine vs 10-step RK4 = {fine['max_node_gap_fine_vs_transcription']:.2e},"
              f" continuous re-simulation end gap = {fine['end_state_gap_continuous']:.2e}")
    return res


def dump(results) -> str:
    """JSON text; floats via repr (full precision), one key (and one row of
    ``s`` / ``v``) per line."""
    def value(k, v):
        if k in ("s", "v"):
            return "[\n" + ",\n".join("      " + json.dumps(row) for row in v) + "\n    ]"
        return json.dumps(v)
    blocks = []
    for name, r in results.items():
        lines = [f"    {json.dumps(k)}: {value(k, v)}" for k, v in r.items()
                 if not k.startswith("_")]
        blocks.append(f"  {json.dumps(name)}: {{\n" + ",\n".join(lines) + "\n  }")
    return "{\n" + ",\n".join(blocks) + "\n}\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--variant", choices=sorted(VARIANTS), action="append")
    ap.add_argument("--no-strain", action="store_true", help="only variant b")
    ap.add_argument("--out", default=DEFAULT_OUT)
    ap.add_argument("--substeps", type=int, default=100)
    args = ap.parse_args()
    names = args.variant or (["b"] if args.no_strain else sorted(VARIANTS))
    model = YoubotGlassModel(h_mode="jtimes")
    results = {n: run_variant(n, model=model, substeps=args.substeps) for n in names}
    if names == sorted(VARIANTS):
        header = {"_meta": {
            "problem": "nominal time-optimal OCP (7), docs/problems.md; transcription in bench/ipopt/nominal_ocp.py",
            "N": N_INTERVALS, "rk4_steps_per_interval": RK4_STEPS, "T_bounds": list(T_BOUNDS),
            "k_L": K_L, "theta0": list(THETA0), "thetaT": list(THETAT),
            "casadi": ca.__version__, "solver": "ipopt, exact Hessian, tol 1e-10, acceptable_iter 0",
            "x_layout": "s_0, v_0, s_1, v_1, ..., s_{N-1}, v_{N-1}, s_N, T",
            "note": ("T_star is the KKT point IPOPT reaches from the prescribed initial guess. "
                     "The OCP has many local minima within ~0.3 % of each other (see README.md); "
                     "compare T* only together with the solution nodes s, v. IPOPT relaxes the bounds "
                     "by bound_relax_factor = 1e-8 (relative), so |v| may exceed k_L by ~2e-7."),
        }}
        with open(args.out, "w") as fh:
            fh.write(dump({**header, **results}))
        print(f"wrote {os.path.relpath(args.out)}")


if __name__ == "__main__":
    main()
