#!/usr/bin/env bash
# robust_monte_carlo.sh — the case study's robust law (`vitrum robust`) on the
# nonlinear plant for many runs (default 10 000) under w(t) ∈ W: uniform and
# on the boundary at several switching rates, and two greedy adversaries.
# Prints how many runs left the tube or violated a path constraint (both must
# be 0) and the largest (s − q)ᵀQ⁻¹(s − q).
#
#   bench/robust_monte_carlo.sh [runs] [scenario]
set -euo pipefail
cd "$(dirname "$0")/.."
runs="${1:-10000}"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/vitrum-target}"
cargo build -q --release -p vitrum-cli
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$CARGO_TARGET_DIR/release/vitrum" robust ${2:+--scenario "$2"} --out "$work" --monte-carlo "$runs"
python3 -c "import json,sys; print(json.dumps(json.load(open(sys.argv[1]))['monte_carlo'], indent=1))" "$work/robust.json"
