"""Cold build of config/swrt.yaml's start-up tables (figures in docs/performance.md):
`python bench/bench_tables.py`. The disk cache is a fresh temporary folder, so every table is solved;
the modal blades' steady tables (blade_flap_static 'modes') and the rotor's response to shear across
the disk (skew_bem.shear_tables: the rigid rows and UnsteadyAero's change to them, as io.tables
builds them for each tip-Mach slab) are also timed alone. JSON on stdout."""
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


def main() -> dict:
    from furl_twin.io import config, tables as cfg
    from furl_twin.io.airfoil import blade_ua_parameters
    from furl_twin.model.rotor import modal_blade, skew_bem, unsteady_airfoil

    with tempfile.TemporaryDirectory() as tmp:
        os.environ["XDG_CACHE_HOME"] = tmp
        wall, cpu = time.perf_counter(), time.process_time()
        spec = config.load_config(REPO / "config" / "swrt.yaml")
        build = (time.perf_counter() - wall, time.process_time() - cpu)
    v = spec.values
    blade, options, pitch = cfg.rotor_inputs(v)
    modes = cfg._blade_modes(v)
    system = modal_blade.modal_system(modes, cfg.MODAL_MODES, math.radians(v["blade_flap_axis_deg"]), blade.r)
    ua = blade_ua_parameters(blade, Path(v["blade_file"]).parent)
    wall, cpu = time.perf_counter(), time.process_time()
    modal_blade.static_tables(blade, system, cfg.MODAL_TSR_GRID, cfg.MODAL_SKEW_GRID, cfg.SKEW_TIP_MACH_GRID,
                              v["speed_of_sound"], v["rho"], pitch, options, v["skew_redistribution_factor"],
                              v["skew_end_nodes"] == "aerodyn", ua, v["ua_time_step"])
    modal = (time.perf_counter() - wall, time.process_time() - cpu)
    nodes = cfg.MODAL_TSR_GRID.size * cfg.MODAL_SKEW_GRID.size * cfg.SKEW_TIP_MACH_GRID.size
    factor, fixed = v["skew_redistribution_factor"], v["skew_end_nodes"] == "aerodyn"
    wall, cpu = time.perf_counter(), time.process_time()
    for m in cfg.SKEW_TIP_MACH_GRID:
        loads = unsteady_airfoil.station_coefficients(blade.polars, ua, blade.r, blade.tip_radius, float(m),
                                                      skew_bem.POLAR_GRID)
        k, c = cfg.SKEW_SHEAR_STRIDE, cfg.SKEW_SHEAR_CYCLE_STRIDE
        skew_bem.shear_tables(blade, cfg.SKEW_TSR_GRID[::k], cfg.SKEW_GRID[::k], pitch, options, factor,
                              cfg.SKEW_AZIMUTH_POINTS, loads, fixed)
        for cycle, lc in (((ua, float(m), v["speed_of_sound"], v["ua_time_step"]), None), (None, loads)):
            skew_bem.shear_tables(blade, cfg.SKEW_TSR_GRID[::c], cfg.SKEW_GRID[::c], pitch, options, factor,
                                  cfg.SKEW_AZIMUTH_POINTS, lc, fixed, cfg.SKEW_SHEAR_CYCLE_DS, cycle)
    shear = (time.perf_counter() - wall, time.process_time() - cpu)
    return {"config": "config/swrt.yaml", "cold_build_wall_s": round(build[0], 1), "cold_build_cpu_s": round(build[1], 1),
            "modal_tables_wall_s": round(modal[0], 1), "modal_tables_cpu_s": round(modal[1], 1),
            "modal_nodes": int(nodes), "shear_rows_wall_s": round(shear[0], 1), "shear_rows_cpu_s": round(shear[1], 1),
            "cpus": os.cpu_count()}


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
