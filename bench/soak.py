"""Soak benchmark (issue 10): `furl-twin up` at 200 Hz with recording, replaying a wind log, for a long time.

    python bench/soak.py                      # 30 minutes (the figures in docs/performance.md)
    python bench/soak.py --minutes 2 --json out/soak.json

The graph replays `bags/field_wind.csv` (600 s, looped by the wind node's `loop` parameter, so any
duration works) and records every topic into an MCAP bag. While it runs this process

- samples the `up` process's resident memory (VmRSS) and the machine's load average every
  `--period` seconds;
- listens to /joint_states over DDS (loopback, its own domain) and keeps, for every message, the
  wall-clock time it arrived and its stamp: the schedule's drift is how far the arrival times move
  away from the stamps' grid over the run, the mean rate the messages per wall-clock second.

Afterwards the bag is read back with rosbags (an independent reader): every stamped topic must
hold rate × duration + 1 messages on an exact 1/rate grid; `lost` counts what is missing. The
figures are printed as one JSON object and written to `--json` if given.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test"))  # ros_helpers

from bench_ros import MemorySampler  # noqa: E402  (bench/ is the script's folder)
from ros_helpers import Probe, Proc, apply_env, isolated_env, pick_domain_id  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
STAMPED = ("/joint_states", "/wind", "/rotor/thrust")


def _stamp_ns(m) -> int:
    return m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec


def memory_figures(samples: list, publishing_from: float) -> dict:
    """RSS at start (first sample once the graph publishes), end, max, and the trend after the
    first minute of publishing (the start-up allocations are behind it then)."""
    s = [x for x in samples if x[0] >= publishing_from]
    if not s:
        return {}
    t, mb, load = (np.array(c) for c in zip(*s))
    steady = t >= publishing_from + 60.0
    slope = float(np.polyfit(t[steady], mb[steady], 1)[0] * 3600.0) if steady.sum() > 2 else None
    return {"rss_start_mb": float(mb[0]), "rss_end_mb": float(mb[-1]), "rss_max_mb": float(mb.max()),
            "rss_after_1min_mb": float(mb[steady][0]) if steady.any() else None,
            "rss_slope_mb_per_hour_after_1min": slope, "rss_samples": int(len(mb)),
            "load_avg_1min_mean": float(load.mean()), "load_avg_1min_max": float(load.max())}


def schedule_figures(arrivals: np.ndarray, rate: float) -> dict:
    """Drift of the published schedule against the wall clock, from (arrival ns, stamp ns) pairs."""
    if len(arrivals) < 2:
        return {"received": int(len(arrivals))}
    recv, stamp = arrivals[:, 0].astype(np.int64), arrivals[:, 1].astype(np.int64)
    lateness = (recv - stamp) * 1e-9  # wall-clock arrival minus the stamp's grid time
    tw = (recv - recv[0]) * 1e-9
    n = max(1, int(60 * rate))
    slope = float(np.polyfit(tw, lateness, 1)[0]) if len(tw) > 2 else 0.0
    return {"received": int(len(recv)), "mean_rate_hz": float((len(recv) - 1) / tw[-1]),
            "stamp_grid_exact": bool(np.all(np.diff(stamp) == int(round(1e9 / rate)))),
            "lateness_first_min_median_ms": float(np.median(lateness[:n]) * 1e3),
            "lateness_last_min_median_ms": float(np.median(lateness[-n:]) * 1e3),
            "lateness_p99_ms": float(np.percentile(lateness, 99) * 1e3),
            "lateness_max_ms": float(lateness.max() * 1e3),
            "drift_ms": float((np.median(lateness[-n:]) - np.median(lateness[:n])) * 1e3),
            "drift_slope_ms_per_hour": slope * 3600.0 * 1e3}


def bag_figures(bag: Path, rate: float, duration: float) -> dict:
    """Message counts of the recorded bag read with rosbags, against rate × duration + 1 per topic."""
    from rosbags.highlevel import AnyReader

    stamps: dict[str, list[int]] = {}
    counts: dict[str, int] = {}
    with AnyReader([bag]) as r:
        for conn, _, raw in r.messages():
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            if conn.topic in STAMPED:
                stamps.setdefault(conn.topic, []).append(_stamp_ns(r.deserialize(raw, conn.msgtype)))
    expected = int(round(rate * duration)) + 1
    step = int(round(1e9 / rate))
    per_topic = {}
    lost = 0
    for topic in STAMPED:
        st = np.array(stamps.get(topic, []), dtype=np.int64)
        gaps = int(np.sum(np.diff(st) // step - 1)) if len(st) > 1 else 0
        missing = expected - len(st)
        per_topic[topic] = {"messages": int(len(st)), "missing": int(missing), "grid_gaps": gaps,
                            "duplicates": int(len(st) - len(np.unique(st)))}
        lost += max(missing, 0)
    return {"expected_per_topic": expected, "topics": per_topic, "all_counts": counts, "lost": lost,
            "bag_mb": bag.stat().st_size / 1e6}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=30.0, help="simulated (= wall-clock) minutes (default 30)")
    ap.add_argument("--rate", type=float, default=200.0, help="sim and wind rate (default 200 Hz)")
    ap.add_argument("--wind", default=f"log:{REPO / 'bags' / 'field_wind.csv'}", help="the wind log to replay (looped)")
    ap.add_argument("--period", type=float, default=5.0, help="seconds between memory samples (default 5)")
    ap.add_argument("--json", type=Path, help="also write the figures here")
    ap.add_argument("--keep", type=Path, help="keep the bag and the log in this folder (default: a temp folder, removed)")
    a = ap.parse_args()
    duration = a.minutes * 60.0
    with tempfile.TemporaryDirectory(prefix="furl_soak_") as td:
        tmp = a.keep or Path(td)
        tmp.mkdir(parents=True, exist_ok=True)
        bag = tmp / "soak.mcap"
        env = isolated_env(tmp / "home", pick_domain_id())
        env["XDG_CACHE_HOME"] = os.environ.get("XDG_CACHE_HOME", str(tmp / "home" / "cache"))
        apply_env(env)
        from sensor_msgs.msg import JointState

        probe = Probe("furl_twin_soak_probe")
        arrivals = np.zeros((int(a.rate * (duration + 120)) + 16, 2), dtype=np.int64)
        count = [0]

        def on_js(msg) -> None:
            i = count[0]
            if i < len(arrivals):
                arrivals[i] = (time.time_ns(), _stamp_ns(msg))
                count[0] = i + 1

        from rclpy.qos import QoSProfile, ReliabilityPolicy

        probe.node.create_subscription(JointState, "/joint_states", on_js,
                                       QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
        load0 = os.getloadavg()
        t0 = time.monotonic()
        up = Proc(["up", "--wind", a.wind, "--rate", f"{a.rate:g}", "--duration", f"{duration:g}",
                   "--record", str(bag), "--json", "--ros-args", "-p", "furl_twin_wind:loop:=true"],
                  env, tmp / "up.log")
        sampler = MemorySampler(up.p.pid, a.period)
        probe.wait_until(lambda: count[0] > 0, timeout=180)
        publishing_from = time.monotonic() - t0
        try:
            code = up.wait(timeout=duration + 600)
        finally:
            sampler.stop()
            time.sleep(0.5)
            probe.close()
        out = up.output()
        lines = [ln for ln in out.splitlines() if ln.startswith("{")]
        summary = json.loads(lines[-1]) if lines else {}
        figures = {
            "minutes": a.minutes, "rate_hz": a.rate, "wind": a.wind, "exit_code": code, "cpus": os.cpu_count(),
            "load_avg_before": load0, "load_avg_after": os.getloadavg(),
            "start_to_first_message_s": publishing_from,
            "memory": memory_figures(sampler.samples, publishing_from),
            "schedule": schedule_figures(arrivals[:count[0]], a.rate),
            "bag": bag_figures(bag, a.rate, duration) if bag.exists() else None,
            "up_summary": {k: summary.get(k) for k in ("ticks", "overruns", "overrun_fraction", "slips",
                                                       "lateness_p99_ms", "tick_work_p99_ms", "integrator_faults",
                                                       "max_rss_mb", "recorded_messages", "cpu_percent_per_turbine",
                                                       "wall_time_s", "sim_time_s")},
        }
        if code != 0:
            figures["log_tail"] = out.splitlines()[-20:]
    text = json.dumps(figures, indent=1)
    print(text)
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(text + "\n")
    return 0 if code == 0 and figures["bag"] and figures["bag"]["lost"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
