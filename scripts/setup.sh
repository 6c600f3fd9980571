#!/usr/bin/env bash
# Create .venv (or $FURL_TWIN_VENV), install furl_twin with every dependency (ROS 2 wheels included),
# and compile the numba kernels into their cache.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${FURL_TWIN_VENV:-.venv}"
PY="${PYTHON:-python3}"
if [ ! -x "$VENV/bin/python" ]; then
  "$PY" -m venv "$VENV"
fi
LOG="$VENV/install.log"
echo "installing furl_twin and its dependencies into $VENV (log: $LOG) ..."
if ! { "$VENV/bin/python" -m pip install --upgrade pip && "$VENV/bin/python" -m pip install -e '.[dev]'; } > "$LOG" 2>&1; then
  tail -n 30 "$LOG" >&2
  echo "setup failed; the whole log is $LOG" >&2
  exit 1
fi
echo "furl_twin installed in $VENV"
# compile and cache the numba kernels now (about 20 s once), so the first run or node starts at once
"$VENV/bin/furl-twin" compile
