#!/usr/bin/env python3
"""IPOPT (CasADi-generated C) on the nominal OCP from several guesses of T.

The guess for T₀ is ``NominalOCP.guess(T₀)``, the one Vitrum makes for the
scenario with ``initial_time = T₀``. One JSON line per solve::

    {"variant": "a", "T0": 0.5, "status": ..., "iterations": ..., "T_star": ..., "seconds": ...}

With ``--pairs FILE`` (JSON lines ``{"pair": i, "theta0": [...], "thetaT": [...]}``)
it solves each pose pair instead of the case study's (variant a unless
``--variant`` says otherwise), and each line also has ``"pair": i``.

Usage::

    python3 bench/ipopt/multistart.py --variant a --t0 0.5 --t0 1.0 ...
    python3 bench/ipopt/multistart.py --pairs pairs.jsonl --t0 1.0 --t0 1.4142135623730951
"""

from __future__ import annotations

import argparse
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import nominal_ocp as no  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variant", action="append", choices=sorted(no.VARIANTS))
    ap.add_argument("--t0", action="append", type=float, required=True)
    ap.add_argument("--pairs", help="JSON lines of pose pairs {pair, theta0, thetaT}")
    args = ap.parse_args()
    pairs = [json.loads(line) for line in open(args.pairs)] if args.pairs else [None]
    model = no.YoubotGlassModel(h_mode="jtimes")
    for name in args.variant or (["a"] if args.pairs else ["a", "b"]):
        cfg = no.VARIANTS[name]
        ocp = no.NominalOCP(strain=cfg["strain"], tau=cfg["tau"], model=model)
        ocp.solver, _ = no.compiled_solver(ocp, verbose=False)
        for pair in pairs:
            where = {}
            if pair is not None:
                ocp.set_poses(pair["theta0"], pair["thetaT"])
                where = {"pair": pair["pair"]}
            for t0 in args.t0:
                sol, stats, wall = ocp.solve(ocp.guess(t0))
                _, _, t_star = ocp.unpack(sol["x"])
                print(json.dumps({"variant": name, **where, "T0": t0,
                                  "status": stats["return_status"],
                                  "iterations": int(stats["iter_count"]), "T_star": t_star,
                                  "seconds": wall}), flush=True)


if __name__ == "__main__":
    main()
