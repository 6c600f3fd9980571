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


def _batch(config: str, n: int, duration: float, repeat: int) -> dict:
    from furl_twin.io.config import load_config
    from furl_twin.wind.spec import parse_wind_spec
    from furl_twin.sim.twin import Twin

    spec = load_config(config)
    mts = np.linspace(7.0, 14.0, n)
    overrides = [{"MT": float(m), "gamma_deg": 10.0 + 10.0 * (j % 5) / 4} for j, m in enumerate(mts)]
    t = np.arange(int(duration * 100)) / 100.0
    w = parse_wind_spec("sine:12,3,50").velocity(t)
    best = None
    tw = Twin(spec, n=n, overrides=overrides)
    tw.warm_up()
    buf = tw.output_buffer(t.size)
    for _ in range(repeat):
        tw.reset()
        t0 = time.perf_counter()
        tw.advance(w, 0.01, out=buf)
        el = time.perf_counter() - t0
        best = el if best is None else min(best, el)
    return {"config": os.path.basename(config), "turbines": n, "sim_time_s": duration, "wall_time_s": best,
            "twin_seconds_per_wall_second": n * duration / best, "cores": os.cpu_count()}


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
    buf = tw.output_buffer(t.size)
    best = cpu = None
    for _ in range(repeat):
        tw.reset()
        t0, c0 = time.perf_counter(), time.process_time()
        tw.advance(w, 0.01, out=buf)
        el, ce = time.perf_counter() - t0, time.process_time() - c0
        best = el if best is None else min(best, el)
        cpu = ce if cpu is None else min(cpu, ce)
    return {"config": os.path.basename(config), "wind": "turbulent:15,0.15 + shear (linear field)",
            "sim_time_s": duration, "wall_time_s": best, "realtime_factor": duration / best, "cpu_time_s": cpu,
            "cpu_realtime_factor": duration / max(cpu, 1e-9), "physics_dt_s": tw.dt, "output_rate_hz": 100.0}


def measure(duration: float = 600.0, batch: int = 100, repeat: int = 3) -> dict:
    """The figures the issues set targets for: ≥ 2000× single (the SWRT ≥ 5000×, also in a wind that
    varies across its rotor), ≥ 20 000 twin-s/s for a batch of 100. Single twins also give their factor per CPU second, which a busy VM's stolen time
    does not lower."""
    from furl_twin.io.config import config_dir

    d = config_dir()
    out = {"single": [_single(str(d / "paper.yaml"), "sine:10,3,50", duration, repeat)]}
    if (d / "swrt.yaml").exists():
        out["single"].append(_single(str(d / "swrt.yaml"), "turbulent:15,0.15", duration, repeat))
        out["single"].append(_single(str(d / "swrt.yaml"), "turbulent:15,0.15", duration, repeat, rotor_aero="cos2"))
        out["single"].append(_field(str(d / "swrt.yaml"), duration, repeat))
    out["batch"] = _batch(str(d / "paper.yaml"), batch, 60.0, repeat)
    out["targets"] = {"single_realtime_factor": 2000.0, "batch_twin_seconds_per_wall_second": 20000.0}
    return out


def run(args) -> int:
    res = measure(args.duration, args.batch, args.repeat)
    if args.json:
        print_json(res)
    else:
        for s in res["single"]:
            print(f"{s['config']:12s} {s['wind']:20s} {s['realtime_factor']:10.0f}x real time, {s['cpu_realtime_factor']:.0f}x "
                  f"per CPU second (step {s['physics_dt_s'] * 1e3:.2f} ms)")
        b = res["batch"]
        print(f"batch of {b['turbines']}: {b['twin_seconds_per_wall_second']:.0f} twin-seconds per wall second on {b['cores']} cores")
    return 0
