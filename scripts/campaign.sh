#!/usr/bin/env bash
# Set softbo up if needed, then run one whole simulated campaign: the MuJoCo driver, the camera
# node and the optimiser as separate ROS 2 processes, to a converged optimum. The bag, result
# and report land in a new folder under runs/. Extra arguments go to `bringup`
# (e.g. --max-trials 20, --set method=ba, --params my.yaml; see `bringup --help`).
# `--space extended [--seed S]` runs the same graph in the extended motion space (docs/motion.md):
# input-shaped moves too, tuned to the ringing the camera measures; its budget and stages with
# --set options.budget=N (options.min_repeats, options.probe_trials, options.screen_trials).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh"
# shellcheck disable=SC1091
. "$ROOT/scripts/env.sh"
cd "$ROOT"
# The DDS traffic of a campaign stays on this machine unless the caller says otherwise.
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
# One BLAS thread per process: the GP is small, and threads only fight over the cores.
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"
exec "$(python -c 'from ament_index_python.packages import get_package_prefix as p; print(p("softbo_bringup"))')/lib/softbo_bringup/bringup" "$@"
