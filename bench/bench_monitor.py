"""The live monitor's latency over real DDS: `python bench/bench_monitor.py [--rate 100] [--duration 60] [--realtime-priority N]`.

Two processes on loopback: `furl-twin monitor` (config/paper.yaml), and this one, which publishes a
healthy turbulent turbine's /wind and /joint_states (analysis.monitor_synth, furling about half of
the time) at `--rate` Hz in real time, each tick's wind first, and receives /twin/residual. The
latency of a measurement is the time from publishing its /joint_states to receiving its residual
(matched by stamp; the system clock, which DDS's timestamps use too): `p50_ms`/`p99_ms`/`max_ms`
when the residual reached this process (rmw's reception timestamp, before this process's own
executor sees it), and the parts: `published_*` up to the monitor's publish (the residual's source
timestamp), `callback_*` up to this process's Python callback (adds this process's dispatch). Prints the JSON summary: residuals received of
those sent (keeping up = all, with no growing backlog), latency p50/p99/max in ms, and the
machine's load average (1 min) before and after (the figure depends on it: on 2 cores shared with
other work, the monitor waits for a core; `--realtime-priority N` runs the monitor with
`furl-twin monitor --realtime-priority N`, its threads on SCHED_FIFO, which needs CAP_SYS_NICE, and
this process's threads too: they stand for the turbine's controller and a consumer of the residual,
and their own waits for a core would be counted otherwise). Targets
(issue 23): keeps up with 100 Hz, p99 <= 5 ms. Figures in docs/monitor.md.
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

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "test"))  # ros_helpers


def main() -> int:
    from geometry_msgs.msg import Vector3Stamped
    from sensor_msgs.msg import JointState

    from furl_twin.analysis.monitor_synth import make_turbine
    from furl_twin.io.config import load_config
    from furl_twin.ros.entry import set_realtime
    from ros_helpers import Probe, Proc, apply_env, isolated_env, pick_domain_id

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rate", type=float, default=100.0)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--realtime-priority", type=int, default=None)
    a = ap.parse_args()
    spec = load_config(ROOT / "config" / "paper.yaml")
    s = make_turbine(spec, "healthy", duration_s=a.duration, rate_hz=a.rate, seed=11, low=11.0, high=11.0)
    with tempfile.TemporaryDirectory(prefix="bench_monitor_") as d:
        env = isolated_env(Path(d), pick_domain_id())
        apply_env(env)
        probe = Probe("bench_monitor")
        got: list = []
        probe.node.create_subscription(JointState, "/twin/residual",
                                       lambda m, info: got.append((time.time_ns(), info, m.header.stamp)), 100_000)
        rt = ["--realtime-priority", str(a.realtime_priority)] if a.realtime_priority else []
        mon = Proc(["monitor", "--config", str(ROOT / "config" / "paper.yaml"), *rt], env, Path(d) / "monitor.log")
        try:
            if not mon.wait_for_output("monitoring", timeout=120):
                print(mon.output(), file=sys.stderr)
                return 1
            pw = probe.node.create_publisher(Vector3Stamped, "/wind", 1000)
            pj = probe.node.create_publisher(JointState, "/joint_states", 1000)
            while pj.get_subscription_count() == 0 or pw.get_subscription_count() == 0:
                time.sleep(0.05)
            if a.realtime_priority:
                set_realtime(a.realtime_priority)
            time.sleep(1.0)
            load_start = os.getloadavg()[0]
            sent: dict[int, int] = {}
            t0 = time.monotonic() + 0.2
            for k in range(s.t.size):
                due = t0 + s.t[k]
                while (left := due - time.monotonic()) > 0:
                    time.sleep(min(left, 0.002))
                ns = int(round(s.t[k] * 1e9))
                w = Vector3Stamped()
                w.header.stamp.sec, w.header.stamp.nanosec = divmod(ns, 1_000_000_000)
                w.vector.x, w.vector.y, w.vector.z = (float(v) for v in s.anemometer[k])
                j = JointState(name=["yaw", "furl", "rotor"], position=[float(s.yaw[k]), float(s.furl[k]), 0.0],
                               velocity=[0.0, 0.0, float(s.rotor_speed[k])], effort=[0.0, 0.0, 0.0])
                j.header.stamp = w.header.stamp
                pw.publish(w)
                sent[ns] = time.time_ns()
                pj.publish(j)
            probe.wait_until(lambda: len(got) >= s.t.size - 1, timeout=30)
            load_end = os.getloadavg()[0]
        finally:
            code = mon.stop()
            probe.close()
    rows = [(sent[st.sec * 1_000_000_000 + st.nanosec], info["source_timestamp"], info["received_timestamp"], t)
            for t, info, st in list(got) if st.sec * 1_000_000_000 + st.nanosec in sent]
    ns = np.array(rows, dtype=np.int64).reshape(-1, 4)
    ms = (ns[:, 1:] - ns[:, :1]) * 1e-6  # published, received, callback: ms after the measurement was sent
    lat = ms[:, 1]
    half = lat[: lat.size // 2]
    out = {"rate_hz": a.rate, "duration_s": a.duration, "realtime_priority": a.realtime_priority, "sent": len(sent), "residuals": int(lat.size),
           "expected": len(sent) - 1, "kept_up": bool(lat.size == len(sent) - 1)}
    for key, col in (("", 1), ("published_", 0), ("callback_", 2)):
        x = ms[:, col]
        out.update({f"{key}p50_ms": float(np.percentile(x, 50)) if x.size else None,
                    f"{key}p99_ms": float(np.percentile(x, 99)) if x.size else None,
                    f"{key}max_ms": float(x.max()) if x.size else None})
    out.update({"p99_first_half_ms": float(np.percentile(half, 99)) if half.size else None,
                "p99_second_half_ms": float(np.percentile(lat[lat.size // 2:], 99)) if lat.size > 1 else None,
                "target_p99_ms": 5.0, "monitor_exit_code": code, "load_avg_1min_start": load_start,
                "load_avg_1min_end": load_end, "cores": os.cpu_count()})
    out["met"] = bool(out["kept_up"] and out["p99_ms"] is not None and out["p99_ms"] <= 5.0)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
