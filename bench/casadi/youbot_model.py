#!/usr/bin/env python3
"""Independent CasADi reference model of the KUKA youBot arm + glass plate.

This is a literal transcription of docs/model.md (the authoritative statement of
the model), written without looking at the Rust implementation. It serves as a
numeric cross-check of the Rust model compiler (see ``reference_values.py``)
and as a performance baseline (see ``codegen_bench.py``).

Notation (all SI units)
-----------------------
State ``s = (θ, θ̇, u) ∈ R⁹``, disturbance ``w ∈ R³``.

* Rotations ``S1 = Rz(θ1)``, ``S2 = Rx(θ2)``, ``S3 = Ry(θ3)``,
  ``S12 = S1 S2``, ``S123 = S1 S2 S3``; ``ez`` points up.
* Centres of gravity ``R1 = (h1/2) ez``, ``R2 = h1 ez + (l1/2) S12 ey``,
  ``R3 = h1 ez + (l1 + l2/2) S12 ey``.
* Body-frame angular velocities from ``ω̂ = Rᵀ Ṙ`` of the frames
  ``S1`` (link 1), ``S12`` (link 2), ``S123`` (gripper and plate).
* Plate = rigid box extending the arm: point ``R̂(θ, r) = R3 + S123 (r1, l2/2 + r2, r3)``,
  ``r ∈ [−c3/2, c3/2] × [0, c1] × [−c2/2, c2/2]``, mass ``m̄ = ρ c1 c2 c3``,
  centroid ``R3 + S123 (0, l2/2 + c1/2, 0)``,
  inertia ``(m̄/12) diag(c1²+c2², c2²+c3², c1²+c3²)`` in gripper axes.
* ``Ek = ½ Σ (mᵢ ‖Ṙᵢ‖² + ωᵢᵀ Jᵢ ωᵢ)``, ``Ep = g Σ mᵢ Rᵢ·ez``, ``L = Ek − Ep``.
* ``Γ = ∇²_{θ̇θ̇} L``, ``h = ∇_θ L − (∂(∇_θ̇ L)/∂θ) θ̇``, ``θ̈ = Γ⁻¹ (h + u)``.
* ``f(s, w) = (θ̇ + w, θ̈, 0)``, ``A = ∂f/∂s``.
* ``a(s, r) = d²/dt² R̂(θ, r) + g ez``; ``F = ρ ∫ a dr``,
  ``M = ρ ∫ (R̂ − R̂₀) × a dr`` with ``R̂₀ = R̂(θ, 0)``, both by tensor
  Gauss–Legendre quadrature (exact: the integrands are quadratic in r).
* ``σx = |M·S123ex|/S₁ + |F·S123ey|/A₁``, ``σy = |M·S123ey|/S₂ + |F·S123ex|/A₂``.

Run ``python3 bench/casadi/youbot_model.py`` to print and assert the sanity
values of docs/model.md and a few structural self-checks.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

# ---------------------------------------------------------------------------
# Parameters (Table I of the paper, SI units; J in kg·m² = kg·cm² × 1e-4)
# ---------------------------------------------------------------------------

PARAMS = {
    "g": 9.81,
    "m1": 1.39,
    "m2": 1.318,
    "m3": 0.687,
    "l1": 0.155,
    "l2": 0.135,
    "h1": 0.147,
    "cxp": 0.02,   # c_x'
    "cyp": 0.008,  # c_y'
    "c1": 0.7,
    "c2": 0.1,
    "c3": 0.002,
    "rho": 2500.0,
    "J1": (29.525e-4, 60.091e-4, 58.821e-4),
    "J2": (31.145e-4, 5.483e-4, 31.631e-4),
    "J3": (1.934e-4, 1.602e-4, 0.689e-4),
}

#: State bounds used for random test states (θ, θ̇, u) and w.
THETA_BOUNDS = ((-2.95, 2.95), (-1.13, 1.57), (-2.88, 2.88))
THETA_DOT_BOUNDS = ((-3.0, 3.0),) * 3
U_BOUNDS = ((-10.0, 10.0), (-10.0, 10.0), (-1.0, 1.0))
W_BOUNDS = ((-0.5, 0.5),) * 3

EX = ca.DM([1.0, 0.0, 0.0])
EY = ca.DM([0.0, 1.0, 0.0])
EZ = ca.DM([0.0, 0.0, 1.0])


# ---------------------------------------------------------------------------
# Elementary building blocks
# ---------------------------------------------------------------------------

def rot_x(a):
    """Right-handed rotation about x: [[1,0,0],[0,c,−s],[0,s,c]]."""
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, -s), ca.horzcat(0, s, c))


def rot_y(a):
    """Right-handed rotation about y: [[c,0,s],[0,1,0],[−s,0,c]]."""
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, 0, s), ca.horzcat(0, 1, 0), ca.horzcat(-s, 0, c))


def rot_z(a):
    """Right-handed rotation about z: [[c,−s,0],[s,c,0],[0,0,1]]."""
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def time_derivative(expr, q, qdot):
    """d/dt expr(q(t)) = (∂ expr/∂q) q̇ by the chain rule (works for matrices).

    ``ca.vec``/``ca.reshape`` are both column-major, so the round trip keeps the
    matrix layout.
    """
    n, m = expr.shape
    d = ca.jtimes(ca.vec(expr), q, qdot)
    return ca.reshape(d, n, m)


def body_angular_velocity(R, q, qdot):
    """Body-frame angular velocity ω of the frame R(q): ω̂ = Rᵀ Ṙ, ω = vee(ω̂).

    vee([[0,−ω3,ω2],[ω3,0,−ω1],[−ω2,ω1,0]]) = (ω1, ω2, ω3); the entries are read
    from the lower/upper triangle as (ω̂₃₂, ω̂₁₃, ω̂₂₁).
    """
    W = R.T @ time_derivative(R, q, qdot)
    return ca.vertcat(W[2, 1], W[0, 2], W[1, 0])


def gauss_legendre_box(bounds, n=3):
    """Tensor Gauss–Legendre rule on a box.

    Returns (nodes, weights) with nodes of shape (n³, 3) and weights summing to
    the box volume. An n-point rule is exact for polynomials of degree 2n−1 in
    each coordinate (n = 3 → degree 5; the load integrands have degree ≤ 2).
    """
    xi, wi = np.polynomial.legendre.leggauss(n)
    axes = []
    for lo, hi in bounds:
        half, mid = 0.5 * (hi - lo), 0.5 * (hi + lo)
        axes.append((mid + half * xi, half * wi))
    nodes, weights = [], []
    for x0, w0 in zip(*axes[0]):
        for x1, w1 in zip(*axes[1]):
            for x2, w2 in zip(*axes[2]):
                nodes.append((x0, x1, x2))
                weights.append(w0 * w1 * w2)
    return np.array(nodes), np.array(weights)


# ---------------------------------------------------------------------------
# The model
# ---------------------------------------------------------------------------

@dataclass
class YoubotGlassModel:
    """Symbolic (SX) youBot + glass plate model and its CasADi Functions.

    Attributes hold the SX symbols (``s``, ``w``, ``theta``, ``theta_dot``,
    ``u``) and the CasADi Functions built from them (see ``functions``).

    ``quad_points``: Gauss–Legendre points per axis for the load integrals
    (3 is exact). ``h_mode``: ``"jacobian"`` (literal: form ∂(∇_θ̇ L)/∂θ, then
    multiply by θ̇) or ``"jtimes"`` (the same product as a directional
    derivative; used only for the performance comparison).
    """

    params: dict = field(default_factory=lambda: dict(PARAMS))
    quad_points: int = 3
    h_mode: str = "jacobian"

    def __post_init__(self):
        p = self.params
        g = p["g"]

        # --- symbols ------------------------------------------------------
        th = ca.SX.sym("theta", 3)
        thd = ca.SX.sym("theta_dot", 3)
        u = ca.SX.sym("u", 3)
        w = ca.SX.sym("w", 3)
        s = ca.vertcat(th, thd, u)
        thdd = ca.SX.sym("theta_ddot", 3)  # placeholder, replaced by the dynamics
        self.theta, self.theta_dot, self.u, self.w, self.s = th, thd, u, w, s

        # --- kinematics ---------------------------------------------------
        S1 = rot_z(th[0])
        S2 = rot_x(th[1])
        S3 = rot_y(th[2])
        S12 = S1 @ S2
        S123 = S12 @ S3
        self.S123 = S123

        h1, l1, l2 = p["h1"], p["l1"], p["l2"]
        R1 = (h1 / 2) * EZ
        R2 = h1 * EZ + (l1 / 2) * (S12 @ EY)
        R3 = h1 * EZ + (l1 + l2 / 2) * (S12 @ EY)

        # --- plate geometry (one box, everything derived from it) ---------
        c1, c2, c3, rho = p["c1"], p["c2"], p["c3"], p["rho"]
        m_plate = rho * c1 * c2 * c3
        plate_box = ((-c3 / 2, c3 / 2), (0.0, c1), (-c2 / 2, c2 / 2))

        def plate_point(r):
            """R̂(θ, r) = R3 + S123 (r1, l2/2 + r2, r3)."""
            return R3 + S123 @ ca.vertcat(r[0], l2 / 2 + r[1], r[2])

        R_plate = R3 + S123 @ ca.vertcat(0, l2 / 2 + c1 / 2, 0)  # centroid
        J_plate = (m_plate / 12) * np.array(
            [c1**2 + c2**2, c2**2 + c3**2, c1**2 + c3**2])
        self.m_plate = m_plate

        # --- bodies: (mass, centre, frame, body-frame inertia diagonal) ---
        bodies = [
            (p["m1"], R1, S1, np.array(p["J1"])),
            (p["m2"], R2, S12, np.array(p["J2"])),
            (p["m3"], R3, S123, np.array(p["J3"])),
            (m_plate, R_plate, S123, J_plate),
        ]

        # --- energies -----------------------------------------------------
        Ek = 0
        Ep = 0
        self.omegas = []
        for m, R, frame, Jdiag in bodies:
            Rdot = time_derivative(R, th, thd)
            om = body_angular_velocity(frame, th, thd)
            self.omegas.append(om)
            Ek += 0.5 * (m * ca.dot(Rdot, Rdot) + ca.dot(om, ca.diag(ca.DM(Jdiag)) @ om))
            Ep += g * m * ca.dot(R, EZ)
        L = Ek - Ep
        self.Ek, self.Ep, self.L = Ek, Ep, L

        # --- Euler–Lagrange -----------------------------------------------
        grad_thd = ca.gradient(L, thd)                 # ∇_θ̇ L
        Gamma = ca.jacobian(grad_thd, thd)             # ∇²_θ̇θ̇ L (symmetric)
        # Rows of jacobian(grad_thd, th) are ∇_θ of the components of ∇_θ̇ L.
        # "jacobian" forms that 3×3 matrix and multiplies by θ̇ (the literal
        # statement); "jtimes" computes the same product (∂(∇_θ̇ L)/∂θ) θ̇ as one
        # forward directional derivative (same maths, fewer operations).
        if self.h_mode == "jacobian":
            coriolis = ca.jacobian(grad_thd, th) @ thd
        elif self.h_mode == "jtimes":
            coriolis = ca.jtimes(grad_thd, th, thd)
        else:
            raise ValueError(f"unknown h_mode {self.h_mode!r}")
        h = ca.gradient(L, th) - coriolis
        # θ̈ = Γ⁻¹ (h + u): symbolic linear solve on SX (codegen-friendly)
        acc = ca.solve(Gamma, h + u)
        self.Gamma, self.h, self.theta_ddot = Gamma, h, acc

        f = ca.vertcat(thd + w, acc, ca.SX.zeros(3))
        A = ca.jacobian(f, s)
        self.f_expr, self.A_expr = f, A

        # --- payload loads --------------------------------------------------
        r = ca.SX.sym("r", 3)
        Rhat = plate_point(r)
        Rhat0 = plate_point(ca.DM.zeros(3))
        q_ext = ca.vertcat(th, thd)
        qdot_ext = ca.vertcat(thd, thdd)
        Rhat_dd = time_derivative(time_derivative(Rhat, th, thd), q_ext, qdot_ext)
        a = ca.substitute(Rhat_dd, thdd, acc) + g * EZ     # non-gravitational accel.
        a_fun = ca.Function("a", [s, r], [a, Rhat - Rhat0])
        self.a_fun = a_fun

        nodes, weights = gauss_legendre_box(plate_box, self.quad_points)
        F = ca.SX.zeros(3)
        M = ca.SX.zeros(3)
        for rk, wk in zip(nodes, weights):
            ak, dk = a_fun(s, ca.DM(rk))
            F += wk * ak
            M += wk * ca.cross(dk, ak)
        F = rho * F
        M = rho * M
        self.F, self.M = F, M

        ex_g = S123 @ EX
        ey_g = S123 @ EY
        Mx, My = ca.dot(M, ex_g), ca.dot(M, ey_g)
        Fx, Fy = ca.dot(F, ex_g), ca.dot(F, ey_g)
        cxp, cyp = p["cxp"], p["cyp"]
        A1, Sx1 = cxp * c2, cxp * c2**2 / 6
        A2, Sx2 = cyp * c2, cyp * c2**2 / 6
        sigma_x = ca.fabs(Mx) / Sx1 + ca.fabs(Fy) / A1   # (5)
        sigma_y = ca.fabs(My) / Sx2 + ca.fabs(Fx) / A2   # (6)
        self.sigma_x, self.sigma_y = sigma_x, sigma_y

        # --- independent Newton–Euler expressions of the loads (self-check) -
        # F = m̄ (c̈ + g ez); M = (c − R̂₀) × F + I α + ω × I ω  (world frame)
        c_dd = time_derivative(time_derivative(R_plate, th, thd), q_ext, qdot_ext)
        om_w = S123 @ self.omegas[3]                       # world-frame ω
        alpha_w = time_derivative(om_w, q_ext, qdot_ext)
        I_w = S123 @ ca.diag(ca.DM(J_plate)) @ S123.T
        F_ne = m_plate * (c_dd + g * EZ)
        M_ne = ca.cross(R_plate - Rhat0, F_ne) + I_w @ alpha_w + ca.cross(om_w, I_w @ om_w)
        F_ne = ca.substitute(F_ne, thdd, acc)
        M_ne = ca.substitute(M_ne, thdd, acc)

        # --- Kane's equations (projected Newton–Euler, self-check of h) -----
        # u_kane = Σ_i (∂Ṙᵢ/∂θ̇)ᵀ mᵢ (R̈ᵢ + g ez) + (∂ωᵢ/∂θ̇)ᵀ (Jᵢ ω̇ᵢ + ωᵢ × Jᵢ ωᵢ)
        # (ωᵢ, ω̇ᵢ body-frame components, Euler's equations). With θ̈ from the
        # dynamics this must give back u. Unlike the power balance, this detects
        # a transposed Coriolis term (θ̇ᵀ(Cᵀ − C)θ̇ = 0 hides it from the power).
        u_kane = ca.SX.zeros(3)
        for (m, R, _frame, Jdiag), om in zip(bodies, self.omegas):
            Rdot = time_derivative(R, th, thd)
            Rdd = time_derivative(Rdot, q_ext, qdot_ext)
            omd = time_derivative(om, q_ext, qdot_ext)
            Jm = ca.diag(ca.DM(Jdiag))
            u_kane += ca.jacobian(Rdot, thd).T @ (m * (Rdd + g * EZ))
            u_kane += ca.jacobian(om, thd).T @ (Jm @ omd + ca.cross(om, Jm @ om))
        u_kane = ca.substitute(u_kane, thdd, acc)

        # --- CasADi Functions ---------------------------------------------
        opts = {"cse": True}
        self.functions = {
            "f": ca.Function("f", [s, w], [f], ["s", "w"], ["f"], opts),
            "f_jac": ca.Function("f_jac", [s, w], [f, A], ["s", "w"], ["f", "A"], opts),
            "gamma": ca.Function("gamma", [s], [Gamma], opts),
            "h": ca.Function("h", [s], [h], opts),
            "energy": ca.Function("energy", [s], [Ek, Ep], opts),
            "loads": ca.Function("loads", [s], [M, F], ["s"], ["M", "F"], opts),
            "sigma": ca.Function("sigma", [s], [sigma_x, sigma_y], opts),
            "loads_newton_euler": ca.Function("loads_ne", [s], [M_ne, F_ne], opts),
            "omegas": ca.Function("omegas", [s], self.omegas, opts),
            "kane": ca.Function("kane", [s], [u_kane], opts),
            "power": ca.Function(
                "power", [s], [ca.jtimes(Ek + Ep, s, ca.vertcat(thd, acc, ca.SX.zeros(3))),
                               ca.dot(thd, u)], opts),
        }

    # ------------------------------------------------------------------
    def evaluate(self, s, w):
        """All reference quantities at numeric (s, w) as plain Python floats."""
        F = self.functions
        s = ca.DM(np.asarray(s, dtype=float))
        w = ca.DM(np.asarray(w, dtype=float))
        f, A = F["f_jac"](s, w)
        M, Fv = F["loads"](s)
        sx, sy = F["sigma"](s)
        Ek, Ep = F["energy"](s)
        tolist = lambda x: [float(v) for v in np.asarray(x).ravel()]
        rows = lambda x: [[float(v) for v in row] for row in np.asarray(x)]
        return {
            "s": tolist(s),
            "w": tolist(w),
            "f": tolist(f),
            "gamma": rows(F["gamma"](s)),
            "h": tolist(F["h"](s)),
            "M": tolist(M),
            "F": tolist(Fv),
            "sigma_x": float(sx),
            "sigma_y": float(sy),
            "jac_s": rows(A),
            "Ek": float(Ek),
            "Ep": float(Ep),
        }


def random_state(rng):
    """One (s, w) drawn uniformly within the bounds of docs/model.md."""
    bounds = THETA_BOUNDS + THETA_DOT_BOUNDS + U_BOUNDS
    s = np.array([rng.uniform(lo, hi) for lo, hi in bounds])
    w = np.array([rng.uniform(lo, hi) for lo, hi in W_BOUNDS])
    return s, w


# ---------------------------------------------------------------------------
# Sanity checks
# ---------------------------------------------------------------------------

def sanity_checks(model: YoubotGlassModel, verbose: bool = True):
    """Assert the sanity values of docs/model.md and structural identities.

    1. At θ = (0, 0, 0.5), θ̇ = 0: −h = (0, 4.699, 0) N·m, σx ≈ 31.6 kPa,
       σy ≈ 2.06 kPa (and θ̈ = 0 with u = −h).
    2. ω of link 1 / link 2 equal the paper's (0,0,θ̇1), (θ̇2, θ̇1 sinθ2, θ̇1 cosθ2);
       ω of the gripper/plate equals Ry(θ3)ᵀ ω2 + (0, θ̇3, 0).
    3. Γ symmetric positive definite at random states.
    4. Power balance d/dt (Ek + Ep) = θ̇ᵀu along the dynamics (sign of h), and
       Kane's equations (projected Newton–Euler) give back u (index convention
       of h: the power balance alone cannot see a transposed Coriolis term).
    5. Quadrature loads equal the Newton–Euler rigid-body loads.
    """
    fn = model.functions
    out = {}

    # 1. sanity values at the start pose
    s0 = np.array([0, 0, 0.5, 0, 0, 0, 0, 0, 0], dtype=float)
    h0 = np.asarray(fn["h"](s0)).ravel()
    hold = -h0
    s_hold = s0.copy()
    s_hold[6:] = hold
    M0, F0 = (np.asarray(x).ravel() for x in fn["loads"](s_hold))
    sx0, sy0 = (float(x) for x in fn["sigma"](s_hold))
    acc_hold = np.asarray(fn["f"](s_hold, np.zeros(3))).ravel()[3:6]
    out.update(hold=hold, M=M0, F=F0, sigma_x=sx0, sigma_y=sy0, acc_hold=acc_hold)
    if verbose:
        print("Sanity at θ = (0, 0, 0.5), θ̇ = 0, u = −h (holding torque):")
        print(f"  −h          = ({hold[0]:.6f}, {hold[1]:.6f}, {hold[2]:.6f}) N·m")
        print(f"  θ̈ (u = −h)  = {acc_hold}")
        print(f"  F           = {F0} N")
        print(f"  M           = {M0} N·m")
        print(f"  σx          = {sx0:.3f} Pa  ({sx0/1e3:.4f} kPa)")
        print(f"  σy          = {sy0:.3f} Pa  ({sy0/1e3:.4f} kPa)")
        print(f"  plate mass  = {model.m_plate:.6f} kg")
    assert np.allclose(hold, [0.0, 4.699, 0.0], atol=1e-3), hold
    assert np.max(np.abs(acc_hold)) < 1e-10, acc_hold
    assert abs(sx0 / 1e3 - 31.6) < 0.05, sx0
    assert abs(sy0 / 1e3 - 2.06) < 0.005, sy0

    rng = np.random.default_rng(1)
    for _ in range(50):
        s, _w = random_state(rng)
        th, thd = s[:3], s[3:6]
        # 2. angular velocities
        om1, om2, om3, om4 = (np.asarray(x).ravel() for x in fn["omegas"](s))
        assert np.allclose(om1, [0, 0, thd[0]], atol=1e-14)
        assert np.allclose(om2, [thd[1], thd[0] * np.sin(th[1]), thd[0] * np.cos(th[1])],
                           atol=1e-14)
        # ω3 = Ry(θ3)ᵀ ω2 + (0, θ̇3, 0); its third component is
        # θ̇2 sinθ3 + θ̇1 cosθ3 cosθ2, not the paper's θ̇2 sinθ3 − θ̇1 cosθ3 sinθ2.
        c3, s3 = np.cos(th[2]), np.sin(th[2])
        om3_expect = [c3 * thd[1] - s3 * thd[0] * np.cos(th[1]),
                      thd[2] + thd[0] * np.sin(th[1]),
                      s3 * thd[1] + c3 * thd[0] * np.cos(th[1])]
        assert np.allclose(om3, om3_expect, atol=1e-14) and np.array_equal(om3, om4)
        # 3. Γ SPD
        G = np.asarray(fn["gamma"](s))
        assert np.allclose(G, G.T, atol=1e-14)
        assert np.min(np.linalg.eigvalsh(G)) > 0
        # 4. power balance
        dE, pw = (float(x) for x in fn["power"](s))
        assert abs(dE - pw) < 1e-9 * max(1.0, abs(pw)), (dE, pw)
        # 4b. Kane's equations reproduce u
        uk = np.asarray(fn["kane"](s)).ravel()
        assert np.allclose(uk, s[6:], rtol=1e-10, atol=1e-10), (uk, s[6:])
        # 5. loads: quadrature vs Newton–Euler
        M, F = (np.asarray(x).ravel() for x in fn["loads"](s))
        Mn, Fn = (np.asarray(x).ravel() for x in fn["loads_newton_euler"](s))
        assert np.allclose(F, Fn, rtol=1e-11, atol=1e-11), (F, Fn)
        assert np.allclose(M, Mn, rtol=1e-11, atol=1e-11), (M, Mn)
    if verbose:
        print("Structural checks (50 random states): ω1, ω2 match the paper, ω3 = Ry(θ3)ᵀω2 + θ̇3 ey;")
        print("  Γ SPD;")
        print("  d/dt(Ek+Ep) = θ̇ᵀu; Kane's equations give back u;")
        print("  quadrature loads = Newton–Euler loads: OK")
    return out


if __name__ == "__main__":
    m = YoubotGlassModel()
    sanity_checks(m)
    for name in ("f", "f_jac"):
        print(f"{name}: {m.functions[name].n_instructions()} SX instructions")
