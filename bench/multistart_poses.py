#!/usr/bin/env python3
"""`vitrum nominal --starts K` on random reachable pose pairs of the youBot,
against IPOPT's best of the same starts (run by bench/multistart_poses.sh).

Each pair draws θ(0) and θ(T) uniformly within Table I's joint bounds (seeded),
at rest with the gravity-holding torques, into the case study with the path
constraints at the nodes (the IPOPT transcription's); it is kept if Vitrum
accepts the scenario (torques within their bounds, strain ≤ τ at both ends).
Per pair: Vitrum with K = 1, 2, Kmax starts (rayon's threads) and Kmax on one
thread (RAYON_NUM_THREADS=1); IPOPT (bench/ipopt/multistart.py) from the
same initial times, read from Vitrum's ``starts``. The best known T of a pair
is the lowest T any solved start reached. Prints a row per pair, then the
Markdown tables of bench/README.md; ``--jsonl`` keeps every record.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
THETA = [(-2.95, 2.95), (-1.13, 1.57), (-2.88, 2.88)]  # Table I
WITHIN = 1e-3  # "at the best known T": within 0.1 %


def scenario_text(theta0, thetaT):
    """The case study with these poses and path constraints at the nodes."""
    text = open(os.path.join(ROOT, "models", "youbot_glass.toml")).read()
    text = re.sub(r"(?m)^path_constraints = .*$", 'path_constraints = "nodes"', text)
    for table, theta in (("initial", theta0), ("target", thetaT)):
        text = re.sub(rf"(?s)(\[{table}\]\ntheta = )\[[^\]]*\]", rf"\g<1>{json.dumps(theta)}", text)
    return text


def vitrum_nominal(vitrum, scenario, out, k, threads=None):
    """nominal.json of ``vitrum nominal --starts k`` (None: scenario rejected)."""
    env = dict(os.environ)
    if threads:
        env["RAYON_NUM_THREADS"] = str(threads)
    path = os.path.join(out, "nominal.json")
    if os.path.exists(path):
        os.remove(path)
    run = subprocess.run([vitrum, "nominal", "--scenario", scenario, "--starts", str(k),
                          "--out", out], capture_output=True, text=True, env=env)
    if not os.path.exists(path):
        if ": error: " not in run.stderr:
            sys.exit(f"vitrum nominal failed:\n{run.stderr}")
        return None
    return json.load(open(path))


def draw_pairs(vitrum, work, n, seed, kmax):
    """n kept pairs, each with its Vitrum runs."""
    rng = random.Random(seed)
    scenario = os.path.join(work, "scenario.toml")
    out = os.path.join(work, "out")
    pairs, drawn = [], 0
    while len(pairs) < n:
        drawn += 1
        theta0, thetaT = ([rng.uniform(lo, hi) for lo, hi in THETA] for _ in range(2))
        with open(scenario, "w") as fh:
            fh.write(scenario_text(theta0, thetaT))
        first = vitrum_nominal(vitrum, scenario, out, 1)
        if first is None:
            continue
        runs = {"1": first}
        for k in sorted({2, kmax} - {1}):
            runs[str(k)] = vitrum_nominal(vitrum, scenario, out, k)
        runs[f"{kmax}x1"] = vitrum_nominal(vitrum, scenario, out, kmax, threads=1)
        pair = {"pair": len(pairs), "theta0": theta0, "thetaT": thetaT, "vitrum": runs}
        print(f"pair {pair['pair']}: T = {first['T']:.6f} ({first['status']}), "
              f"best of {kmax}: {runs[str(kmax)]['T']:.6f}", file=sys.stderr, flush=True)
        pairs.append(pair)
    return pairs, drawn


def ipopt_runs(python, work, pairs, t0s):
    """IPOPT's records per pair, in the order of t0s."""
    path = os.path.join(work, "pairs.jsonl")
    with open(path, "w") as fh:
        for p in pairs:
            fh.write(json.dumps({k: p[k] for k in ("pair", "theta0", "thetaT")}) + "\n")
    args = [python, os.path.join(ROOT, "bench", "ipopt", "multistart.py"), "--pairs", path]
    for t0 in t0s:
        args += ["--t0", repr(t0)]
    run = subprocess.run(args, capture_output=True, text=True)
    if run.returncode != 0:
        sys.exit(f"bench/ipopt/multistart.py failed:\n{run.stderr}")
    # IPOPT's C library prints its banner on stdout: keep the JSON lines.
    records = [json.loads(l) for l in run.stdout.splitlines() if l.startswith("{")]
    out = {}
    for r in records:
        out.setdefault(r["pair"], []).append(r)
    return out


def best(ts):
    """The lowest of the solved Ts (None if none solved)."""
    ts = [t for t in ts if t is not None]
    return min(ts) if ts else None


def summarise(pairs, ipopt, kmax):
    solved = lambda s, t: t if s in ("solved", "Solve_Succeeded") else None  # noqa: E731
    rows, hits, seconds = [], {}, {}
    for p in pairs:
        runs = p["vitrum"]
        starts = runs[str(kmax)]["starts"]
        mine = [solved(s["status"], s["T"]) for s in starts]
        theirs = [solved(r["status"], r["T_star"]) for r in ipopt.get(p["pair"], [])]
        known = best(mine + theirs)
        results = {f"Vitrum, {k} start{'s' * (k > 1)}": solved(runs[str(k)]["status"], runs[str(k)]["T"])
                   for k in sorted({1, 2, kmax})}
        if theirs:
            results.update({f"IPOPT, best of {k}": best(theirs[:k]) for k in sorted({1, 2, kmax})})
        for name, t in results.items():
            at = t is not None and known is not None and t <= known * (1 + WITHIN)
            hits[name] = hits.get(name, 0) + at
        for name, key in ((f"Vitrum, K = {k}", str(k)) for k in sorted({1, 2, kmax})):
            seconds.setdefault(name, []).append(runs[key]["solve_seconds"])
        seconds.setdefault(f"Vitrum, K = {kmax} on 1 thread", []).append(
            runs[f"{kmax}x1"]["solve_seconds"])
        if theirs:
            times = [r["seconds"] for r in ipopt[p["pair"]]]
            seconds.setdefault("IPOPT, 1 start", []).append(times[0])
            seconds.setdefault(f"IPOPT, {kmax} starts (in turn)", []).append(sum(times))
        rows.append((p, known, mine, theirs, runs[str(kmax)]["best_start"]))
    return rows, hits, seconds


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vitrum", required=True, help="the vitrum binary")
    ap.add_argument("--python", help="the Python with CasADi for IPOPT (none: no IPOPT)")
    ap.add_argument("--pairs", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--starts", type=int, default=4, help="Kmax")
    ap.add_argument("--jsonl", help="write every record here")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as work:
        pairs, drawn = draw_pairs(args.vitrum, work, args.pairs, args.seed, args.starts)
        t0s = [s["initial_time"] for s in pairs[0]["vitrum"][str(args.starts)]["starts"]]
        ipopt = ipopt_runs(args.python, work, pairs, t0s) if args.python else {}
    if args.jsonl:
        with open(args.jsonl, "w") as fh:
            for p in pairs:
                fh.write(json.dumps({**p, "ipopt": ipopt.get(p["pair"], [])}) + "\n")
    rows, hits, seconds = summarise(pairs, ipopt, args.starts)
    fmt = lambda t: "–" if t is None else f"{t:.6f}"  # noqa: E731
    print(f"{len(pairs)} pairs kept of {drawn} drawn (seed {args.seed}); "
          f"T₀ = {', '.join(f'{t:.4g}' for t in t0s)} s\n")
    print("| pair | θ(0) | θ(T) | best known T | Vitrum T per start | winner | IPOPT T per start |")
    print("| ---: | --- | --- | ---: | --- | ---: | --- |")
    for p, known, mine, theirs, winner in rows:
        pose = lambda th: "(" + ", ".join(f"{x:.2f}" for x in th) + ")"  # noqa: E731
        print(f"| {p['pair']} | {pose(p['theta0'])} | {pose(p['thetaT'])} | {fmt(known)} | "
              f"{', '.join(map(fmt, mine))} | {winner} | {', '.join(map(fmt, theirs))} |")
    print(f"\n| solver | within {WITHIN:.1%} of the best known T |")
    print("| --- | ---: |")
    for name, n in hits.items():
        print(f"| {name} | {n} of {len(pairs)} |")
    print("\n| run | solve s (sum) | median s | max s |")
    print("| --- | ---: | ---: | ---: |")
    for name, s in seconds.items():
        print(f"| {name} | {sum(s):.2f} | {statistics.median(s):.3f} | {max(s):.3f} |")


if __name__ == "__main__":
    main()
