#!/usr/bin/env bash
# compare_casadi.sh — Vitrum's generated youBot functions beside CasADi's
# generated C, in one run, as one table.
#
# What it does, in this order (so that no compiler runs while anything is timed):
#   1. builds the criterion bench `models/benches/model_functions.rs`
#      (`cargo bench --no-run`; a few minutes after a change to the model,
#      seconds otherwise);
#   2. runs `bench/casadi/codegen_bench.py`: CasADi generates C for f, f_jac
#      (f + ∂f/∂s) and their `_jt` variants, gcc -O3 -march=native compiles it,
#      the C harness checks and times it (median of --reps repetitions);
#   3. runs the criterion bench (about 30 s) with CRITERION_HOME set to a
#      private folder and reads each `<group>/<function>/new/estimates.json`
#      (median point estimate, ns);
#   4. runs the C harness (`bench/casadi/build/bench`) once more, so that the
#      CasADi timings bracket the Rust ones: the table uses the mean of the
#      two CasADi medians and the notes show both (their gap tells how much
#      the machine's speed drifted during the run);
#   5. prints the table: function, Vitrum ns/call, CasADi ns/call (literal h
#      and the `_jt` variant), ratio Vitrum/CasADi (< 1: Vitrum is faster).
#      Vitrum's "f + ∂f/∂s" is one `dynamics` call plus one `jac_s` call,
#      the same outputs as CasADi's `f_jac`.
#
# Usage:
#   bench/compare_casadi.sh [--reps N] [--out FILE]
#     --reps N    repetitions of the C harness (default 21)
#     --out FILE  also write the table (markdown) to FILE
#
# Environment:
#   CARGO_TARGET_DIR     cargo's target folder (default $HOME/.cache/vitrum-target)
#   VITRUM_BENCH_PYTHON  a Python that imports casadi and numpy; otherwise the
#                        venv $HOME/.cache/vitrum-bench-venv is used, and
#                        created from bench/requirements.txt if missing or broken
#   VITRUM_BENCH_VENV    another venv folder instead of the default
#
# Needs: cargo, gcc, python3 (with venv/pip the first time). Everything the C
# side generates goes to bench/casadi/build/ (git-ignored). Timings on a small
# shared VM move by tens of per cent between runs; compare the ratios of one
# run, not numbers across runs.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
REPS=21
OUT=""
while [ $# -gt 0 ]; do
    case "$1" in
        --reps) REPS="${2:?--reps needs a number}"; shift 2 ;;
        --out) OUT="${2:?--out needs a file}"; shift 2 ;;
        -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
        *) echo "compare_casadi.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
    esac
done
case "$REPS" in ''|*[!0-9]*) echo "compare_casadi.sh: --reps needs a positive integer" >&2; exit 2 ;; esac

export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/vitrum-target}"
VENV="${VITRUM_BENCH_VENV:-$HOME/.cache/vitrum-bench-venv}"
say() { printf '\n== %s\n' "$*" >&2; }
need() { command -v "$1" >/dev/null 2>&1 || { echo "compare_casadi.sh: '$1' not found" >&2; exit 1; }; }
need cargo
need gcc

# --- Python with casadi + numpy ---------------------------------------------
has_casadi() { "$1" -c 'import casadi, numpy' >/dev/null 2>&1; }
if [ -n "${VITRUM_BENCH_PYTHON:-}" ]; then
    PY="$VITRUM_BENCH_PYTHON"
    has_casadi "$PY" || { echo "compare_casadi.sh: $PY cannot import casadi and numpy" >&2; exit 1; }
else
    PY="$VENV/bin/python"
    if ! has_casadi "$PY"; then
        need python3
        say "creating $VENV from bench/requirements.txt"
        python3 -m venv "$VENV"
        "$VENV/bin/python" -m pip install --quiet -r "$ROOT/bench/requirements.txt"
        has_casadi "$PY" || { echo "compare_casadi.sh: casadi still not importable from $PY" >&2; exit 1; }
    fi
fi

CRIT="$(mktemp -d "${TMPDIR:-/tmp}/vitrum-criterion.XXXXXX")"
CASADI_OUT="$(mktemp "${TMPDIR:-/tmp}/vitrum-casadi.XXXXXX")"
CASADI_AFTER="$(mktemp "${TMPDIR:-/tmp}/vitrum-casadi-after.XXXXXX")"
trap 'rm -rf "$CRIT" "$CASADI_OUT" "$CASADI_AFTER"' EXIT

# --- 1. build the Rust bench (nothing is timed while cargo compiles) ---------
say "building the criterion bench (cargo bench --no-run)"
(cd "$ROOT" && cargo bench -p vitrum-models --bench model_functions --no-run) >&2

# --- 2. CasADi: generate, compile, check, time -------------------------------
say "CasADi baseline (bench/casadi/codegen_bench.py --reps $REPS)"
(cd "$ROOT" && "$PY" bench/casadi/codegen_bench.py --reps "$REPS") | tee "$CASADI_OUT" >&2

# --- 3. criterion -------------------------------------------------------------
say "criterion bench (models/benches/model_functions.rs)"
(cd "$ROOT" && CRITERION_HOME="$CRIT" cargo bench -p vitrum-models --bench model_functions) >&2

# --- 4. CasADi once more ---------------------------------------------------------
say "C harness again (bench/casadi/build/bench $REPS)"
"$ROOT/bench/casadi/build/bench" "$REPS" | tee "$CASADI_AFTER" >&2

# --- 5. the table ---------------------------------------------------------------
say "table"
"$PY" - "$CRIT" "$CASADI_OUT" "$CASADI_AFTER" "$OUT" <<'PYEOF'
import json, os, platform, subprocess, sys, time

crit, casadi_out, casadi_after, out_path = sys.argv[1:5]

def vitrum(group, name):
    """criterion's median point estimate, ns (None if the benchmark is missing)."""
    path = os.path.join(crit, group, name, "new", "estimates.json")
    try:
        with open(path) as fh:
            return json.load(fh)["median"]["point_estimate"]
    except (OSError, KeyError, ValueError):
        return None

casadi = {}
header = []
with open(casadi_out) as fh:
    for line in fh:
        if line.startswith("#"):
            header.append(line[1:].strip())
            continue
        parts = line.split()
        if len(parts) >= 3 and parts[0].startswith("f"):
            try:
                casadi[parts[0]] = float(parts[1])
            except ValueError:
                pass  # the column header line
after = {}
with open(casadi_after) as fh:  # raw harness lines: name median min max n_calls
    for line in fh:
        parts = line.split()
        if len(parts) == 5:
            after[parts[0]] = float(parts[1])
drift = []
for name in ("f", "f_jac", "f_jt", "f_jac_jt"):
    if name not in casadi or name not in after:
        sys.exit(f"compare_casadi.sh: no CasADi timing for {name} in the harness output")
    drift.append(f"{name} {casadi[name]:.0f} → {after[name]:.0f}")
    casadi[name] = 0.5 * (casadi[name] + after[name])

rows = [  # label, criterion group, criterion id, CasADi literal, CasADi jtimes
    ("f (`dynamics`)", "youbot_f64", "dynamics", "f", "f_jt"),
    ("f + ∂f/∂s (`dynamics` + `jac_s`)", "youbot_f64", "dynamics+jac_s", "f_jac", "f_jac_jt"),
    ("∂f/∂s (`jac_s`)", "youbot_f64", "jac_s", None, None),
    ("`hessians` (3 blocks 12×12)", "youbot_f64", "hessians", None, None),
    ("`constraints` (8)", "youbot_f64", "constraints", None, None),
    ("`constraint_jac` (8×9)", "youbot_f64", "constraint_jac", None, None),
    ("`constraint_hessians` (8 blocks 12×12)", "youbot_f64", "constraint_hessians", None, None),
    ("`hessians`, Interval", "youbot_interval", "hessians", None, None),
    ("`constraint_hessians`, Interval", "youbot_interval", "constraint_hessians", None, None),
]

def ns(x):
    return "—" if x is None else (f"{x:.0f}" if x >= 100 else f"{x:.1f}")

def ratio(a, b):
    return "—" if a is None or b is None else f"{a / b:.2f}"

lines = [
    "| function | Vitrum ns/call | CasADi ns/call (literal h) | CasADi ns/call (`_jt`) | ratio V/C literal | ratio V/C `_jt` |",
    "| --- | ---: | ---: | ---: | ---: | ---: |",
]
missing = []
for label, group, name, lit, jt in rows:
    v = vitrum(group, name)
    if v is None:
        missing.append(f"{group}/{name}")
    c_lit = casadi.get(lit) if lit else None
    c_jt = casadi.get(jt) if jt else None
    lines.append(f"| {label} | {ns(v)} | {ns(c_lit)} | {ns(c_jt)} | {ratio(v, c_lit)} | {ratio(v, c_jt)} |")

def rustc():
    try:
        return subprocess.run(["rustc", "--version"], capture_output=True, text=True).stdout.strip()
    except OSError:
        return "rustc ?"

load = os.getloadavg() if hasattr(os, "getloadavg") else ("?",) * 3
notes = [
    f"{time.strftime('%Y-%m-%d %H:%M %Z')}; {platform.node()}, {os.cpu_count()} CPUs; "
    f"load average after the run {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}",
    f"Vitrum: {rustc()}, cargo bench profile (release), criterion median; "
    "CasADi: " + "; ".join(header),
    "CasADi = mean of the harness's medians before and after the Rust bench: " + ", ".join(drift) + " ns",
    "ratio = Vitrum / CasADi (< 1: Vitrum faster)",
]
text = "\n".join(lines) + "\n\n" + "\n".join(f"- {n}" for n in notes) + "\n"
print(text)
if out_path:
    with open(out_path, "w") as fh:
        fh.write(text)
if missing:
    sys.exit("compare_casadi.sh: criterion results missing for " + ", ".join(missing))
PYEOF
