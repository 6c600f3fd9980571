"""Cold build of config/swrt.yaml's start-up tables (figures in docs/performance.md):
`python bench/bench_tables.py [--build-only]`. The disk cache is a fresh temporary folder, so every
table is solved; the modal blades' steady tables (blade_flap_static 'modes') and the rotor's response
to shear across the disk (skew_bem.shear_tables: the rigid rows and UnsteadyAero's change to them, as
io.tables builds them for each tip-Mach slab, the slabs sharing each induction solve:
skew_bem.reusing_inflow) are then timed alone, unless --build-only. CPU seconds count every thread;
the 1-min load average before and after says how busy the cores were; `tables_sha256`, a digest of
every table built, stays the same across a change that keeps the tables bit for bit. JSON on stdout."""
from __future__ import annotations

import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))


def _timed(fn) -> tuple[float, float]:
    """(wall s, CPU s of every thread) of fn()."""
    wall, cpu = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - wall, time.process_time() - cpu


def _digest(spec) -> str:
    """sha256 of every table the build made (each array's name, dtype, shape and bytes): a change
    to the builder that keeps it keeps every table bit for bit."""
    import dataclasses
    import hashlib

    import numpy as np

    h = hashlib.sha256()
    for f in dataclasses.fields(spec):
        a = getattr(spec, f.name)
        if isinstance(a, np.ndarray):
            h.update(f"{f.name}{a.dtype}{a.shape}".encode())
            h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def main(build_only: bool = False) -> dict:
    from furl_twin.io import config, tables as cfg
    from furl_twin.io.airfoil import blade_ua_parameters
    from furl_twin.model.rotor import modal_blade, skew_bem, unsteady_airfoil

    load_before = os.getloadavg()[0]
    spec = []
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["XDG_CACHE_HOME"] = tmp
        build = _timed(lambda: spec.append(config.load_config(REPO / "config" / "swrt.yaml")))
    out = {"config": "config/swrt.yaml", "cold_build_wall_s": round(build[0], 1), "cold_build_cpu_s": round(build[1], 1),
           "tables_sha256": _digest(spec[0])}
    if not build_only:
        v = spec[0].values
        blade, options, pitch = cfg.rotor_inputs(v)
        modes = cfg._blade_modes(v)
        system = modal_blade.modal_system(modes, cfg.MODAL_MODES, math.radians(v["blade_flap_axis_deg"]), blade.r)
        ua = blade_ua_parameters(blade, Path(v["blade_file"]).parent)
        modal = _timed(lambda: modal_blade.static_tables(
            blade, system, cfg.MODAL_TSR_GRID, cfg.MODAL_SKEW_GRID, cfg.SKEW_TIP_MACH_GRID, v["speed_of_sound"],
            v["rho"], pitch, options, v["skew_redistribution_factor"], v["skew_end_nodes"] == "aerodyn", ua,
            v["ua_time_step"]))
        factor, fixed = v["skew_redistribution_factor"], v["skew_end_nodes"] == "aerodyn"

        def shear_rows():
            for m in cfg.SKEW_TIP_MACH_GRID:
                loads = unsteady_airfoil.station_coefficients(blade.polars, ua, blade.r, blade.tip_radius, float(m),
                                                              skew_bem.POLAR_GRID)
                k, c = cfg.SKEW_SHEAR_STRIDE, cfg.SKEW_SHEAR_CYCLE_STRIDE
                skew_bem.shear_tables(blade, cfg.SKEW_TSR_GRID[::k], cfg.SKEW_GRID[::k], pitch, options, factor,
                                      cfg.SKEW_AZIMUTH_POINTS, loads, fixed)
                for cycle, lc in (((ua, float(m), v["speed_of_sound"], v["ua_time_step"]), None), (None, loads)):
                    skew_bem.shear_tables(blade, cfg.SKEW_TSR_GRID[::c], cfg.SKEW_GRID[::c], pitch, options, factor,
                                          cfg.SKEW_AZIMUTH_POINTS, lc, fixed, cfg.SKEW_SHEAR_CYCLE_DS, cycle)

        shear = _timed(lambda: skew_bem.reusing_inflow(shear_rows))
        nodes = cfg.MODAL_TSR_GRID.size * cfg.MODAL_SKEW_GRID.size * cfg.SKEW_TIP_MACH_GRID.size
        out.update({"modal_tables_wall_s": round(modal[0], 1), "modal_tables_cpu_s": round(modal[1], 1),
                    "modal_nodes": int(nodes), "shear_rows_wall_s": round(shear[0], 1),
                    "shear_rows_cpu_s": round(shear[1], 1)})
    out.update({"cpus": os.cpu_count(), "load_1min_before": round(load_before, 1),
                "load_1min_after": round(os.getloadavg()[0], 1)})
    return out


if __name__ == "__main__":
    print(json.dumps(main(build_only="--build-only" in sys.argv[1:]), indent=2))
