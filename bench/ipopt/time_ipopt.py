#!/usr/bin/env python3
"""Solve time of the nominal OCP (7) with CasADi + IPOPT (variants a and b).

The NLP and its solver are constructed once, outside the timing. Then the
script times repeated ``solver(...)`` calls from the same initial guess (the
one of ``nominal_ocp.py``) and reports the median over ``--reps`` runs
(default 5), together with IPOPT's own ``t_wall_total`` and the CPU time
spent in the NLP functions (``t_proc_nlp_*``), both from ``solver.stats()``.

Two builds of the same NLP:

* ``vm`` (default): CasADi's virtual machines evaluate the functions (what
  ``nlpsol`` does out of the box, no compiler involved);
* ``codegen`` (``--codegen``): the NLP functions are code-generated, compiled
  with ``gcc -O1`` into a shared library (cached in ``bench/ipopt/build/``; the
  first compile takes several minutes) and loaded by ``nlpsol``.

Output, one line per variant and build::

    variant, T*, iterations, median_solve_seconds

``--json`` prints one JSON object instead (for the Rust-side comparison
script)::

    {"machine": ..., "results": [{"variant": "a", "build": "vm", "T_star": ...,
      "iterations": ..., "status": ..., "median_solve_seconds": ...,
      "min_solve_seconds": ..., "solve_seconds": [...],
      "median_t_wall_total": ..., "median_t_proc_total": ...,
      "median_t_proc_nlp_functions": ..., "construct_seconds": ...,
      "compile_seconds": ...}, ...]}

Usage::

    python3 bench/ipopt/time_ipopt.py [--variant a --variant b] [--reps 5] [--codegen]
        [--initial-time T0] [--json]

``--initial-time`` starts from ``NominalOCP.guess(T0)`` instead of the
prescribed guess (T = 1 s); the JSON records it as ``initial_time``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import nominal_ocp as no  # noqa: E402


def time_solver(solver, ocp, reps, x0):
    walls, totals, procs, cpu_totals = [], [], [], []
    stats = None
    sol = None
    for _ in range(reps):
        t0 = time.perf_counter()
        sol = solver(x0=x0, lbx=ocp.lbx, ubx=ocp.ubx, lbg=ocp.lbg, ubg=ocp.ubg)
        walls.append(time.perf_counter() - t0)
        stats = solver.stats()
        totals.append(float(stats.get("t_wall_total", float("nan"))))
        procs.append(sum(v for k, v in stats.items() if k.startswith("t_proc_nlp_")))
        cpu_totals.append(float(stats.get("t_proc_total", float("nan"))))
    return sol, stats, walls, totals, procs, cpu_totals


def machine():
    cpu = "unknown"
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
            "casadi": no.ca.__version__}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--variant", choices=["a", "b", "c"], action="append")
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--codegen", action="store_true",
                    help="also time the code-generated, compiled NLP")
    ap.add_argument("--only-codegen", action="store_true",
                    help="time only the compiled NLP")
    ap.add_argument("--json", action="store_true", help="machine-readable output")
    ap.add_argument("--initial-time", type=float, default=no.T_GUESS,
                    help="guess of T (NominalOCP.guess; default the prescribed 1 s)")
    args = ap.parse_args()
    if args.reps < 1:
        ap.error("--reps must be >= 1")
    variants = args.variant or ["a", "b"]
    builds = ["codegen"] if args.only_codegen else (["vm", "codegen"] if args.codegen else ["vm"])

    model = no.YoubotGlassModel(h_mode="jtimes")
    results = []
    for name in variants:
        cfg = no.VARIANTS[name]
        ocp = no.NominalOCP(strain=cfg["strain"], tau=cfg["tau"], model=model)
        for build in builds:
            compile_seconds = 0.0
            if build == "vm":
                solver = ocp.solver
            else:
                solver, compile_seconds = no.compiled_solver(ocp, verbose=not args.json)
            sol, stats, walls, totals, procs, cpu_totals = time_solver(
                solver, ocp, args.reps, ocp.guess(args.initial_time))
            _S, _V, T = ocp.unpack(sol["x"])
            r = {
                "variant": name,
                "build": build,
                "T_star": T,
                "iterations": int(stats["iter_count"]),
                "status": stats["return_status"],
                "reps": args.reps,
                "median_solve_seconds": statistics.median(walls),
                "min_solve_seconds": min(walls),
                "solve_seconds": walls,
                "median_t_wall_total": statistics.median(totals),
                "median_t_proc_total": statistics.median(cpu_totals),
                "median_t_proc_nlp_functions": statistics.median(procs),
                "construct_seconds": ocp.build_seconds,
                "compile_seconds": compile_seconds,
                "initial_time": args.initial_time,
            }
            results.append(r)
            if not args.json:
                print(f"{name}, {T:.12f}, {r['iterations']}, {r['median_solve_seconds']:.4f}"
                      f"   # {build}: min {r['min_solve_seconds']:.4f} s, IPOPT t_wall_total"
                      f" median {r['median_t_wall_total']:.4f} s, CPU total median"
                      f" {r['median_t_proc_total']:.4f} s (in NLP functions"
                      f" {r['median_t_proc_nlp_functions']:.4f} s), {r['status']}",
                      flush=True)
    if args.json:
        print(json.dumps({"machine": machine(), "results": results}))


if __name__ == "__main__":
    main()
