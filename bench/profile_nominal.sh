#!/usr/bin/env bash
# profile_nominal.sh — where the time of `vitrum nominal` goes (perf), grouped
# the way bench/README.md reports it: Clarabel, the generated ∇²f, Dᵀ∇²f D,
# the other model functions, the convexifier's factorisations, the rest.
#
#   bench/profile_nominal.sh [--runs K] [vitrum nominal options ...]
#
# Needs `perf` (linux-tools). Samples K runs (default 5) of the release
# binary at 5 kHz; the shares are of all samples, figures and output included.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=5
if [ "${1:-}" = "--runs" ]; then runs="$2"; shift 2; fi
command -v perf >/dev/null || { echo "perf is not installed" >&2; exit 2; }
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/vitrum-target}"
cargo build -q --release -p vitrum-cli
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for k in $(seq "$runs"); do
  perf record -q -F 5000 -o "$work/perf$k.data" "$CARGO_TARGET_DIR/release/vitrum" nominal "$@" --out "$work/out" >/dev/null 2>&1
  perf report -q -i "$work/perf$k.data" --no-children --sort symbol --stdio 2>/dev/null >> "$work/report.txt"
done
python3 - "$work/report.txt" "$runs" <<'PY'
import re, sys
groups = [
    ("Clarabel (qdldl factorisation)", r"qdldl::_factor"),
    ("Clarabel (xᵀPx)", r"_csc_quad_form"),
    ("Clarabel (other)", r"clarabel::"),
    ("generated ∇²f (hessians)", r"__vitrum_\w+::hessians"),
    ("Dᵀ∇²f D and mirroring (congruence_add, matrixmultiply, eigen)", r"congruence_add|matrixmultiply|mirror|symmetric_eigen|nalgebra"),
    ("other generated model functions (with libm sin/cos)", r"__vitrum_\w+::|libm::"),
    ("convexifier (faer Cholesky)", r"faer::|Convexifier"),
    ("RK4 and the second-order adjoint", r"vitrum::rk4::"),
    ("SQP bookkeeping (layout, assembly, QP data)", r"vitrum::sqp::"),
    ("figures and output", r"png::|plotters|image::|flt2dec|fmt::|fdeflate|adler"),
]
share = {name: 0.0 for name, _ in groups}
rest = 0.0
for line in open(sys.argv[1]):
    m = re.match(r"\s*([\d.]+)%\s+\S+\s+(.*)", line)
    if not m:
        continue
    pct, sym = float(m.group(1)), m.group(2)
    for name, pat in groups:
        if re.search(pat, sym):
            share[name] += pct
            break
    else:
        rest += pct
runs = int(sys.argv[2])
for name, _ in groups:
    print(f"{share[name] / runs:6.1f} %  {name}")
print(f"{rest / runs:6.1f} %  everything else")
PY
