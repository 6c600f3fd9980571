#!/usr/bin/env python3
"""Benchmark of `furl-twin compare` and `furl-twin view` on a 1-hour, 50 Hz bag (targets: <= 30 s each).

    python bench/bench_compare.py [--hours 1] [--rate 50] [--keep DIR]

Makes the bag with the twin (paper turbine, turbulent:12,0.15), then times each command as a user
runs it (a fresh `python -m furl_twin` process: start-up, bag reading, twin, metrics, figures, the
side-by-side bag and .rrd) and prints one JSON object and a Markdown table (docs/compare.md).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def make_bag(path: Path, hours: float, rate: float) -> float:
    import numpy as np

    from furl_twin.io.bag import write_run_bag
    from furl_twin.io.config import load_config
    from furl_twin.wind.spec import parse_wind_spec
    from furl_twin.sim.runner import run
    from furl_twin.sim.twin import Twin

    t0 = time.perf_counter()
    duration = 3600.0 * hours
    o = run(Twin(load_config(ROOT / "config" / "paper.yaml")), parse_wind_spec("turbulent:12,0.15,7", duration_s=duration),
            duration, rate_hz=rate).out
    force = np.column_stack([o.force_x[:, 0], o.force_y[:, 0], o.force_z[:, 0]])
    write_run_bag(path, o.t, o.wind[:, 0], o.yaw[:, 0], o.furl[:, 0], o.yaw_rate[:, 0], o.furl_rate[:, 0],
                  o.yaw_moment[:, 0], o.furl_moment[:, 0], force, rotor_speed=o.rotor_speed[:, 0],
                  start_time_ns=1_700_000_000_000_000_000)
    return time.perf_counter() - t0


def timed(args: list[str], env: dict) -> tuple[float, str]:
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "furl_twin", *args], cwd=ROOT, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        raise SystemExit(f"furl-twin {' '.join(args)} failed: {r.stderr.strip()}")
    return wall, r.stdout


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=float, default=1.0)
    ap.add_argument("--rate", type=float, default=50.0)
    ap.add_argument("--keep", metavar="DIR", help="keep the bag and outputs in DIR")
    a = ap.parse_args(argv)
    work = Path(a.keep) if a.keep else Path(tempfile.mkdtemp(prefix="bench_compare_"))
    work.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env.setdefault("RERUN_ANALYTICS", "0")
    for var in ("XDG_CONFIG_HOME", "XDG_DATA_HOME"):
        env.setdefault(var, str(work / var.lower()))
    bag = work / "hour.mcap"
    if bag.exists():
        bag.unlink()
    make_s = make_bag(bag, a.hours, a.rate)
    paper = str(ROOT / "config" / "paper.yaml")
    compare_s, out = timed(["compare", str(bag), "--config", paper, "--out", str(work / "cmp"), "--json"], env)
    summary = json.loads(out)
    compare_nofiles_s, _ = timed(["compare", str(bag), "--config", paper, "--out", str(work / "cmp2"), "--json",
                                  "--no-rrd", "--no-bag"], env)
    view_s, _ = timed(["view", str(bag), "--config", paper, "-o", str(work / "hour.rrd")], env)
    res = {
        "bag": {"hours": a.hours, "rate_hz": a.rate, "joint_samples": summary["n_samples"],
                "size_mb": bag.stat().st_size / 1e6, "make_s": make_s},
        "compare_s": compare_s, "compare_without_bag_and_rrd_s": compare_nofiles_s, "view_s": view_s,
        "rrd_mb": (work / "hour.rrd").stat().st_size / 1e6, "target_s": 30.0,
        "cpu_count": os.cpu_count(),
    }
    print(json.dumps(res, indent=1))
    print()
    print("| command (1 h, 50 Hz bag, %d joint samples, %.0f MB) | wall time [s] | target [s] |" %
          (summary["n_samples"], res["bag"]["size_mb"]))
    print("|---|---|---|")
    print(f"| `compare` (report, figures, side-by-side bag and .rrd) | {compare_s:.1f} | 30 |")
    print(f"| `compare --no-rrd --no-bag` | {compare_nofiles_s:.1f} | |")
    print(f"| `view` ({res['rrd_mb']:.0f} MB .rrd) | {view_s:.1f} | 30 |")
    return 0 if compare_s <= 30.0 and view_s <= 30.0 else 1


if __name__ == "__main__":
    sys.exit(main())
