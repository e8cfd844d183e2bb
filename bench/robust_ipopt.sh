#!/usr/bin/env bash
# The robust tube OCP (14) of the youBot case study: Vitrum's `vitrum robust
# --refine` against CasADi + IPOPT (bench/ipopt/robust_ocp.py) from the same
# zero-order solution, side by side in one run (the machine is shared and
# noisy: read the ratios).
#
#   bench/robust_ipopt.sh [--time-limit S] [--fixed-iterations N] [--keep DIR]
#
# In order:
#   1. `vitrum robust`: the zero-order scheme (robust.json, robust_tube.csv);
#   2. `vitrum robust --refine 6 --omega-iterations 30`: (14), Ω refreshed
#      from each law's tube between solves (bench/README.md);
#   3. `vitrum robust --refine N --omega-iterations 1` (N = --fixed-iterations,
#      default 100): one SQP solve of (14) with Ω fixed, the zero-order tube's;
#   4. IPOPT on (14) from the robust.json of 1, Ω fixed from it, with
#      max_wall_time = --time-limit (default 600 s), its options as in
#      bench/ipopt (tol 1e-10, acceptable termination off);
#   5. the same with a warm start's options, bound_push = bound_frac = 1e-8 and
#      mu_init = 1e-6 (IPOPT's default bound_push 1e-2 moves the start's small
#      Q̃ diagonals and its gains on their bounds into the interior, far from
#      continuity).
# Vitrum's stderr is time-stamped as it arrives, which gives the wall time of
# each SQP iteration (the gap between consecutive log lines of one solve).
# --keep DIR keeps the outputs (robust.json files, logs, IPOPT's JSON) there.
# Needs Python 3 with bench/requirements.txt (a venv is created under
# $HOME/.cache/vitrum-bench-venv if missing).
set -euo pipefail
cd "$(dirname "$0")/.."
limit=600
fixed=100
keep=""
while [ $# -gt 0 ]; do
  case "$1" in
    --time-limit) limit="$2"; shift 2 ;;
    --fixed-iterations) fixed="$2"; shift 2 ;;
    --keep) keep="$2"; shift 2 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/vitrum-target}"
. bench/common.sh
python=$(bench_python)

cargo build -q --release -p vitrum-cli
vitrum="$CARGO_TARGET_DIR/release/vitrum"
if [ -n "$keep" ]; then
  out="$keep"; mkdir -p "$out"
else
  out=$(mktemp -d); trap 'rm -rf "$out"' EXIT
fi

# `vitrum robust ARGS` into $out/NAME: robust.json there, stderr time-stamped
# (seconds since the start, then the line) in $out/NAME.log.
stamped() {
  local name="$1"; shift
  mkdir -p "$out/$name"
  "$vitrum" robust --out "$out/$name" "$@" 2>&1 >"$out/$name.stdout" \
    | "$python" -u -c 'import sys, time
t0 = time.time()
for line in sys.stdin:
    print(f"{time.time() - t0:.3f} {line}", end="", flush=True)' >"$out/$name.log"
}

# IPOPT on (14) from the zero-order robust.json into $out/NAME.json, options "$@".
# Its C library prints its banner on stdout: keep the JSON line only.
ipopt() {
  local name="$1"; shift
  "$python" bench/ipopt/robust_ocp.py --robust-json "$out/zero/robust.json" \
    --time-limit "$limit" --json "$@" 2>"$out/$name.stderr" | grep '^{' | tail -n 1 >"$out/$name.json"
}

echo "1/5 zero-order scheme …" >&2
stamped zero
echo "2/5 (14), --refine 6 --omega-iterations 30 …" >&2
stamped refine --refine 6 --omega-iterations 30
echo "3/5 (14), one solve with Ω fixed, --refine $fixed --omega-iterations 1 …" >&2
stamped fixed --refine "$fixed" --omega-iterations 1
echo "4/5 IPOPT on (14), Ω fixed, time limit $limit s …" >&2
ipopt ipopt
echo "5/5 IPOPT on (14), warm-start options, time limit $limit s …" >&2
ipopt ipopt_warm --option bound_push=1e-8 --option bound_frac=1e-8 --option mu_init=1e-6

"$python" - "$out" "$fixed" <<'PY'
import json, re, statistics, sys
out, fixed_iterations = sys.argv[1], sys.argv[2]
load = lambda name: json.load(open(f"{out}/{name}/robust.json"))
zero, refine, fixed = load("zero"), load("refine"), load("fixed")
ipopt = json.load(open(f"{out}/ipopt.json"))
warm = json.load(open(f"{out}/ipopt_warm.json"))
t_nom = zero["T_nominal"]


def sqp_seconds(name):
    """Per SQP iteration: the gaps between consecutive SQP log lines of one
    solve (a new solve starts after each `outer` line)."""
    gaps, last = [], None
    for line in open(f"{out}/{name}.log"):
        stamp, _, text = line.partition(" ")
        if re.match(r"\s*\d+\s+T ", text):
            if last is not None:
                gaps.append(float(stamp) - last)
            last = float(stamp)
        elif text.startswith("outer"):
            last = None
    return gaps


rows = []
z_sqp = sum(h["sqp_iterations"] for h in zero["history"])
rows.append(("Vitrum zero-order scheme", "LQR law, Ω of its tube", zero["T"], zero["solve_seconds"],
             f"{zero['iterations']} ({z_sqp} SQP)", None, zero["status"],
             f"check {zero['check']:+.1e}"))
for name, r, omega in (("refine", refine["refined"], "refreshed 30×"),
                       ("fixed", fixed["refined"], "fixed (zero-order)")):
    gaps = sqp_seconds(name)
    per = statistics.median(gaps) if gaps else None
    label = "Vitrum --refine 6 --omega-iterations 30" if name == "refine" else \
        f"Vitrum --refine {fixed_iterations} --omega-iterations 1"
    verdict = "its tube passes" if r["verified"] else "its tube fails"
    rows.append((label, omega, r["T"], r["solve_seconds"], f"{r['iterations']} SQP", per,
                 f"{r['status']}, {verdict}",
                 f"viol {r['constraint_violation']:.1e}, KKT {r['kkt_residual']:.1e}"))
for label, r in (("IPOPT (CasADi VM, exact Hessian)", ipopt),
                 ("IPOPT, warm-start options", warm)):
    rows.append((label, "fixed (zero-order)", r["T"], r["seconds"], f"{r['iterations']}",
                 r["seconds_per_iteration"], r["status"],
                 f"viol {r['constraint_violation']:.1e}, inf_du {r['ipopt_inf_du']:.1e}"))

first = next(line for line in open(f"{out}/fixed.log") if re.match(r"\S+\s+0\s+T ", line))
vitrum_start = float(re.search(r"violation (\S+)", first).group(1))
print(f"nominal T* = {t_nom:.6f} s; violation at the start of (14): IPOPT's script"
      f" {ipopt['start']['violation']:.3e}, Vitrum {vitrum_start:.3e}; IPOPT's NLP and solver"
      f" built in {ipopt['construct_seconds']:.0f} s")
print("| solver | Ω | T [s] | price | wall [s] | iterations | s / iteration | status | final |")
print("| --- | --- | ---: | ---: | ---: | --- | ---: | --- | --- |")
for label, omega, t, secs, its, per, status, final in rows:
    per_s = f"{per:.3f}" if per is not None else "–"
    print(f"| {label} | {omega} | {t:.6f} | {100 * (t / t_nom - 1):+.2f} % | {secs:.1f} | {its} |"
          f" {per_s} | {status} | {final} |")
f_gaps = sqp_seconds("fixed")
if f_gaps:
    for label, r in (("IPOPT", ipopt), ("IPOPT warm-start options", warm)):
        ratio = r["seconds_per_iteration"] / statistics.median(f_gaps)
        hess = r["t_wall_functions"]["hess_l"] / r["seconds"]
        jac = r["t_wall_functions"]["jac_g"] / r["seconds"]
        print(f"{label} / Vitrum per iteration, both with Ω fixed: {ratio:.0f}×"
              f" (IPOPT's wall time: Hessian {100 * hess:.0f} %, Jacobian {100 * jac:.0f} %)")
print("Vitrum's wall times are the solve's (robust.json solve_seconds: the zero-order scheme's; "
      "refined.solve_seconds: (14) with each law's check on its own tube); s / iteration is the "
      "median gap between consecutive SQP log lines. IPOPT's wall time is the solver call alone "
      "(building the NLP and its Hessian graph excluded). Vitrum --refine refreshes Ω from each "
      "law's tube between its solves; the fixed-Ω rows keep the zero-order tube's Ω (IPOPT: Ω_n "
      "recovered per step from robust_tube.csv, Ω_c interpolated between the nodes).")
PY
