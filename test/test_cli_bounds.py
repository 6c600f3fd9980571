"""Bounded work for every number a user types: wind speeds, turbulence steps and windows, run
length and rate give one line and exit 2, never a MemoryError, a traceback or a silent NaN."""
from __future__ import annotations

import subprocess
import sys

import pytest

from furl_twin.errors import WindError
from furl_twin.wind.spec import parse_wind_spec
from paths import REPO

CASES = [
    (["--wind", "constant:1e300"], "V must be in [0, 100] m/s"),
    (["--wind", "constant:1000"], "V must be in [0, 100] m/s"),
    (["--wind", "sine:90,20,50"], "DV must be in"),
    (["--wind", "turbulent:10,0.15,dt=1e-9"], "dt must be in [0.001, 0.05] s"),
    (["--wind", "turbulent:10,0.15,window=1e9"], "more than 16777216"),
    (["--duration", "1e12"], "more than 10000000"),
    (["--rate", "1e9"], "more than 10000000"),
    (["--rate", "1e-9"], "gives no output interval"),
]


@pytest.mark.parametrize("args,message", CASES, ids=[" ".join(a) for a, _ in CASES])
def test_run_refuses_unbounded_work_in_one_line(args, message):
    cmd = [sys.executable, "-m", "furl_twin", "run", "--duration", "10", *args, "--json"]
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO, timeout=120)
    assert r.returncode == 2, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if not ln.startswith("furl-twin run: compiling")]
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in r.stderr, r.stderr
    assert r.stdout == ""


def test_largest_wind_is_accepted_and_physical():
    w = parse_wind_spec("constant:100")
    assert float(w.speed(0.0)) == 100.0
    with pytest.raises(WindError, match="V_HIGH"):
        parse_wind_spec("updown:5,150,60")
