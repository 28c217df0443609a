#!/usr/bin/env bash
# Set softbo up if needed, then run the main job. (While the nodes are being written this
# shows the installed interfaces; it becomes a whole simulated campaign.)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh"
# shellcheck disable=SC1091
. "$ROOT/scripts/env.sh"
python - <<'PY'
from softbo_msgs.msg import MotionEvent, Settled, TrialRecord, VibrationEnergy
from softbo_msgs.srv import RunTrial
for cls in (MotionEvent, VibrationEnergy, Settled, TrialRecord, RunTrial.Request, RunTrial.Response):
    print(cls.__module__.split('.')[0] + '/' + cls.__name__, cls.get_fields_and_field_types())
PY
