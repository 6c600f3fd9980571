#!/usr/bin/env bash
# Create .venv (or $FURL_TWIN_VENV), install furl_twin with every dependency (ROS 2 wheels included)
# at the versions of constraints.txt, compile the numba kernels and build the shipped configs' tables
# into their caches. A line per phase; pip's whole output goes to $VENV/install.log.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${FURL_TWIN_VENV:-.venv}"
PY="${PYTHON:-python3}"
START=$SECONDS
phase() { echo "setup [$(( SECONDS - START )) s]: $*"; }
if [ ! -x "$VENV/bin/python" ]; then
  phase "creating the venv $VENV"
  "$PY" -m venv "$VENV"
fi
LOG="$VENV/install.log"
: > "$LOG"
# pip's lines go to the log; on the terminal a line as it starts resolving, every 25 packages, and
# as it installs
progress() {
  local n=0 line pkgs
  while IFS= read -r line; do
    printf '%s\n' "$line" >> "$LOG"
    case "$line" in
      Collecting*)
        n=$(( n + 1 ))
        if [ "$n" -eq 1 ]; then phase "pip: resolving and downloading the dependencies (about 200 packages)"
        elif [ $(( n % 25 )) -eq 0 ]; then phase "pip: $n packages resolved"; fi ;;
      "Installing collected packages: "*)
        IFS=',' read -ra pkgs <<< "${line#*: }"
        phase "pip: installing ${#pkgs[@]} package(s)" ;;
    esac
  done
}
fail() {
  tail -n 30 "$LOG" >&2
  echo "setup failed; the whole log is $LOG" >&2
  exit 1
}
phase "upgrading pip (log: $LOG)"
"$VENV/bin/python" -m pip install --upgrade pip >> "$LOG" 2>&1 || fail
phase "installing furl_twin and its dependencies at the versions of constraints.txt"
"$VENV/bin/python" -m pip install -c constraints.txt -e '.[dev]' 2>&1 | progress || fail
phase "furl_twin installed in $VENV"
# compile and cache the numba kernels and build the shipped configs' rotor tables now (each says what
# it builds, with its progress), so the first run or node starts at once
"$VENV/bin/furl-twin" compile
phase "done"
