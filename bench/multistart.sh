#!/usr/bin/env bash
# multistart.sh — the nominal OCP of the youBot case study from several guesses
# of T (the scenario's `initial_time`), Vitrum's SQP beside IPOPT on
# CasADi-generated C: where each ends (the OCP has many local minima), in how
# many iterations and how long.
#
#   bench/multistart.sh [--ipopt] [T0 ...]     (default T0: 0.3 … 8 s, 19 values)
#
# Prints one line per variant and T0, then the totals. --ipopt also runs
# bench/ipopt/multistart.py (the venv of compare_ipopt.sh; the compiled NLP is
# cached in bench/ipopt/build/, its first compile takes minutes).
set -euo pipefail
cd "$(dirname "$0")/.."
ipopt=""
starts=()
for arg in "$@"; do
  case "$arg" in
    --ipopt) ipopt=1 ;;
    -*) echo "unknown option $arg" >&2; exit 2 ;;
    *) starts+=("$arg") ;;
  esac
done
[ ${#starts[@]} -gt 0 ] || starts=(0.3 0.4 0.5 0.6 0.7 0.8 0.9 1.0 1.1 1.2 1.3 1.5 1.8 2.0 2.5 3.0 4.0 5.0 8.0)
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/vitrum-target}"
. bench/common.sh
cargo build -q --release -p vitrum-cli
vitrum="$CARGO_TARGET_DIR/release/vitrum"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

for variant in a b; do
  flag=""; [ "$variant" = b ] && flag="--no-strain"
  for t0 in "${starts[@]}"; do
    ipopt_scenario "$t0" "$work/scenario.toml"
    rm -f "$work/out/nominal.json"  # a run that writes nothing must not report the last one
    "$vitrum" nominal --scenario "$work/scenario.toml" $flag --out "$work/out" >/dev/null 2>&1 || true
    [ -f "$work/out/nominal.json" ] || { echo "vitrum nominal wrote nothing for T0 = $t0" >&2; exit 1; }
    python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(json.dumps({"variant": sys.argv[2], "T0": float(sys.argv[3]), "status": d["status"], "iterations": d["iterations"], "T_star": d["T"], "seconds": d["solve_seconds"]}))' \
      "$work/out/nominal.json" "$variant" "$t0"
  done
done > "$work/vitrum.jsonl"
if [ -n "$ipopt" ]; then
  python=$(bench_python)
  args=(); for t0 in "${starts[@]}"; do args+=(--t0 "$t0"); done
  # IPOPT's C library prints its banner on stdout: keep the JSON lines.
  if ! "$python" bench/ipopt/multistart.py "${args[@]}" > "$work/ipopt.out" 2> "$work/ipopt.err"; then
    echo "bench/ipopt/multistart.py failed:" >&2; cat "$work/ipopt.err" >&2; exit 1
  fi
  grep '^{' "$work/ipopt.out" > "$work/ipopt.jsonl"
else
  : > "$work/ipopt.jsonl"
fi
python3 - "$work/vitrum.jsonl" "$work/ipopt.jsonl" <<'PY'
import json, sys
ours = [json.loads(l) for l in open(sys.argv[1])]
theirs = {(r["variant"], r["T0"]): r for r in map(json.loads, open(sys.argv[2]))}
print(f"{'var':<4}{'T0':>5}  {'Vitrum':<14}{'it':>5}{'T*':>14}{'s':>8}  {'IPOPT':<16}{'it':>5}{'T*':>14}{'s':>8}")
tot = {}
for r in ours:
    i = theirs.get((r["variant"], r["T0"]))
    line = (f"{r['variant']:<4}{r['T0']:>5}  {r['status']:<14}{r['iterations']:>5}"
            f"{r['T_star']:>14.10f}{r['seconds']:>8.3f}")
    if i:
        line += f"  {i['status']:<16}{i['iterations']:>5}{i['T_star']:>14.10f}{i['seconds']:>8.3f}"
    print(line)
    t = tot.setdefault(r["variant"], [0, 0.0, 0, 0, 0.0, 0])
    t[0] += r["iterations"]; t[1] += r["seconds"]; t[2] += r["status"] == "solved"
    if i:
        t[3] += i["iterations"]; t[4] += i["seconds"]; t[5] += i["status"] == "Solve_Succeeded"
n = len(ours) // 2
for v, t in tot.items():
    line = f"{v}: Vitrum {t[2]}/{n} solved, {t[0]} iterations, {t[1]:.2f} s"
    if theirs:
        line += f"; IPOPT {t[5]}/{n} solved, {t[3]} iterations, {t[4]:.2f} s"
    print(line)
PY
