#!/usr/bin/env bash
# Create .venv (or $FURL_TWIN_VENV) and install furl_twin with every dependency, ROS 2 wheels included.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${FURL_TWIN_VENV:-.venv}"
PY="${PYTHON:-python3}"
if [ ! -x "$VENV/bin/python" ]; then
  "$PY" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install --quiet --upgrade pip
"$VENV/bin/python" -m pip install --quiet -e '.[dev]'
echo "furl_twin installed in $VENV"
