"""Benchmark of the design analysis on config/paper.yaml (targets of issue 3).

    .venv/bin/python bench/bench_analysis.py [--repeat N] [--json]

Targets: one design-point sweep <= 5 s; the full roadmap (8 parameters x >= 7 values, up and
down, 0.25 m/s) <= 60 s with the transient method and <= 10 s with continuation, on 2 cores.
Times are wall-clock, best of --repeat runs, after a warm-up run that loads the numba cache.
The local-process figures include starting the worker pool (as a command does).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def _time(fn, repeat: int) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    from furl_twin.analysis import cases as C
    from furl_twin.analysis.parallel import InProcess, LocalProcesses
    from furl_twin.analysis.roadmap import roadmap
    from furl_twin.analysis.sweep import sweep
    from furl_twin.io.config import load_config

    spec = load_config(None)
    grid = C.parse_wind(None)
    design = C.make_cases(spec, None, None)
    sweep(design, grid[:8], tc=True)  # warm-up: numba cache
    rows = []

    def add(name, target, fn):
        t, out = _time(fn, args.repeat)
        rows.append({"benchmark": name, "seconds": round(t, 3), "target_s": target, "ok": t <= target, "out": out})

    add("design-point sweep, transient (+ T_c)", 5.0, lambda: sweep(design, grid, method="transient", tc=True))
    add("design-point sweep, continuation (+ T_c)", 5.0, lambda: sweep(design, grid, method="continuation", tc=True))
    add("roadmap, transient, in-process", 60.0, lambda: roadmap(spec, method="transient", executor=InProcess()))

    def procs():
        ex = LocalProcesses(2)
        try:
            return roadmap(spec, method="transient", executor=ex)
        finally:
            ex.close()

    add("roadmap, transient, 2 local processes", 60.0, procs)
    add("roadmap, continuation, in-process", 10.0, lambda: roadmap(spec, method="continuation", executor=InProcess()))
    for r in rows:
        out = r.pop("out")
        if hasattr(out, "cases"):
            r["cases"] = len(out.cases)
            r["steady_states"] = sum(len(c.up) + len(c.down) for c in out.result.curves)
        else:
            c = out.curves[0]
            r["v_enter"], r["v_exit"] = c.v_enter, c.v_exit
    info = {"cpus": os.cpu_count(), "load_avg_1min": round(os.getloadavg()[0], 2), "grid": [4.0, 25.0, 0.25]}
    if args.json:
        print(json.dumps({"machine": info, "results": rows}, indent=1))
    else:
        print(f"machine: {info['cpus']} cpus, 1-min load average {info['load_avg_1min']} (shared machine)")
        print("| benchmark | seconds | target | cases | steady states |")
        print("|---|---|---|---|---|")
        for r in rows:
            print(f"| {r['benchmark']} | {r['seconds']:.2f} | <= {r['target_s']:g} s {'ok' if r['ok'] else 'MISSED'} | "
                  f"{r.get('cases', 1)} | {r.get('steady_states', 2 * grid.size)} |")
    return 0 if all(r["ok"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
