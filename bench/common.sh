# common.sh — sourced by the bench scripts (run from the repository root).

# The Python of the bench venv ($HOME/.cache/vitrum-bench-venv, created with
# bench/requirements.txt if missing).
bench_python() {
  local venv="$HOME/.cache/vitrum-bench-venv"
  [ -x "$venv/bin/python" ] || { python3 -m venv "$venv" && "$venv/bin/pip" -q install -r bench/requirements.txt; } >&2
  echo "$venv/bin/python"
}

# The case-study scenario with `initial_time = $1`, written to $2.
scenario_with_initial_time() {
  sed "s/^initial_time = .*/initial_time = $1/" models/youbot_glass.toml > "$2"
}
