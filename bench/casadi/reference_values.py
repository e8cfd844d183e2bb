#!/usr/bin/env python3
"""Write ``reference_values.json``: the CasADi reference model at fixed states.

The states are drawn (seeded, reproducible) uniformly within the bounds of
docs/model.md:

    θ ∈ [−2.95, 2.95] × [−1.13, 1.57] × [−2.88, 2.88],  θ̇ ∈ [−3, 3]³,
    u ∈ [−10, 10] × [−10, 10] × [−1, 1],                w ∈ [−0.5, 0.5]³,

preceded by the start and end poses θ = (0, 0, 0.5), (π/2, 0, π/2) at rest
with their gravity-holding torques u = −h (first two entries). Each entry of the JSON list holds

    s[9], w[3], f[9] = f(s, w), gamma[3][3] = Γ(θ), h[3] = h(θ, θ̇),
    M[3], F[3] (loads about the gripper tip, world frame), sigma_x, sigma_y,
    jac_s[9][9] = ∂f/∂s (row i = ∂f_i/∂s), Ek, Ep

with every number written as a full-precision (round-trip ``repr``) float.

Usage: ``python3 bench/casadi/reference_values.py [--out PATH] [--n N] [--seed S]``
"""

from __future__ import annotations

import argparse
import json
import os

import numpy as np

from youbot_model import YoubotGlassModel, random_state, sanity_checks

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_OUT = os.path.join(HERE, "reference_values.json")


def reference_states(n: int, seed: int, model: YoubotGlassModel):
    """Start and end poses at rest with their holding torques (u = −h, so
    θ̈ = 0), then n−2 seeded random states."""
    states = []
    for theta in ((0.0, 0.0, 0.5), (np.pi / 2, 0.0, np.pi / 2)):
        s = np.concatenate([theta, np.zeros(6)])
        s[6:] = -np.asarray(model.functions["h"](s)).ravel()
        states.append((s, np.zeros(3)))
    rng = np.random.default_rng(seed)
    while len(states) < n:
        states.append(random_state(rng))
    return states


def dump_entries(entries) -> str:
    """JSON text, one key per line (compact, diff-friendly).

    ``json`` writes floats with ``repr``: the shortest string that round-trips
    to the same double, i.e. full precision.
    """
    blocks = []
    for e in entries:
        lines = [f"  {json.dumps(k)}: {json.dumps(v)}" for k, v in e.items()]
        blocks.append(" {\n" + ",\n".join(lines) + "\n }")
    return "[\n" + ",\n".join(blocks) + "\n]\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=DEFAULT_OUT)
    ap.add_argument("--n", type=int, default=20, help="number of states (≤ 20)")
    ap.add_argument("--seed", type=int, default=20240601)
    args = ap.parse_args()

    model = YoubotGlassModel()
    sanity_checks(model, verbose=False)
    entries = [model.evaluate(s, w) for s, w in reference_states(args.n, args.seed, model)]

    # Self-consistency of what is written: f = (θ̇ + w, Γ⁻¹(h + u), 0).
    for e in entries:
        s, w = np.array(e["s"]), np.array(e["w"])
        acc = np.linalg.solve(np.array(e["gamma"]), np.array(e["h"]) + s[6:])
        expect = np.concatenate([s[3:6] + w, acc, np.zeros(3)])
        assert np.allclose(e["f"], expect, rtol=1e-10, atol=1e-10)

    with open(args.out, "w") as fh:
        fh.write(dump_entries(entries))
    print(f"wrote {len(entries)} states to {args.out}")


if __name__ == "__main__":
    main()
