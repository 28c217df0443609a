#!/usr/bin/env bash
# Set softbo up if needed, then run every test. Extra arguments go to pytest
# (for example: scripts/test.sh tests/optimizer -x).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh"
# shellcheck disable=SC1091
. "$ROOT/scripts/env.sh"
cd "$ROOT"
exec python -m pytest -p no:cacheprovider "${@:-tests}"
