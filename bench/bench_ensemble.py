"""The compare ensemble's speed target (issue 22): `python bench/bench_ensemble.py [--members 50] [--json]`.

A 50-member ensemble of the SWRT over FF16A's bag (125 s, its hub-point /wind only), field
generation included (the constrained factorisation, 50 fields, their disk fits, the batch of 50
twins and the bands; with --model-uncertainty prior each member's drawn inputs, with --model-error
FILE its error processes), in a process where the tables and kernels are already loaded (one small
ensemble first); target ≤ 30 s wall on 2 cores. Beside the wall time the process's CPU time (all
threads: on a machine shared with other work the wall time is longer), and the field generation
alone. Figures in docs/compare.md.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BAG = ROOT / "reference" / "swrt" / "openfast_v5_fullfield" / "SWRT_FF16A.mcap"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--members", type=int, default=50)
    ap.add_argument("--model-uncertainty", choices=("none", "prior"), default="none")
    ap.add_argument("--model-error", metavar="FILE.json", default=None, help="a learned term (compare --learn-model-error)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    from furl_twin.analysis import ensemble as E
    from furl_twin.analysis.model_error import ModelError
    from furl_twin.analysis.trace import MeasuredTrace
    from furl_twin.io.config import load_config

    spec = load_config(ROOT / "config" / "swrt.yaml")
    m = MeasuredTrace.from_bag(BAG)
    E.ensemble(m, spec, 2)
    t0, c0 = time.perf_counter(), time.process_time()
    e = E.ensemble(m, spec, args.members, model_uncertainty=args.model_uncertainty,
                   model_error=ModelError.load(args.model_error) if args.model_error else None)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    from furl_twin.wind.constrained import ConstrainedGenerator

    dt = e.summary["field"]["dt_s"]
    t1, vel = E.hub_series(m, dt)
    trend, resid = E.detrended(vel, dt)
    t0 = time.perf_counter()
    gen = ConstrainedGenerator(vel, dt, hub_height_m=float(spec.values["hub_height"]), radius_m=float(spec.values["R"]),
                               points=E.FIELD_POINTS, trend=trend, reach_m=E.field_reach(spec))
    for i in range(args.members):
        gen.field(i).linear_field(m.t[:1], (0.0, 0.0, float(spec.values["hub_height"])), float(spec.values["R"]))
    gen_s = time.perf_counter() - t0
    out = {"members": args.members, "model_uncertainty": args.model_uncertainty, "model_error": args.model_error,
           "record_s": float(m.t[-1] - m.t[0]), "wall_s": wall, "cpu_s": cpu, "fields_s": gen_s,
           "target_s": 30.0}
    if args.json:
        print(json.dumps(out))
    else:
        print(f"ensemble of {args.members} over {out['record_s']:.0f} s: {wall:.1f} s wall (target 30 s), {cpu:.1f} s "
              f"of CPU (all threads); the fields alone {gen_s:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
