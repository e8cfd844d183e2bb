#!/usr/bin/env bash
# multistart_poses.sh — `vitrum nominal --starts K` on random reachable pose
# pairs of the youBot against IPOPT (CasADi-generated C) from the same
# initial times: how often each ends within 0.1 % of the best known T, and
# what K starts cost in wall time (bench/multistart_poses.py says how).
#
#   bench/multistart_poses.sh [--pairs 20] [--seed 1] [--starts 4] [--no-ipopt] [--jsonl FILE]
#
# IPOPT uses the venv of compare_ipopt.sh; its compiled NLP is cached in
# bench/ipopt/build/ (the first compile takes minutes).
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/vitrum-target}"
. bench/common.sh
ipopt=1
args=()
for arg in "$@"; do
  case "$arg" in
    --no-ipopt) ipopt="" ;;
    *) args+=("$arg") ;;
  esac
done
cargo build -q --release -p vitrum-cli
python=$(bench_python)
[ -n "$ipopt" ] && args+=(--python "$python")
"$python" bench/multistart_poses.py --vitrum "$CARGO_TARGET_DIR/release/vitrum" "${args[@]}"
