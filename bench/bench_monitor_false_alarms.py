"""False alarms of `furl-twin monitor` over 24 h of healthy turbulent bags:
`python bench/bench_monitor_false_alarms.py [--hours 24] [--learn-s 3600] [--save-thresholds T.yaml]`.

Thresholds are learned (analysis.monitor.learn) on a healthy record of seed 1 (`--learn-s` long,
the mean wind rising from 6 to 13 m/s over the whole record: the winds the hours are monitored in);
then `--hours` healthy bags of one hour each, seeds 101, 102, ..., each with its own mean wind
(7 to 13 m/s, so the tail furls in about half of them; turbulence 12 %), instrumented as analysis.monitor_synth makes them (encoder noise 0.3 deg, an
anemometer 3 % off with 0.3 m/s noise), are written as bags and monitored. Prints one line per
hour and a JSON summary: the false alarms (incidents: an alarm raised from OK) per 24 h, the largest CUSUMs
against the learned limits, and the monitor's speed. The target (issue 23): <= 1 false alarm per 24 h.
`--thresholds T.yaml` uses thresholds learned before (by `--save-thresholds`) and `--first-hour N`
starts at hour N, so that the 24 hours can run as several processes (their alarms add up).
Figures in docs/monitor.md.
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def onsets(alarms) -> list:
    """The alarms that start an incident: a code raised from OK (a WARN that becomes an ERROR is one)."""
    level, out = {}, []
    for a in alarms:
        if a.level != "OK" and level.get(a.code, "OK") == "OK":
            out.append(a)
        level[a.code] = a.level
    return out


def main() -> int:
    from furl_twin.analysis.health import Thresholds
    from furl_twin.analysis.monitor import learn, read_trace, run_trace
    from furl_twin.analysis.monitor_synth import make_turbine, write_bag
    from furl_twin.io.config import load_config

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hours", type=int, default=24)
    ap.add_argument("--learn-s", type=float, default=3600.0)
    ap.add_argument("--config", default=str(ROOT / "config" / "paper.yaml"))
    ap.add_argument("--thresholds", help="thresholds learned before (skip the learning)")
    ap.add_argument("--save-thresholds", help="write the learned thresholds here")
    ap.add_argument("--first-hour", type=int, default=0)
    ap.add_argument("--total-hours", type=int, default=None,
                    help="the hours of the whole study (default --hours): sets each hour's mean wind")
    a = ap.parse_args()
    spec = load_config(a.config)
    total = a.total_hours or a.hours
    with tempfile.TemporaryDirectory(prefix="bench_monitor_") as d:
        if a.thresholds:
            th = Thresholds.load(a.thresholds)
            print(f"thresholds {a.thresholds}: fault CUSUM limits {th.cusum_warn:.1f}/{th.cusum_error:.1f}, residual "
                  f"CUSUM {th.residual_warn:.1f}/{th.residual_error:.1f}", flush=True)
        else:
            s = make_turbine(spec, "healthy", duration_s=a.learn_s, seed=1, low=6.0, high=13.0, rise_start_s=0.0,
                             rise_s=a.learn_s)
            path = write_bag(Path(d) / "learn.mcap", s)
            t0 = time.perf_counter()
            th = learn(spec, read_trace(path))
            learn_wall = time.perf_counter() - t0
            print(f"learned on {a.learn_s:.0f} s of seed 1 in {learn_wall:.0f} s: fault CUSUM limits {th.cusum_warn:.1f}/"
                  f"{th.cusum_error:.1f}, residual CUSUM {th.residual_warn:.1f}/{th.residual_error:.1f}", flush=True)
            if a.save_thresholds:
                th.save(a.save_thresholds)
        alarms, g_max, g0_max, wall, sim = [], 0.0, 0.0, 0.0, 0.0
        for h in range(a.first_hour, a.first_hour + a.hours):
            mean = 7.0 + 6.0 * ((h * 7) % total) / max(total - 1, 1)
            s = make_turbine(spec, "healthy", duration_s=3600.0, seed=101 + h, low=mean, high=mean)
            path = write_bag(Path(d) / f"h{h}.mcap", s)
            t0 = time.perf_counter()
            r = run_trace(spec, read_trace(path), th)
            wall += time.perf_counter() - t0
            sim += r.trace.duration_s
            path.unlink()
            raised = onsets(r.alarms)
            alarms += [{"hour": h, **x.as_dict()} for x in raised]
            hm = r.monitor.health
            g_max, g0_max = max(g_max, hm.g_max), max(g0_max, hm.g0_max)
            print(f"hour {h:2d}: mean wind {mean:5.2f} m/s, furled {100 * (s.healthy_furl > 0.087).mean():3.0f} % of the "
                  f"time, {len(raised)} alarm(s){''.join(f' {x.code} {x.level} at {x.t_s:.0f} s' for x in raised)}, "
                  f"max CUSUM {hm.g_max:.0f} (fault) {hm.g0_max:.0f} (residual)", flush=True)
    per_day = len(alarms) * 24.0 / a.hours
    print(json.dumps({"hours": a.hours, "first_hour": a.first_hour, "alarms": len(alarms), "alarms_per_24h": per_day, "target_per_24h": 1.0,
                      "met": per_day <= 1.0, "max_fault_cusum": g_max, "cusum_warn": th.cusum_warn,
                      "max_residual_cusum": g0_max, "residual_warn": th.residual_warn,
                      "realtime_factor": sim / wall if wall else None, "first_alarms": alarms[:10]}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
