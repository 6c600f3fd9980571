"""Detection delays, causes and the wind soft sensor of `furl-twin monitor` on fault bags:
`python bench/bench_monitor_faults.py [--seeds 2 3] [--parts faults soft shear]`.

The set-up of test/test_monitor.py: thresholds learned on 400 s of a healthy turbine of seed 1;
for each seed, 150 s bags of each fault injected at 40 s (mean wind 8 m/s, rising to 12.5 m/s
from 60 s to 90 s, turbulence 12 %; analysis.monitor_synth). Prints a markdown table per seed:
the first time the same turbine healthy would furl past 5 deg, the first alarm (its time, level,
code), the cause named, the delays of the first alarm and of the first ERROR after that furling
wind (negative: before it), and the wind soft sensor's RMS error while the tail furls, with and
without the rotor speed measured, and the horizontal shear estimate in sheared winds (truth known:
the twin in a linear field, 300 s at 9 m/s mean, turbulence 12 %, seed 5; the mean and standard
deviation of the estimate after 100 s). Figures in docs/monitor.md.

`--turbine swrt`: the same on config/swrt.yaml (the filter with the rotor speed a state; tuning
config/monitor/swrt_tuning.yaml), the mean wind rising from 12 to 19 m/s (the SWRT furls from about
17 m/s), the turbine settled for 30 s before each record, its faults (SWRT_FAULTS); with the
monitor's speed: CPU time per measurement and × real time over each bag.
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
FAULTS = ("healthy", "tail_locked", "hinge_friction", "fin_damaged", "yaw_friction", "furl_sensor_stuck",
          "yaw_sensor_offset")
SWRT_FAULTS = ("healthy", "tail_locked", "fin_lost", "fin_damaged", "rotor_sensor_stuck")
SWRT_WIND = dict(low=12.0, high=19.0, settle_s=30.0)  # as test/test_monitor_swrt.py


def main() -> int:
    from furl_twin.analysis.monitor import learn, read_trace, run_trace
    from furl_twin.analysis.monitor_synth import make_turbine, write_bag
    from furl_twin.io.config import load_config

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[2, 3])
    ap.add_argument("--parts", nargs="+", choices=("faults", "soft", "shear"), default=["faults", "soft", "shear"])
    ap.add_argument("--turbine", choices=("paper", "swrt"), default="paper")
    a = ap.parse_args()
    spec = load_config(ROOT / "config" / f"{a.turbine}.yaml")
    if a.turbine == "swrt":
        return swrt(spec, a.seeds)
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        if "shear" in a.parts:
            print("horizontal shear (1/s): truth, estimate mean and std after 100 s")
            for shear in (0.3, 0.0, -0.2):
                s = make_turbine(spec, "healthy", duration_s=300.0, seed=5, low=9.0, high=9.0, horizontal_shear=shear)
                r = run_trace(spec, read_trace(write_bag(d / f"shear_{shear}.mcap", s)))
                h = r.shear[r.t > 100.0]
                print(f"  {shear:+.2f}: {h.mean():+.3f} ± {h.std():.3f}", flush=True)
        if "faults" not in a.parts and "soft" not in a.parts:
            return 0
        th = learn(spec, read_trace(write_bag(d / "learn.mcap", make_turbine(spec, "healthy", duration_s=400.0, seed=1))))
        print(f"thresholds: fault CUSUM {th.cusum_warn:.0f}/{th.cusum_error:.0f}, residual CUSUM "
              f"{th.residual_warn:.0f}/{th.residual_error:.0f} (WARN/ERROR)\n")
        for seed in a.seeds if "faults" in a.parts else ():
            print(f"seed {seed}\n\n| fault | furling wind (s) | first alarm | cause | delay (s) | ERROR delay (s) |\n"
                  "|---|---|---|---|---|---|")
            for fault in FAULTS:
                s = make_turbine(spec, fault, duration_s=150.0, seed=seed)
                r = run_trace(spec, read_trace(write_bag(d / f"{fault}_{seed}.mcap", s)), th)
                furls = s.first_furl_s(s.fault_s)
                raised = [x for x in r.alarms if x.level != "OK"]
                err = next((x for x in raised if x.level == "ERROR"), None)
                named = [x.code for x in raised if x.code != "MODEL_MISMATCH"] or [x.code for x in raised] or ["-"]
                first = f"{raised[0].t_s:.2f} s {raised[0].level} {raised[0].code}" if raised else "none"
                delay = f"{raised[0].t_s - furls:+.2f}" if raised else "-"
                edelay = f"{err.t_s - furls:+.2f}" if err else "-"
                print(f"| {fault} | {furls:.2f} | {first} | {named[0]} | {delay} | {edelay} |", flush=True)
            print()
        if "soft" not in a.parts:
            return 0
        print("wind soft sensor, RMS error while the tail furls (healthy, seed 4, 150 s):")
        s = make_turbine(spec, "healthy", duration_s=150.0, seed=4)
        for rotor in (True, False):
            r = run_trace(spec, read_trace(write_bag(d / f"soft_{rotor}.mcap", s, rotor=rotor)))
            true = np.interp(r.t, s.t, s.wind_speed)
            furled = np.interp(r.t, s.t, s.healthy_furl) > math.radians(5.0)
            anem = np.interp(r.t, s.t, np.hypot(s.anemometer[:, 0], s.anemometer[:, 1]))
            rms = math.sqrt(np.mean((r.wind_speed - true)[furled] ** 2))
            araw = math.sqrt(np.mean((anem - true)[furled] ** 2))
            print(f"  rotor speed {'measured' if rotor else 'not measured'}: {rms:.2f} m/s "
                  f"(the anemometer itself: {araw:.2f} m/s; {furled.sum()} samples furled)")
    return 0


def swrt(spec, seeds: list[int]) -> int:
    """The fault table and the monitor's speed on the SWRT (`--turbine swrt`)."""
    import time

    import yaml

    from furl_twin.analysis.monitor import learn, read_trace, run_trace
    from furl_twin.analysis.monitor_synth import make_turbine, write_bag
    from furl_twin.analysis.observer import ObserverTuning

    tuning = ObserverTuning.from_mapping(yaml.safe_load((ROOT / "config" / "monitor" / "swrt_tuning.yaml").read_text()))
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        s = make_turbine(spec, "healthy", duration_s=400.0, seed=1, **SWRT_WIND)
        th = learn(spec, read_trace(write_bag(d / "learn.mcap", s)), tuning)
        print(f"thresholds: fault CUSUM {th.cusum_warn:.0f}/{th.cusum_error:.0f}, residual CUSUM "
              f"{th.residual_warn:.0f}/{th.residual_error:.0f} (WARN/ERROR)\n")
        cpu, samples, span = 0.0, 0, 0.0
        for seed in seeds:
            print(f"seed {seed}\n\n| fault | furling wind (s) | first alarm | cause named (at) | delay (s) | ERROR delay (s) | "
                  "rotor residual rms / mean (rpm) |\n|---|---|---|---|---|---|---|")
            for fault in SWRT_FAULTS:
                s = make_turbine(spec, fault, duration_s=150.0, seed=seed, **SWRT_WIND)
                m = read_trace(write_bag(d / f"{fault}_{seed}.mcap", s))
                c0 = time.process_time()
                r = run_trace(spec, m, th, tuning)
                cpu += time.process_time() - c0
                samples, span = samples + r.t.size, span + m.duration_s
                furls = s.first_furl_s(s.fault_s)
                raised = [x for x in r.alarms if x.level != "OK"]
                err = next((x for x in raised if x.level == "ERROR"), None)
                named = [x for x in raised if x.code != "MODEL_MISMATCH"] or raised
                first = f"{raised[0].t_s:.2f} s {raised[0].level} {raised[0].code}" if raised else "none"
                cause = f"{named[0].code} ({named[0].t_s:.2f} s)" if named else "-"
                delay = f"{raised[0].t_s - furls:+.2f}" if raised else "-"
                edelay = f"{err.t_s - furls:+.2f}" if err else "-"
                rr = r.summary()["residual"]["rotor_speed_rpm"]
                print(f"| {fault} | {furls:.2f} | {first} | {cause} | {delay} | {edelay} | {rr['rms']:.2f} / {rr['mean']:+.2f} |",
                      flush=True)
            print()
        print(f"speed: {1e3 * cpu / samples:.2f} ms of CPU per measurement, {span / cpu:.0f}x real time "
              f"({samples} measurements at 20 Hz, `run_trace`)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
