#!/usr/bin/env bash
# model_report.sh — size and build cost of the code Vitrum generates for a spec
# (default: models/youbot_glass.vitrum).
#
# Prints
#   1. per generated function: tape instructions (after simplification and
#      CSE), emitted parts, lines and bytes of its Rust; then the whole file's
#      bytes and lines (`vitrum expand SPEC | wc`) and how long `vitrum expand`
#      (parse, lower, differentiate, CSE, emit) takes.
#      The instruction count is read from the emitted code: emit.rs writes
#      exactly one `let xN = …;` per tape instruction (constants and inputs
#      are written inline), so counting those lines over a function and its
#      `_partK` pieces gives `Tape::n_ops()`.
#   2. clean build times (wall and CPU = user + sys), in a target folder of
#      its own (so that nobody else's builds are disturbed or reused):
#        models   `cargo build --release -p vitrum-models` after
#                 `cargo clean -p vitrum-models`: macro expansion + rustc's front
#                 end over the generated code. No machine code is made for the
#                 model's functions here: they are generic over Scalar.
#        cli      `cargo build --release -p vitrum-cli` after
#                 `cargo clean -p vitrum-models` (which makes cargo rebuild the
#                 CLI too; `cargo clean -p vitrum-cli` would also throw away the
#                 runtime crate `vitrum`, whose name its binary shares): models +
#                 the CLI, which instantiates the model on f64 only.
#        The crates cargo compiled in each timed build are listed beside it.
#        probes   three throwaway binaries (written by this script into the
#                 report folder, outside the workspace) that depend on
#                 vitrum-models and differ only in what they instantiate:
#                 `none` (the model type, no function), `f64` (all 14 Model
#                 functions on f64), `both` (all 14 on f64 and on Interval).
#                 Each is built after `cargo clean -p` of itself only (models
#                 stays built), so `f64 − none` and `both − none` are the cost
#                 of compiling the generated code's instantiations.
#
# Usage: bench/model_report.sh [--no-build-times] [SPEC]
# Environment:
#   CARGO_TARGET_DIR       for building the `vitrum` binary (default
#                          $HOME/.cache/vitrum-target)
#   VITRUM_REPORT_DIR      target folder and probes of part 2 (default
#                          $HOME/.cache/vitrum-report)
# Part 2 takes several minutes (the first run also builds every dependency
# once, untimed). The machine's load average is printed with the times:
# other builds running at the same time inflate wall time far more than CPU
# time.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_TIMES=1
SPEC="$ROOT/models/youbot_glass.vitrum"
while [ $# -gt 0 ]; do
    case "$1" in
        --no-build-times) BUILD_TIMES=0; shift ;;
        -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
        -*) echo "model_report.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
        *) SPEC="$1"; shift ;;
    esac
done
[ -f "$SPEC" ] || { echo "model_report.sh: no spec file '$SPEC'" >&2; exit 1; }
command -v cargo >/dev/null || { echo "model_report.sh: cargo not found" >&2; exit 1; }

export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/vitrum-target}"
REPORT="${VITRUM_REPORT_DIR:-$HOME/.cache/vitrum-report}"
calc() { awk "BEGIN { print $* }"; }
TMP="$(mktemp -d "${TMPDIR:-/tmp}/vitrum-report.XXXXXX")"
trap 'rm -rf "$TMP"' EXIT

# --- 1. sizes -----------------------------------------------------------------
echo "== building vitrum-cli (for \`vitrum expand\`)" >&2
(cd "$ROOT" && cargo build --release --quiet -p vitrum-cli) >&2
VITRUM="$CARGO_TARGET_DIR/release/vitrum"

start=$(date +%s.%N)
"$VITRUM" expand "$SPEC" > "$TMP/generated.rs"
end=$(date +%s.%N)

echo "# Generated code for ${SPEC#"$ROOT"/} ($(cd "$ROOT" && git describe --always --dirty 2>/dev/null || echo 'no git'), $(date '+%Y-%m-%d %H:%M'))"
echo
# A function starts at `pub fn NAME<` (4 spaces) inside the generated module;
# `NAME_partK` pieces count towards NAME. Lines and bytes run to the next one.
awk '
    /^    pub fn [A-Za-z0-9_]+</ {
        name = $3; sub(/<.*/, "", name)
        part = (name ~ /_part[0-9]+$/); sub(/_part[0-9]+$/, "", name)
        if (!(name in lines)) { order[n++] = name }
        if (part) { parts[name]++ }
        cur = name
    }
    /^}/ { cur = "" }
    cur != "" {
        lines[cur]++; bytes[cur] += length($0) + 1
        if ($0 ~ /^        let x[0-9]+ = /) { ops[cur]++ }
    }
    END {
        printf "| %-20s | %12s | %5s | %6s | %8s |\n", "function", "instructions", "parts", "lines", "bytes"
        printf "| %-20s | %12s | %5s | %6s | %8s |\n", "---", "---:", "---:", "---:", "---:"
        for (i = 0; i < n; i++) {
            f = order[i]
            printf "| %-20s | %12d | %5d | %6d | %8d |\n", f, ops[f], (parts[f] ? parts[f] : 1), lines[f], bytes[f]
            t_ops += ops[f]; t_lines += lines[f]; t_bytes += bytes[f]
        }
        printf "| %-20s | %12d | %5s | %6d | %8d |\n", "all functions", t_ops, "", t_lines, t_bytes
    }' "$TMP/generated.rs"
read -r lines words bytes < <(wc -l -w -c < "$TMP/generated.rs")
echo
echo "whole file (\`vitrum expand | wc\`): $bytes bytes, $lines lines, $words words"
printf 'vitrum expand (parse, lower, differentiate, CSE, emit): %.2f s\n' "$(calc "$end - $start")"

[ "$BUILD_TIMES" = 1 ] || exit 0

# --- 2. build times -----------------------------------------------------------
export CARGO_TARGET_DIR="$REPORT/target"
PROBES="$REPORT/probes"
mkdir -p "$PROBES"

# The probe workspace: three binaries over vitrum-models, the workspace's
# lock file and release build-override (the proc macro's engine at -O3).
cp "$ROOT/Cargo.lock" "$PROBES/Cargo.lock"
cat > "$PROBES/Cargo.toml" <<EOF
# Written by bench/model_report.sh; rewritten on every run.
[workspace]
resolver = "3"
members = ["none", "f64", "both"]

[workspace.dependencies]
vitrum = { path = "$ROOT/runtime" }
vitrum-models = { path = "$ROOT/models" }

[profile.release.build-override]
opt-level = 3
EOF
probe_main() { # $1 = which scalars to instantiate: "" | "f64" | "f64 Interval"
    cat <<'EOF'
//! Written by bench/model_report.sh: instantiates the model's functions.
#![allow(unused)]
use vitrum::{Interval, Model, Scalar};
use vitrum_models::YoubotGlass as M;

/// Calls every function of `Model` on `S` and folds the outputs into `acc`.
fn all<S: Scalar>(m: &M, x: f64, acc: &mut Vec<S>) {
    let (ns, nw) = (m.ns(), m.nw());
    let nz = ns + nw;
    let (np, nm, nl) = (m.piece_names().len(), m.measure_names().len(), 6 * m.payload_names().len());
    let s: Vec<S> = (0..ns).map(|i| S::from_f64(x * i as f64)).collect();
    let w: Vec<S> = (0..nw).map(|i| S::from_f64(x + i as f64)).collect();
    let r = [S::from_f64(x); 3];
    let mut out = |n: usize, f: &dyn Fn(&mut [S])| {
        let mut o = vec![S::from_f64(0.0); n];
        f(&mut o);
        acc.extend(o);
    };
    out(ns, &|o| m.dynamics(&s, &w, o));
    out(ns * ns, &|o| m.jac_s(&s, &w, o));
    out(ns * nw, &|o| m.jac_w(&s, &w, o));
    out(m.hessian_rows().len() * nz * nz, &|o| m.hessians(&s, &w, o));
    out(m.nq() * m.nq(), &|o| m.mass_matrix(&s, &w, o));
    out(m.nq(), &|o| m.bias(&s, &w, o));
    out(2, &|o| m.energy(&s, &w, o));
    out(np, &|o| m.constraints(&s, &w, o));
    out(np * ns, &|o| m.constraint_jac(&s, &w, o));
    out(np * nz * nz, &|o| m.constraint_hessians(&s, &w, o));
    out(nm, &|o| m.measures(&s, &w, o));
    out(nm, &|o| m.measure_bounds(&s, &w, o));
    out(nl, &|o| m.loads(&s, &w, o));
    out(nl, &|o| m.load_integrands(&s, &w, &r, o));
}

fn main() {
    let m = M::default();
    let x: f64 = std::env::args().count() as f64 * 0.1;
    println!("{} {}", m.name(), m.ns());
EOF
    for s in $1; do
        echo "    let mut acc: Vec<$s> = Vec::new();"
        echo "    all::<$s>(&m, x, &mut acc);"
        echo "    println!(\"{:?}\", acc.last());"
    done
    echo "}"
}
for p in none f64 both; do
    mkdir -p "$PROBES/$p/src"
    cat > "$PROBES/$p/Cargo.toml" <<EOF
[package]
name = "vitrum-probe-$p"
version = "0.0.0"
edition = "2024"
publish = false

[dependencies]
vitrum = { workspace = true }
vitrum-models = { workspace = true }
EOF
done
probe_main "" > "$PROBES/none/src/main.rs"
probe_main "f64" > "$PROBES/f64/src/main.rs"
probe_main "f64 Interval" > "$PROBES/both/src/main.rs"

# Each build below is first done once untimed, with the same `-p` as when
# timed: cargo unifies features per invocation, so `-p vitrum-models` alone
# may need other builds of shared dependencies than `-p vitrum-cli`.
echo "== warming up $CARGO_TARGET_DIR (every dependency, untimed)" >&2
(cd "$ROOT" && cargo build --release --quiet -p vitrum-models && cargo build --release --quiet -p vitrum-cli) >&2
for p in none f64 both; do
    (cd "$PROBES" && cargo build --release --quiet -p "vitrum-probe-$p") >&2
done

# timed DIR LABEL CARGO-ARGS…: a clean build of what the arguments name;
# records wall and CPU time and the crates cargo actually compiled.
declare -A WALL CPU BUILT
timed() {
    local dir="$1" label="$2"; shift 2
    local t0 t1 c0 c1
    t0=$(date +%s.%N)
    # utime + stime + children's cutime + cstime of this shell, in clock ticks
    c0=$(awk '{print $14 + $15 + $16 + $17}' /proc/$$/stat)
    (cd "$dir" && cargo build --release --color never "$@") 2> "$TMP/build.log" \
        || { cat "$TMP/build.log" >&2; exit 1; }
    t1=$(date +%s.%N)
    c1=$(awk '{print $14 + $15 + $16 + $17}' /proc/$$/stat)
    WALL[$label]=$(calc "$t1 - $t0")
    CPU[$label]=$(calc "($c1 - $c0) / $(getconf CLK_TCK)")
    BUILT[$label]=$(awk '$1 == "Compiling" { printf "%s%s", sep, $2; sep = ", " }' "$TMP/build.log")
    printf '   %-7s %6.1f s wall, %6.1f s CPU, compiled: %s (load average now %s)\n' "$label" "${WALL[$label]}" \
        "${CPU[$label]}" "${BUILT[$label]}" "$(cut -d' ' -f1-3 /proc/loadavg)" >&2
}
LOAD_BEFORE=$(cut -d' ' -f1-3 /proc/loadavg)
echo "== timing clean builds (load average before: $LOAD_BEFORE)" >&2
(cd "$ROOT" && cargo clean --release --quiet -p vitrum-models) >&2
timed "$ROOT" models -p vitrum-models
(cd "$ROOT" && cargo clean --release --quiet -p vitrum-models) >&2
timed "$ROOT" cli -p vitrum-cli
# `cargo clean -p vitrum-models` may also have removed the probes' copy of it
# (a separate one if their workspace hashes it differently): rebuild, untimed.
for p in none f64 both; do
    (cd "$PROBES" && cargo build --release --quiet -p "vitrum-probe-$p") >&2
done
for p in none f64 both; do
    (cd "$PROBES" && cargo clean --release --quiet -p "vitrum-probe-$p") >&2
    timed "$PROBES" "$p" -p "vitrum-probe-$p"
done

echo
echo "# Clean build times (release; $(nproc) CPUs; load average $LOAD_BEFORE before, $(cut -d' ' -f1-3 /proc/loadavg) after)"
echo
printf '| %-56s | %6s | %6s | %s |\n' "what was built" "wall s" "CPU s" "crates compiled"
printf '| %-56s | %6s | %6s | %s |\n' "---" "---:" "---:" "---"
row() { printf '| %-56s | %6.1f | %6.1f | %s |\n' "$1" "$2" "$3" "${4:-}"; }
row "vitrum-models (expansion + front end, no instantiation)" "${WALL[models]}" "${CPU[models]}" "${BUILT[models]}"
row "vitrum-cli after cleaning vitrum-models (f64 inst.)" "${WALL[cli]}" "${CPU[cli]}" "${BUILT[cli]}"
row "probe none (the model type only)" "${WALL[none]}" "${CPU[none]}" "${BUILT[none]}"
row "probe f64 (all 14 functions on f64)" "${WALL[f64]}" "${CPU[f64]}" "${BUILT[f64]}"
row "probe both (all 14 on f64 and Interval)" "${WALL[both]}" "${CPU[both]}" "${BUILT[both]}"
row "  = f64 instantiation (f64 - none)" "$(calc "${WALL[f64]} - ${WALL[none]}")" "$(calc "${CPU[f64]} - ${CPU[none]}")"
row "  = f64 + Interval instantiation (both - none)" "$(calc "${WALL[both]} - ${WALL[none]}")" "$(calc "${CPU[both]} - ${CPU[none]}")"
