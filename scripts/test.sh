#!/usr/bin/env bash
# The test suite (sets up .venv first if needed); arguments are a pytest selection, e.g.
#   bash scripts/test.sh test/test_cli_run.py -k json      bash scripts/test.sh -m "not ros and not slow"
# DDS stays on loopback, in its own domain (an exported ROS_DOMAIN_ID is used as it is).
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${FURL_TWIN_VENV:-.venv}"
if [ ! -x "$VENV/bin/furl-twin" ] || [ "${CI:-}" = "true" ]; then
  bash scripts/setup.sh
fi
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( 100 + $$ % 100 ))}"
TMP_HOME="$(mktemp -d)"
trap 'rm -rf "$TMP_HOME"' EXIT
export ROS_HOME="$TMP_HOME/ros" XDG_CONFIG_HOME="$TMP_HOME/config" XDG_DATA_HOME="$TMP_HOME/data" XDG_CACHE_HOME="$TMP_HOME/cache"
export RERUN_ANALYTICS=0 MPLBACKEND=Agg
# no selection: testpaths of setup.cfg (test/)
"$VENV/bin/python" -m pytest -q -p no:cacheprovider "$@"
