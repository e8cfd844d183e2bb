# common.sh — sourced by the bench scripts (run from the repository root).

# The Python of the bench venv ($HOME/.cache/vitrum-bench-venv, created with
# bench/requirements.txt if missing).
bench_python() {
  local venv="$HOME/.cache/vitrum-bench-venv"
  [ -x "$venv/bin/python" ] || { python3 -m venv "$venv" && "$venv/bin/pip" -q install -r bench/requirements.txt; } >&2
  echo "$venv/bin/python"
}

# The case-study scenario as the IPOPT reference transcribes it — path
# constraints at the nodes only — with `initial_time = $1` (if not empty),
# written to $2.
ipopt_scenario() {
  sed -e 's/^path_constraints = .*/path_constraints = "nodes"/' \
    ${1:+-e "s/^initial_time = .*/initial_time = $1/"} models/youbot_glass.toml > "$2"
}
