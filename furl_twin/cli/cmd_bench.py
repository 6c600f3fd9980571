"""`furl-twin bench`: the physics core's speed figures (single twin and batch)."""
from __future__ import annotations

import os
import time

import numpy as np

from furl_twin.cli.common import print_json

NAME = "bench"
ORDER = 90
HELP = "measure the physics core's speed (real-time factors, batch throughput)"
EXAMPLES = (
    "furl-twin bench --duration 60 --repeat 1 --json",
)


def add_arguments(p) -> None:
    p.add_argument("--duration", type=float, default=600.0, help="simulated seconds per single-twin case (default 600)")
    p.add_argument("--batch", type=int, default=100, help="turbines in the batch case (default 100)")
    p.add_argument("--repeat", type=int, default=3, help="repeats; the best is reported (default 3)")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _single(config: str, wind_spec: str, duration: float, repeat: int, **overrides) -> dict:
    from furl_twin.io.config import load_config
    from furl_twin.wind.spec import parse_wind_spec
    from furl_twin.sim.runner import run
    from furl_twin.sim.twin import Twin

    spec = load_config(config, **overrides)
    wind = parse_wind_spec(wind_spec)
    best = cpu = None
    for _ in range(repeat):
        tw = Twin(spec)
        r = run(tw, wind, duration, rate_hz=100.0)
        best = r.wall_time_s if best is None else min(best, r.wall_time_s)
        cpu = r.cpu_time_s if cpu is None else min(cpu, r.cpu_time_s)
    name = os.path.basename(config) + "".join(f" {k}={v}" for k, v in overrides.items())
    return {"config": name, "wind": wind_spec, "sim_time_s": duration, "wall_time_s": best,
            "realtime_factor": duration / best, "cpu_time_s": cpu, "cpu_realtime_factor": duration / max(cpu, 1e-9),
            "physics_dt_s": tw.dt, "output_rate_hz": 100.0}


#: the batch cases: config, wind, per-member overrides (name -> values across the batch) and the
#: target in twin-seconds per wall second on 2 cores (issue 22)
BATCH_CASES = (
    ("paper.yaml", "sine:12,3,50", lambda j, n: {"MT": 7.0 + 7.0 * j / max(n - 1, 1), "gamma_deg": 10.0 + 2.5 * (j % 5)},
     50_000.0),
    ("swrt.yaml", "turbulent:15,0.15", lambda j, n: {"MT": 86.8 * (0.8 + 0.4 * j / max(n - 1, 1)),
                                                     "vane_area": 1.017 * (0.9 + 0.05 * (j % 5))}, 25_000.0),
)


def _timed(tw, w, buf, repeat: int) -> tuple[float, float]:
    """Best wall and CPU seconds of `repeat` advances of `tw` through `w` (100 Hz) from its initial state."""
    wall = cpu = None
    for _ in range(repeat):
        tw.reset()
        t0, c0 = time.perf_counter(), time.process_time()
        tw.advance(w, 0.01, out=buf)
        el, ce = time.perf_counter() - t0, time.process_time() - c0
        wall = el if wall is None else min(wall, el)
        cpu = ce if cpu is None else min(cpu, ce)
    return wall, cpu


def _batch(config: str, n: int, duration: float, repeat: int, wind_spec: str = "sine:12,3,50", members=None,
           target: float | None = None) -> dict:
    """A batch of n twins of one config with different members (`members(j, n)`: overrides of member j)
    through `duration` s of `wind_spec` at 100 Hz, every column kept, and in the same run one twin of
    the same config and wind through the same step API: the batch's twin-seconds per wall second, per
    CPU second (all threads), and its ratio to the single twin's real-time factor (the machine's
    load cancels in the ratio)."""
    from furl_twin.io.config import load_config
    from furl_twin.wind.spec import parse_wind_spec
    from furl_twin.sim.twin import Twin

    spec = load_config(config)
    members = members or BATCH_CASES[0][2]
    t = np.arange(int(duration * 100)) / 100.0
    w = np.asarray(parse_wind_spec(wind_spec).velocity3(t))
    tw = Twin(spec, n=n, overrides=[members(j, n) for j in range(n)])
    tw.warm_up()
    wall, cpu = _timed(tw, w, tw.output_buffer(t.size), repeat)
    one = Twin(spec)
    one.warm_up()
    one_wall, one_cpu = _timed(one, w, one.output_buffer(t.size), repeat)
    rate = n * duration / wall
    out = {"config": os.path.basename(config), "wind": wind_spec, "turbines": n, "sim_time_s": duration,
           "wall_time_s": wall, "twin_seconds_per_wall_second": rate, "cpu_time_s": cpu,
           "twin_seconds_per_cpu_second": n * duration / max(cpu, 1e-9), "cores": os.cpu_count(),
           "single_realtime_factor": duration / one_wall, "single_cpu_realtime_factor": duration / max(one_cpu, 1e-9),
           "ratio_to_single": rate / (duration / one_wall)}
    if target is not None:
        out.update(target_twin_seconds_per_wall_second=target, met=rate >= target)
    return out


def _field(config: str, duration: float, repeat: int) -> dict:
    """One twin in a wind that varies across its rotor: the hub wind of turbulent:15,0.15 as the
    centre of a linear field (Twin.advance's 12 channels) with SHEAR17's shears, horizontal linear
    0.3 per 5.8 m and vertical power law 0.2 at the hub height, so every step takes the rotor's shear
    loads and the vane's own wind (the field's reading is the wind source's cost, not the twin's)."""
    from furl_twin.io.config import load_config
    from furl_twin.wind.spec import parse_wind_spec
    from furl_twin.sim.runner import initial_outputs
    from furl_twin.sim.twin import Twin

    spec = load_config(config)
    t = np.arange(int(duration * 100)) / 100.0
    w = np.zeros((t.size, 12))
    w[:, :3] = parse_wind_spec("turbulent:15,0.15").velocity3(t)
    speed = np.hypot(w[:, 0], w[:, 1])
    w[:, 6] = speed * 0.3 / 5.8  # ∂u/∂y
    w[:, 9] = speed * 0.2 / float(spec.values["hub_height"])  # ∂u/∂z
    tw = Twin(spec)
    tw.warm_up()
    initial_outputs(tw, w[0])
    best, cpu = _timed(tw, w, tw.output_buffer(t.size), repeat)
    return {"config": os.path.basename(config), "wind": "turbulent:15,0.15 + shear (linear field)",
            "sim_time_s": duration, "wall_time_s": best, "realtime_factor": duration / best, "cpu_time_s": cpu,
            "cpu_realtime_factor": duration / max(cpu, 1e-9), "physics_dt_s": tw.dt, "output_rate_hz": 100.0}


def measure(duration: float = 600.0, batch: int = 100, repeat: int = 3) -> dict:
    """The figures the issues set targets for: ≥ 2000× single (the SWRT ≥ 5000×, also in a wind that
    varies across its rotor); a batch of 100 ≥ 50 000 twin-s/s for the paper turbine and ≥ 25 000 for
    the SWRT (`batches`, each with its single twin from the same run; `batch` is the paper's). Single twins also give their factor per CPU second, which a busy VM's stolen time
    does not lower."""
    from furl_twin.io.config import config_dir

    d = config_dir()
    out = {"single": [_single(str(d / "paper.yaml"), "sine:10,3,50", duration, repeat)]}
    if (d / "swrt.yaml").exists():
        out["single"].append(_single(str(d / "swrt.yaml"), "turbulent:15,0.15", duration, repeat))
        out["single"].append(_single(str(d / "swrt.yaml"), "turbulent:15,0.15", duration, repeat, rotor_aero="cos2"))
        out["single"].append(_field(str(d / "swrt.yaml"), duration, repeat))
    out["batches"] = [_batch(str(d / name), batch, 60.0, repeat, wind, members, target)
                      for name, wind, members, target in BATCH_CASES if (d / name).exists()]
    out["batch"] = out["batches"][0]
    out["targets"] = {"single_realtime_factor": 2000.0, "batch_twin_seconds_per_wall_second": 20000.0,
                      "batch_twin_seconds_per_wall_second_by_config": {c[0]: c[3] for c in BATCH_CASES}}
    return out


def run(args) -> int:
    res = measure(args.duration, args.batch, args.repeat)
    if args.json:
        print_json(res)
    else:
        for s in res["single"]:
            print(f"{s['config']:12s} {s['wind']:20s} {s['realtime_factor']:10.0f}x real time, {s['cpu_realtime_factor']:.0f}x "
                  f"per CPU second (step {s['physics_dt_s'] * 1e3:.2f} ms)")
        for b in res["batches"]:
            print(f"batch of {b['turbines']} {b['config']:10s} {b['wind']:20s} {b['twin_seconds_per_wall_second']:10.0f} "
                  f"twin-seconds per wall second on {b['cores']} cores ({b['twin_seconds_per_cpu_second']:.0f} per CPU "
                  f"second), {b['ratio_to_single']:.2f}x its single twin; target {b['target_twin_seconds_per_wall_second']:.0f}: "
                  f"{'met' if b['met'] else 'not met'}")
    return 0
