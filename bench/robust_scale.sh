#!/usr/bin/env bash
# robust_scale.sh — `vitrum robust` (the zero-order scheme) on the youBot case
# study at several scales of the disturbance set, Q_w = a · I: the robust T,
# its price over the nominal T, iterations, seconds, and why it stops where
# it is not solved.
#
#   bench/robust_scale.sh [a ...]     (default: 0.0025 0.01 0.04 0.0625 0.25)
set -euo pipefail
cd "$(dirname "$0")/.."
scales=("$@")
[ ${#scales[@]} -gt 0 ] || scales=(0.0025 0.01 0.04 0.0625 0.25)
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/vitrum-target}"
cargo build -q --release -p vitrum-cli
vitrum="$CARGO_TARGET_DIR/release/vitrum"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
printf '%-8s  %-10s  %-10s  %-8s  %-5s  %-8s  %s\n' "Q_w/I" "status" "T (s)" "price" "iter" "seconds" "terminal θ semi-axes / message"
for a in "${scales[@]}"; do
  sed -e "s/^disturbance = .*/disturbance = [$a, $a, $a]/" models/youbot_glass.toml > "$work/s.toml"
  "$vitrum" robust --scenario "$work/s.toml" --out "$work/out" > /dev/null 2>&1 || true
  python3 - "$work/out/robust.json" "$a" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
price = f"{100 * d['price']:+.2f} %" if d["price"] is not None else "-"
T = f"{d['T']:.6f}" if d["T"] is not None else "-"
tail = d["message"]
if d["status"] == "solved":
    Q = d["nodes"][-1]["Q"]
    tail = ", ".join(f"{Q[i][i] ** 0.5:.3f}" for i in range(3))
print(f"{sys.argv[2]:<8}  {d['status']:<10}  {T:<10}  {price:<8}  {d['iterations']:<5}  {d['solve_seconds']:<8.1f}  {tail}")
PY
done
