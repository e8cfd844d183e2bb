#!/usr/bin/env bash
# shard_scale.sh — how the wall time of a `vitrum simulate` campaign scales
# with shards: the campaign as 1 shard, then as 2 shards side by side, each
# shard on one thread (RAYON_NUM_THREADS=1: a one-core machine), then
# `vitrum merge` of the 2 shards, checked equal to the 1-shard report (bar
# the wall times: plan_seconds, and solve_seconds of re-solves). Prints one
# table row (bench/README.md): wall seconds of the 1-shard campaign, of the
# 2 shards (the slower; each shard's wall / CPU seconds), the speed-up, the
# plans' seconds, and the load average (the machine may be shared).
#
#   bench/shard_scale.sh [controller] [runs] [scenario]   # default: nominal 8, the case study
set -euo pipefail
cd "$(dirname "$0")/.."
controller="${1:-nominal}"
runs="${2:-8}"
scenario="${3:-}"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/vitrum-target}"
cargo build -q --release -p vitrum-cli
vitrum="$CARGO_TARGET_DIR/release/vitrum"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# simulate TIMES-FILE ARGS…: one shard on one thread; wall, user, system seconds to TIMES-FILE.
simulate() {
  local times="$1"
  shift
  RAYON_NUM_THREADS=1 /usr/bin/time -f "%e %U %S" -o "$times" \
    "$vitrum" simulate --controller "$controller" --runs "$runs" \
    ${scenario:+--scenario "$scenario"} "$@" > /dev/null 2>&1
}

load_before=$(cut -d' ' -f1 /proc/loadavg)
simulate "$work/time-one" --out "$work/one"
simulate "$work/time-1" --shard 1/2 --out "$work/parts" &
simulate "$work/time-2" --shard 2/2 --out "$work/parts" &
wait
"$vitrum" merge "$work/parts" --out "$work/merged" > /dev/null
load_after=$(cut -d' ' -f1 /proc/loadavg)

python3 - "$work" "$controller" "$runs" "$load_before" "$load_after" <<'EOF'
import json, sys
work, controller, runs, load_before, load_after = sys.argv[1:]
name = f"simulate_{controller}"
read = lambda path: json.load(open(f"{work}/{path}"))
whole, merged = read(f"one/{name}.json"), read(f"merged/{name}.json")
def timeless(report):
    report = dict(report, plan_seconds=None, summary=dict(report["summary"]))
    for key in ("solve_seconds", "solve_seconds_median"):
        report["summary"][key] = None
    report["runs"] = [dict(r, solve_seconds=None) for r in report["runs"]]
    return report
assert timeless(whole) == timeless(merged), "the merged shards differ from the 1-shard campaign"
def times(name):
    wall, user, system = map(float, open(f"{work}/{name}").read().split()[-3:])
    return wall, user + system
one, shards = times("time-one"), [times(f"time-{i}") for i in (1, 2)]
plans = [read(f"parts/{name}.shard-{i}-of-2.json")["points"][0]["plan_seconds"] for i in (1, 2)]
slowest = max(wall for wall, _ in shards)
each = ", ".join(f"{w:.1f} / {c:.1f}" for w, c in shards)
print("| controller | runs | 1 shard: wall / CPU s | 2 shards side by side: wall s (each: wall / CPU s) | speed-up | plans s: 1 shard; each of 2 | load average before, after |")
print("|---|---:|---|---|---:|---|---|")
print(f"| {controller} | {runs} | {one[0]:.1f} / {one[1]:.1f} | {slowest:.1f} ({each}) | {one[0] / slowest:.2f} | {whole['plan_seconds']:.1f}; {plans[0]:.1f}, {plans[1]:.1f} | {load_before}, {load_after} |")
EOF
