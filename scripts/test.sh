#!/usr/bin/env bash
# The test suite (sets up .venv first if needed); arguments are a pytest selection, e.g.
#   bash scripts/test.sh test/test_cli_run.py -k json      bash scripts/test.sh -m "not ros and not slow"
# DDS stays on loopback, in its own domain (an exported ROS_DOMAIN_ID is used as it is; each pytest-xdist
# worker takes its own, test/conftest.py). ROS and XDG config/data folders are temporary; the table cache
# is the checkout's own .cache/ (kept between runs: the shipped configs' tables are built once per
# checkout, by setup's or the `furl-twin compile` below). Tests run on FURL_TWIN_TEST_WORKERS processes (default: the
# CPUs, at most 2; 0: no xdist, one process).
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${FURL_TWIN_VENV:-.venv}"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( 100 + $$ % 100 ))}"
TMP_HOME="$(mktemp -d)"
trap 'rm -rf "$TMP_HOME"' EXIT
export ROS_HOME="$TMP_HOME/ros" XDG_CONFIG_HOME="$TMP_HOME/config" XDG_DATA_HOME="$TMP_HOME/data"
export XDG_CACHE_HOME="$PWD/.cache"
export RERUN_ANALYTICS=0 MPLBACKEND=Agg
if [ ! -x "$VENV/bin/furl-twin" ] || [ "${CI:-}" = "true" ]; then
  bash scripts/setup.sh  # its `furl-twin compile` builds the shipped configs' tables into .cache/
else
  # the shipped configs' tables and the kernels, built now if this checkout's cache lacks them (a line
  # per phase, with progress), so that no test waits for them
  "$VENV/bin/furl-twin" compile
fi
CPUS="$(nproc 2>/dev/null || echo 1)"
WORKERS="${FURL_TWIN_TEST_WORKERS:-$(( CPUS < 2 ? CPUS : 2 ))}"
XDIST=()
if [ "$WORKERS" -gt 1 ]; then
  XDIST=(-n "$WORKERS" --dist loadfile)  # a file's tests on one worker: its module fixtures are made once
fi
# no selection: testpaths of setup.cfg (test/)
"$VENV/bin/python" -m pytest -q -p no:cacheprovider ${XDIST[@]+"${XDIST[@]}"} "$@"
