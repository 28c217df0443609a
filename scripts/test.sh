#!/usr/bin/env bash
# Set softbo up if needed, check the code with ruff, then run every test. Extra arguments go to pytest
# (for example: scripts/test.sh tests/optimizer -x).
#   --fast   only the in-process tests (deselects those marked slow): the edit-test loop.
# Tests run in parallel worker processes (pytest-xdist): SOFTBO_TEST_WORKERS of them (default
# 4 for the whole suite, whose multi-process tests mostly wait on wall-clock
# simulation and discovery, 2 for --fast, which computes); `-n 0` runs them in this
# one process, `-n N` overrides. Tests marked `alone` run while no other does.
# Tests that need the real ROS 2 command line (`ros2 launch`, `ros2 param`, tests/cli) use a
# system ROS 2 where /opt/ros/jazzy exists; otherwise the upstream ros2cli/launch wheels from
# SOFTBO_ROS2_CLI_DIR (default: ../shared/vendor/ros2-jazzy-cli beside the clone, as CI has it)
# are installed into .venv/ros2-cli for the tests only. With neither, those tests are skipped
# and say why.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
fast=0
args=()
for a in "$@"; do
  if [ "$a" = --fast ]; then fast=1; else args+=("$a"); fi
done
"$ROOT/scripts/setup.sh"
# shellcheck disable=SC1091
. "$ROOT/scripts/env.sh"
cd "$ROOT"
if ! command -v ros2 >/dev/null 2>&1 || [ "$(command -v ros2)" = "$ROOT/scripts/shims/ros2" ]; then
  cli_dir="${SOFTBO_ROS2_CLI_DIR:-$ROOT/../shared/vendor/ros2-jazzy-cli}"
  if [ -d "$cli_dir/wheels" ] && [ -d "$cli_dir/composition_interfaces" ]; then
    bash "$ROOT/scripts/setup_ros2_cli.sh" "$cli_dir"
    # shellcheck disable=SC1091
    . "$ROOT/.venv/ros2-cli/env.sh"
  else
    echo "[test] no real ROS 2 command line (no /opt/ros/jazzy, no wheels in $cli_dir): tests/cli are skipped" >&2
  fi
fi
# The lint gate (ruff.toml): one style, checked before any test runs.
if ! "$ROOT/.venv/bin/ruff" check --no-cache --quiet "$ROOT" \
    || ! "$ROOT/.venv/bin/ruff" format --check --no-cache --quiet "$ROOT"; then
  echo "[test] ruff found the problems above (ruff format \"$ROOT\" fixes the layout ones)" >&2
  exit 1
fi
WORKERS_FULL=4
WORKERS_FAST=2
markers=()
workers="${SOFTBO_TEST_WORKERS:-$WORKERS_FULL}"
if [ "$fast" = 1 ]; then markers=(-m "not slow"); workers="${SOFTBO_TEST_WORKERS:-$WORKERS_FAST}"; fi
# worksteal: an idle worker takes queued tests from a busy one, so one long campaign test does
# not leave the tests queued behind it waiting.
exec python -m pytest -p no:cacheprovider -n "$workers" --dist worksteal "${markers[@]}" \
  "${args[@]:-tests}"
