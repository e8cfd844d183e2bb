#!/usr/bin/env bash
# replan_soft.sh — the nominal MPC's re-plans under noise with hard rows
# (`[mpc] soft_penalty = 0`) and with soft rows and target (the default ρ),
# side by side in one sweep with the same seeds: how many re-plans make a
# plan, their solve times, the arrival, the largest σ/τ and how far from
# the target the runs end.
#
#   bench/replan_soft.sh [runs] [seed]
set -euo pipefail
cd "$(dirname "$0")/.."
runs="${1:-32}"
seed="${2:-100}"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/vitrum-target}"
cargo build -q --release -p vitrum-cli
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
printf '[mpc]\nsoft_penalty = [0.0, 100.0]\n' > "$work/sweep.toml"
"$CARGO_TARGET_DIR/release/vitrum" simulate --controller nominal --runs "$runs" --seed "$seed" \
  --sweep "$work/sweep.toml" --out "$work" 2>/dev/null
python3 - "$work/simulate_nominal.json" <<'PY'
import json, math, statistics, sys
report = json.load(open(sys.argv[1]))
# The case study's target: θ = (π/2, 0, π/2) at rest.
target = [math.pi / 2, 0.0, math.pi / 2, 0.0, 0.0, 0.0]
print("| ρ | re-plans made | failed | re-solve median / p99 / max (ms) | T median (s) | max σ/τ "
      "| final θ error median / max (rad) | final θ̇ median / max (rad/s) |")
print("|---|---|---|---|---|---|---|---|")
for point in report["points"]:
    s = point["summary"]
    t = s["solve_seconds"]
    rho = point["values"]["mpc.soft_penalty"]
    finals = [r["final_state"] for r in point["runs"]]
    theta = [max(abs(f[i] - target[i]) for i in range(3)) for f in finals]
    rate = [max(abs(f[i]) for i in range(3, 6)) for f in finals]
    print(f"| {rho:g} | {s['replans']} | {s['failed_replans']} | "
          f"{1e3 * t['median']:.1f} / {1e3 * t['p99']:.1f} / {1e3 * t['max']:.1f} | "
          f"{s['T']['median']:.6f} | {s['max_sigma_over_tau']:.4f} | "
          f"{statistics.median(theta):.4f} / {max(theta):.4f} | "
          f"{statistics.median(rate):.4f} / {max(rate):.4f} |")
PY
