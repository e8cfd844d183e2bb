#!/usr/bin/env bash
# interpreted.sh — a scenario solved on its compiled built-in model and on
# the same spec read at run time (`--spec`, the tape interpreter), alternated
# in one run: the solve seconds of each (from the JSON the command writes),
# the wall time with the spec's compilation, and their ratios.
#
#   bench/interpreted.sh [RUNS [COMMAND SCENARIO SPEC]...]
#
# Default: 3 runs each of `nominal` on the case study and on the double
# integrator. COMMAND is `nominal` or `robust` (robust.json's solve_seconds).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
[[ "$runs" =~ ^[1-9][0-9]*$ ]] || { echo "RUNS must be a positive number, got '$runs'" >&2; exit 2; }
shift || true
cases=("$@")
(( ${#cases[@]} % 3 == 0 )) || { echo "cases come as COMMAND SCENARIO SPEC triples" >&2; exit 2; }
[ ${#cases[@]} -gt 0 ] || cases=(
  nominal models/youbot_glass.toml models/youbot_glass.vitrum
  nominal models/double_integrator.toml models/double_integrator.vitrum
)
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/vitrum-target}"
cargo build -q --release -p vitrum-cli
vitrum="$CARGO_TARGET_DIR/release/vitrum"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# One run: prints "T solve_seconds wall_seconds".
run() { # command scenario [spec]
  local command=$1 scenario=$2 spec=${3:-}
  rm -rf "$work/out"
  local start end
  start=$(date +%s.%N)
  "$vitrum" "$command" --scenario "$scenario" ${spec:+--spec "$spec"} --out "$work/out" >/dev/null 2>"$work/log" ||
    { cat "$work/log" >&2; exit 1; }
  end=$(date +%s.%N)
  python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(d["T"], d["solve_seconds"], float(sys.argv[3]) - float(sys.argv[2]))' \
    "$work/out/$command.json" "$start" "$end"
}

for ((c = 0; c < ${#cases[@]}; c += 3)); do
  command=${cases[c]} scenario=${cases[c+1]} spec=${cases[c+2]}
  : > "$work/compiled" ; : > "$work/interpreted"
  for ((i = 0; i < runs; i++)); do
    run "$command" "$scenario" >> "$work/compiled"
    run "$command" "$scenario" "$spec" >> "$work/interpreted"
  done
  python3 - "$command" "$scenario" "$work/compiled" "$work/interpreted" <<'PY'
import statistics, sys
command, scenario, *files = sys.argv[1:]
rows = [[list(map(float, l.split())) for l in open(f)] for f in files]
med = lambda rs, k: statistics.median(r[k] for r in rs)
(c, i) = rows
same = all(a[0] == b[0] for a, b in zip(c, i))
print(f"{command} {scenario}: T compiled {c[0][0]!r}, interpreted {i[0][0]!r} ({'same' if same else 'DIFFERENT'})")
print(f"  solve s (median of {len(c)}): compiled {med(c, 1):.4f}, interpreted {med(i, 1):.4f}, ratio {med(i, 1) / med(c, 1):.1f}")
print(f"  wall s (median):  compiled {med(c, 2):.3f}, interpreted {med(i, 2):.3f} (with reading and compiling the spec), ratio {med(i, 2) / med(c, 2):.1f}")
PY
done
