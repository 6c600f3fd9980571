"""Benchmarks of the ROS 2 node suite (issue 4); prints one JSON object, figures go into docs/ros.md.

    python bench/bench_ros.py            # the full set: 60 s each (about 4 minutes)
    python bench/bench_ros.py --seconds 10 --only sim,fleet

- sim: `furl-twin sim` at 1000 Hz in its own process, seen from this one over DDS (and again with
  `realtime_priority:=10`, SCHED_FIFO for the step thread, when allowed): achieved rate,
  period jitter (measured in the sim: |tick start interval - 1 ms|, and at the receiver), overruns
  (all, and after the first second), resident memory, and the time from process start to the first
  /joint_states message.
- recorder: sim and wind node at 1000 Hz (/joint_states, /rotor/thrust, /wind) recorded by
  `furl-twin record`; every recorded stamp grid is checked for gaps (messages lost) and the
  recorder's resident memory is sampled over the run.
- fleet: `furl-twin up --fleet 100 --rate 50`: overrun fraction and CPU per turbine.

Every process runs with localhost-only discovery in its own ROS domain and temp folders. The
machine may be shared: the JSON holds the load average before and after each part.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test"))  # ros_helpers

from ros_helpers import Probe, Proc, apply_env, isolated_env, pick_domain_id  # noqa: E402


def _proc_mb(pid: int, key: str) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith(key + ":"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


class MemorySampler:
    """Samples a process's resident memory and the load average every `period` seconds in a
    background thread, (t s, RSS MB, 1-min load) each, until the process is gone."""

    def __init__(self, pid: int, period: float = 1.0):
        self.pid, self.period = pid, period
        self.samples: list[tuple[float, float, float]] = []
        self._stop = threading.Event()
        self._t = threading.Thread(target=self._run, daemon=True)
        self._t.start()

    def _run(self) -> None:
        t0 = time.monotonic()
        while not self._stop.wait(self.period):
            mb = _proc_mb(self.pid, "VmRSS")
            if mb is None:
                return
            self.samples.append((time.monotonic() - t0, mb, os.getloadavg()[0]))

    def stop(self) -> dict:
        self._stop.set()
        self._t.join()
        if not self.samples:
            return {}
        t, mb, _ = np.array(self.samples).T
        half = len(mb) // 2
        return {"rss_max_mb": float(mb.max()), "rss_first_half_mean_mb": float(mb[:half].mean()) if half else None,
                "rss_second_half_mean_mb": float(mb[half:].mean()),
                "rss_slope_mb_per_min": float(np.polyfit(t, mb, 1)[0] * 60) if len(mb) > 2 else None}


def _json_line(text: str) -> dict:
    return json.loads([ln for ln in text.splitlines() if ln.startswith("{")][-1])


def _stamp(m) -> int:
    return m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec


def _load() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def bench_sim(tmp: Path, seconds: float, rate: float = 1000.0, priority: int = 0) -> dict:
    from sensor_msgs.msg import JointState

    env = isolated_env(tmp / "sim", pick_domain_id())
    apply_env(env)
    probe = Probe("bench_sim_probe")
    js = probe.collect(JointState, "/joint_states", depth=5000)
    load0 = _load()
    t0 = time.monotonic()
    sim = Proc(["sim", "--wind", "sine:10,3,50", "--rate", str(rate), "--duration", str(seconds), "--json",
                "--ros-args", "-p", f"realtime_priority:={priority}"], env, tmp / f"sim_{priority}.log")
    mem = MemorySampler(sim.p.pid)
    probe.wait_until(lambda: len(js) > 0, timeout=60)
    first = js[0][0] - t0 if js else None
    code = sim.wait(timeout=seconds + 120)
    rss = mem.stop()
    probe.close()
    status = _json_line(sim.output())
    arrival = np.array([t for t, _ in js])
    stamps = np.array([_stamp(m) for _, m in js])
    start = arrival[0] + 1.0  # after the first second
    sel = arrival >= start
    recv_period = np.diff(arrival[sel])
    return {
        "exit_code": code, "rate_hz": rate, "seconds": seconds, "realtime_priority": priority,
        "achieved_rate_hz": (len(stamps) - 1) / ((stamps[-1] - stamps[0]) * 1e-9) if len(stamps) > 1 else None,
        "achieved_rate_wall_hz": (len(arrival) - 1) / (arrival[-1] - arrival[0]) if len(arrival) > 1 else None,
        "received": int(len(js)), "ticks": status["ticks"],
        "lost_at_receiver": int(round((stamps[-1] - stamps[0]) * rate * 1e-9)) + 1 - len(stamps),
        "period_jitter_p99_ms": status["period_jitter_p99_ms"], "period_jitter_max_ms": status["period_jitter_max_ms"],
        "lateness_p99_ms": status["lateness_p99_ms"], "tick_work_p99_ms": status["work_p99_ms"],
        "receiver_period_jitter_p99_ms": float(np.percentile(np.abs(recv_period - 1.0 / rate), 99) * 1e3),
        "overruns": status["overruns"], "overruns_after_1s": status["overruns_after_1s"], "slips": status["slips"],
        "first_message_s": first, "sim_max_rss_mb": status["max_rss_mb"], **{f"sim_{k}": v for k, v in rss.items()},
        "load_before": load0, "load_after": _load(),
    }


def bench_recorder(tmp: Path, seconds: float, rate: float = 1000.0) -> dict:
    from rosbags.highlevel import AnyReader

    env = isolated_env(tmp / "rec", pick_domain_id())
    bag = tmp / "bench_bag"
    load0 = _load()
    rec = Proc(["record", "-o", str(bag), "--json"], env, tmp / "rec.log")
    rec.wait_for_output("recording all", timeout=60)
    mem = MemorySampler(rec.p.pid, period=2.0)
    wind = Proc(["wind", "--wind", "turbulent:10,0.15,1", "--rate", str(rate), "--json",
                 "--ros-args", "-p", "wait_subscribers:=1"], env, tmp / "wind.log")
    rec.wait_for_output("recording /wind", timeout=60)
    sim = Proc(["sim", "--rate", str(rate), "--duration", str(seconds), "--json",
                "--ros-args", "-p", "wait_subscribers:=1"], env, tmp / "sim2.log")
    sim_code = sim.wait(timeout=seconds + 120)
    wind.stop()
    time.sleep(1.0)
    rec_code = rec.stop(timeout=30)
    rss = mem.stop()
    with AnyReader([bag]) as r:
        counts = {c.topic: c.msgcount for c in r.connections}
        js = [c for c in r.connections if c.topic == "/joint_states"]
        st = np.sort(np.array([_stamp(r.deserialize(raw, c.msgtype)) for c, _, raw in r.messages(connections=js)]))
    d = np.diff(st)
    gaps = [(round(float((st[i] - st[0]) * 1e-9), 3), int(round(d[i] * rate * 1e-9)) - 1)
            for i in np.nonzero(d > 1.5e9 / rate)[0][:20]]
    sim_status, wind_status = _json_line(sim.output()), _json_line(wind.output())
    # the sim and the wind node start publishing only once the recorder subscribed: every message
    # they published must be in the bag
    published = {"/joint_states": sim_status["ticks"] + 1, "/rotor/thrust": sim_status["ticks"] + 1,
                 "/wind": wind_status["published"]}
    lost = {t: published[t] - counts.get(t, 0) for t in published}
    return {"exit_codes": {"sim": sim_code, "recorder": rec_code}, "rate_hz": rate, "seconds": seconds,
            "published": published, "recorded": {t: counts.get(t, 0) for t in published}, "lost": lost,
            "recorded_total": sum(counts.values()), "joint_states_gaps_at_s_missing": gaps, **{f"recorder_{k}": v for k, v in rss.items()},
            "load_before": load0, "load_after": _load()}


def bench_fleet(tmp: Path, seconds: float, n: int = 100, rate: float = 50.0) -> dict:
    env = isolated_env(tmp / "fleet", pick_domain_id())
    load0 = _load()
    up = Proc(["up", "--fleet", str(n), "--rate", str(rate), "--duration", str(seconds), "--fleet-offset", "1",
               "--json"], env, tmp / "fleet.log")
    code = up.wait(timeout=seconds + 180)
    s = _json_line(up.output())
    keep = ("turbines", "rate_hz", "ticks", "overruns", "overrun_fraction", "slips", "lateness_p99_ms",
            "tick_work_p99_ms", "tick_work_max_ms", "cpu_s", "wall_time_s", "cpu_percent_per_turbine", "max_rss_mb")
    return {"exit_code": code, **{k: s[k] for k in keep}, "load_before": load0, "load_after": _load()}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="length of each run (default 60 s)")
    ap.add_argument("--recorder-seconds", type=float, default=None, help="length of the recorder run (default --seconds)")
    ap.add_argument("--keep", default=None, help="make the temp folder in this folder (and look at it afterwards)")
    ap.add_argument("--only", default="sim,sim_fifo,recorder,fleet",
                    help="comma-separated subset of sim, sim_fifo (the sim under SCHED_FIFO: needs root), recorder, fleet")
    a = ap.parse_args()
    parts = [p.strip() for p in a.only.split(",") if p.strip()]
    out = {"machine": {"cpus": os.cpu_count(), "load_at_start": _load()}}
    with tempfile.TemporaryDirectory(prefix="furl_twin_bench_ros_", dir=a.keep) as d:
        tmp = Path(d)
        if "sim" in parts:
            out["sim_1000hz"] = bench_sim(tmp, a.seconds)
        if "sim_fifo" in parts:
            out["sim_1000hz_fifo"] = bench_sim(tmp, a.seconds, priority=10)
        if "recorder" in parts:
            out["recorder_1000hz_3_topics"] = bench_recorder(tmp, a.recorder_seconds or a.seconds)
        if "fleet" in parts:
            out["up_fleet_100_50hz"] = bench_fleet(tmp, a.seconds)
    print(json.dumps(out, indent=1, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
