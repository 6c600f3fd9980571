#!/usr/bin/env bash
# One command for a newcomer: set everything up, then run the paper turbine in a sinusoidal wind.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
VENV="${FURL_TWIN_VENV:-.venv}"
mkdir -p out
BAG="out/demo_$(date +%Y%m%d_%H%M%S).mcap"
"$VENV/bin/furl-twin" run --duration 300 --out "$BAG" --csv "${BAG%.mcap}.csv"
echo "Open the bag in Foxglove or Rerun, or: $VENV/bin/furl-twin view $BAG"
