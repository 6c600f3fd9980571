"""Benchmark of the physics core (figures in docs/performance.md): `python bench/bench_core.py`."""
from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from furl_twin.cli.cmd_bench import measure  # noqa: E402

if __name__ == "__main__":
    print(json.dumps(measure(), indent=2))
