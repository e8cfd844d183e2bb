#!/usr/bin/env bash
# Nominal OCP (7) of the youBot case study: Vitrum's SQP against CasADi + IPOPT
# on the same transcription (N = 10, 10 RK4 steps per interval), solve time only,
# side by side in one run (the machine is shared and noisy: read the ratios).
#
#   bench/compare_ipopt.sh [--reps K] [--codegen] [--initial-time T0]
#
# --initial-time starts both solvers from the guess with T = T0 (the
# scenario's `initial_time`; default that of models/youbot_glass.toml, 1 s):
# the OCP has many local minima, and from some T0 both reach the same one.
# --codegen also times IPOPT on CasADi-generated C (the first compile takes
# minutes and is cached in bench/ipopt/build/). Needs Python 3 with the
# packages of bench/requirements.txt (a venv is created under
# $HOME/.cache/vitrum-bench-venv if missing).
set -euo pipefail
cd "$(dirname "$0")/.."
reps=3
codegen=""
t0=""
while [ $# -gt 0 ]; do
  case "$1" in
    --reps) reps="$2"; shift 2 ;;
    --codegen) codegen="--codegen"; shift ;;
    --initial-time) t0="$2"; shift 2 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/vitrum-target}"
. bench/common.sh
python=$(bench_python)

cargo build -q --release -p vitrum-cli
vitrum="$CARGO_TARGET_DIR/release/vitrum"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

scenario="$out/scenario.toml"
ipopt_scenario "$t0" "$scenario"

# Vitrum: median solve_seconds of `vitrum nominal` over the repetitions.
vitrum_median() {
  local flag="$1" times=()
  for _ in $(seq "$reps"); do
    "$vitrum" nominal --scenario "$scenario" $flag --out "$out" >/dev/null 2>&1
    times+=("$("$python" -c 'import json,sys; d=json.load(open(sys.argv[1])); print(d["solve_seconds"], d["T"], d["iterations"], d["status"])' "$out/nominal.json")")
  done
  printf '%s\n' "${times[@]}" | sort -n | sed -n "$(( (reps + 1) / 2 ))p"
}
read -r va ta ia sa <<<"$(vitrum_median "")"
read -r vb tb ib sb <<<"$(vitrum_median "--no-strain")"

# IPOPT's C library prints its banner on stdout: keep the JSON line only.
ipopt=$("$python" bench/ipopt/time_ipopt.py --reps "$reps" $codegen ${t0:+--initial-time "$t0"} --json 2>/dev/null | grep '^{' | tail -n 1)
"$python" - "$ipopt" "$va" "$ta" "$ia" "$sa" "$vb" "$tb" "$ib" "$sb" <<'PY'
import json, sys
ipopt = json.loads(sys.argv[1])["results"]
ours = {"a": sys.argv[2:6], "b": sys.argv[6:10]}
print(f"{'variant':<10}{'solver':<22}{'T* [s]':>14}{'iter':>6}{'median s':>11}{'IPOPT/Vitrum':>14}")
for v in ("a", "b"):
    secs, t, it, status = ours[v]
    print(f"{v:<10}{'vitrum (' + status + ')':<22}{float(t):>14.9f}{int(it):>6}{float(secs):>11.3f}{'':>14}")
    for r in ipopt:
        if r["variant"] == v:
            ratio = r["median_solve_seconds"] / float(secs)
            print(f"{'':<10}{'ipopt ' + r['build']:<22}{r['T_star']:>14.9f}{r['iterations']:>6}"
                  f"{r['median_solve_seconds']:>11.3f}{ratio:>14.2f}")
print("variants: a = strain at the nodes (tau = 45 kPa), b = --no-strain")
PY
