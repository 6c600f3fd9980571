#!/usr/bin/env python3
"""Speed of the I/O and wind paths (wall-clock targets; the unit tests check only their results).

    python bench/bench_io.py [--json]

- one hour at 50 Hz written with write_run_bag (target < 10 s) and read back (joint states +
  wind, target < 6 s);
- the recorder's path, BagWriter.write_raw one message at a time (target > 20 000 msg/s);
- every wind source: 600 000 samples in one velocity() call (target < 50 ms, best of 5);
- one hour of IEC Kaimal turbulence generated (target < 1 s).
Prints a table (or one JSON object) with the machine's load average, since the machine may be shared.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from furl_twin.io.bag import BagWriter, cdr, open_bag, write_run_bag  # noqa: E402
from furl_twin.wind import (Constant, ExtremeOperatingGust, Ramp, Sine, Tabulated, Turbulent,  # noqa: E402
                                UpDown)


def bag_hour(tmp: Path) -> dict:
    n = 3600 * 50
    rng = np.random.default_rng(0)
    t = np.arange(n) / 50
    cols = rng.normal(size=(8, n))
    path = tmp / "hour.mcap"
    t0 = time.perf_counter()
    write_run_bag(path, t, rng.normal(size=(n, 2)), *cols[:6], rng.normal(size=(n, 3)),
                  rotor_angle=cols[6], rotor_speed=cols[7], start_time_ns=1_700_000_000 * 10**9)
    write_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    with open_bag(path) as b:
        b.read_joint_states()
        b.read_wind()
    return {"write_s": write_s, "read_s": time.perf_counter() - t0, "size_mb": path.stat().st_size / 1e6}


def write_raw_rate(tmp: Path) -> float:
    raw = cdr.encode("sensor_msgs/msg/JointState", {"header": cdr.header_of(0), "name": ["yaw", "furl"],
                                                    "position": [1, 2], "velocity": [3, 4], "effort": [5, 6]})
    n = 50_000
    t0 = time.perf_counter()
    with BagWriter(tmp / "rec.mcap") as w:
        w.add_topic("/joint_states", "sensor_msgs/msg/JointState")
        for i in range(n):
            w.write_raw("/joint_states", raw, i * 20_000_000)
    return n / (time.perf_counter() - t0)


def wind_sources() -> dict:
    t = np.arange(600_000) * 1e-3
    sources = {"constant": Constant(7.0), "sine": Sine(10, 2, 50), "ramp": Ramp(5, 15, 100), "updown": UpDown(5, 15, 100),
               "gust": ExtremeOperatingGust(12.0, t_start_s=300.0),
               "tabulated": Tabulated(np.arange(0, 601.0), np.linspace(3, 12, 601), np.zeros(601)),
               "tabulated_loop": Tabulated(np.arange(0, 601.0), np.linspace(3, 12, 601), np.zeros(601), loop=True),
               "turbulent": Turbulent(10, 0.15, 2)}
    return {k: min(timeit.repeat(lambda s=s: s.velocity(t), number=1, repeat=5)) for k, s in sources.items()}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        hour = bag_hour(tmp)
        rate = write_raw_rate(tmp)
    winds = wind_sources()
    t0 = time.perf_counter()
    Turbulent(10.0, 0.15, 11, duration_s=3600.0)
    turb_s = time.perf_counter() - t0
    res = {"cpus": os.cpu_count(), "load_avg_1min": [load0, os.getloadavg()[0]], "bag_hour": hour,
           "write_raw_msg_per_s": rate, "wind_600k_samples_s": winds, "turbulence_hour_s": turb_s}
    checks = {"bag write < 10 s": hour["write_s"] < 10.0, "bag read < 6 s": hour["read_s"] < 6.0,
              "write_raw > 20000 msg/s": rate > 20_000, "wind 600k samples < 50 ms": max(winds.values()) < 0.05,
              "turbulence hour < 1 s": turb_s < 1.0}
    res["targets_met"] = checks
    if args.json:
        print(json.dumps(res))
    else:
        print(f"machine: {res['cpus']} cpus, 1-min load average {load0:.2f} -> {res['load_avg_1min'][1]:.2f}")
        print(f"bag, 1 h at 50 Hz: write {hour['write_s']:.2f} s, read {hour['read_s']:.2f} s ({hour['size_mb']:.1f} MB)")
        print(f"write_raw: {rate:.0f} msg/s; turbulence, 1 h: {turb_s:.2f} s")
        print("wind, 600k samples: " + ", ".join(f"{k} {v * 1e3:.1f} ms" for k, v in winds.items()))
        for k, ok in checks.items():
            print(f"  {k}: {'met' if ok else 'NOT met'}")
    return 0 if all(checks.values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
