"""The tables a turbine's config values need, built: what `load_config` hands the twin.

The turbine's own (the aligned rotor's BEM tables on TSR_GRID, the vane polar on ALPHA_GRID) and,
for each table set the chosen models name (Component.table_sets), that set's builder (TABLE_SETS):
the skewed-BEM hub-load tables, a generator's torque–speed table. Solved tables are kept in the
user's cache (`table_cache_dir`), keyed on every input and the model layer's source.
"""
from __future__ import annotations

import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from furl_twin import schema
from furl_twin.errors import ConfigError, FurlTwinError
from furl_twin.schema import NOT_A_FILE, PATH_FIELDS
from furl_twin.sim.twin import TurbineSpec

TSR_GRID = np.linspace(0.0, 20.0, 401)
# skewed-BEM hub-load tables (table set 'skew_tables'): tip-speed ratio × skew, bilinear in the kernel
SKEW_TSR_GRID = np.linspace(0.0, 20.0, 81)
SKEW_GRID = np.radians(np.arange(0.0, 88.0, 3.0))
SKEW_AZIMUTH_POINTS = 16
# tip Mach numbers |Ω|R/speed_of_sound of the skewed-BEM tables with UnsteadyAero's loads (the
# kernel interpolates linearly between them, clamped; the polars alone need one)
SKEW_TIP_MACH_GRID = np.linspace(0.05, 0.75, 6)
# the modal blades' steady tables (blade_flap_static 'modes'): a coarser λ × skew grid where rotors
# run, at the same tip-Mach slabs, interpolated onto the skewed-BEM grid (held beyond its ends)
MODAL_TSR_GRID = np.concatenate([[0.0], np.arange(1.0, 16.01, 1.5)])
MODAL_SKEW_GRID = np.radians(np.arange(0.0, 61.0, 10.0))
MODAL_MODES = ("flap1", "flap2")
# UnsteadyAero through the revolution is run on every SKEW_CYCLE_STRIDE-th λ and skew of the grid and
# its change to the steady state interpolated in between (smooth in both; 4× faster to build)
SKEW_CYCLE_STRIDE = 2
# the rigid rotor's response to shear across the disk (skew_bem.shear_tables) is solved on every
# SKEW_SHEAR_STRIDE-th λ and skew and interpolated in between (smooth in both); UnsteadyAero's change
# to it through the revolution on every SKEW_SHEAR_CYCLE_STRIDE-th, at ±SKEW_SHEAR_CYCLE_DS (its
# time constants switch with the sign of α̇, so a smaller difference picks up the switches)
SKEW_SHEAR_STRIDE = 2
SKEW_SHEAR_CYCLE_STRIDE = 4
SKEW_SHEAR_CYCLE_DS = 0.04
ALPHA_GRID = np.linspace(-math.pi, math.pi, 1441)


def table_cache_dir() -> Path:
    """Where solved tables are kept: $XDG_CACHE_HOME/furl_twin, else ~/.cache/furl_twin."""
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "furl_twin"


def _disk_cached(kind: str, key, solve, what: str):
    """solve(), kept on disk (table_cache_dir()/<kind>): a rotor table solve is a second of a node's
    start, the SWRT's skewed-BEM tables minutes. The key is every input, the model layer's source and
    this module's (which assembles the tables; the sim layer's kernels do not enter them), so a changed
    blade, polar, option or physics file is solved anew; any cache trouble just solves. A solve says on
    stderr that it builds `what`, and how long it took (io.progress)."""
    import hashlib
    import pickle

    import furl_twin.model
    from furl_twin.io.progress import phase

    base = table_cache_dir() / kind
    try:
        h = hashlib.sha256(pickle.dumps(key, protocol=4))
        model = sorted(Path(furl_twin.model.__file__).parent.rglob("*.py"))  # the physics the tables solve
        for f in (*model, Path(__file__)):  # ... and how this module assembles them (not the sim's kernels)
            h.update(f.read_bytes())
        path = base / f"{h.hexdigest()}.pickle"
        if path.is_file():
            with path.open("rb") as fh:
                return pickle.load(fh)
    except Exception:  # unpicklable input, unreadable cache: solve without it
        with phase(f"building {what}", " (not cached)"):
            return solve()
    with phase(f"building {what}", f", once (cached in {base})"):
        result = solve()
    try:
        base.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        with tmp.open("wb") as fh:
            pickle.dump(result, fh, protocol=4)
        os.replace(tmp, path)
    except OSError:
        pass  # read-only home: solve again next time
    return result


def _cached_rotor_tables(blade, pitch: float, rho: float, options, name: str = "the turbine"):
    """bem.rotor_tables on TSR_GRID, through the disk cache (`name`: whose, for the progress line)."""
    from furl_twin.model.rotor import bem

    return _disk_cached("rotor_tables", (blade, np.asarray(TSR_GRID), float(pitch), float(rho), options),
                        lambda: bem.rotor_tables(blade, TSR_GRID, pitch=pitch, rho=rho, options=options),
                        f"{name}'s BEM rotor tables ({TSR_GRID.size} tip-speed ratios)")


def _cached_skew_tables(values: dict[str, Any], blade, pitch: float, options) -> dict[str, np.ndarray]:
    """skew_bem's tables on SKEW_TSR_GRID × SKEW_GRID (× SKEW_TIP_MACH_GRID with UnsteadyAero's
    loads), through the disk cache: {"skew_tsr", "skew_chi", "skew_mach", "skew_coef"},
    skew_coef (SK_N, skew, tsr) or (SK_N, tip Mach, skew, tsr): the hub-load coefficients, the flapping
    blades' damping ratios (model.tables: SK_FLAP, SK_FLAP_UA, SK_FLAP_UA_Q) and the loads their
    mode takes besides (SK_MN, SK_T1, SK_T2, SK_C1, SK_C2), the modal blades' static rows and the rigid
    rotor's response to shear across the disk (SK_SH1, SK_SH2)."""
    from furl_twin.io import airfoil

    loads = values["skew_airfoil_loads"]
    ua = None
    if loads != "table":
        try:
            ua = airfoil.blade_ua_parameters(blade, Path(values["blade_file"]).parent)
        except FurlTwinError as e:
            raise ConfigError(f"rotor.skew_airfoil_loads: {loads!r} needs the airfoils' UA constants: {e}") from None
    mach = SKEW_TIP_MACH_GRID if ua is not None else np.zeros(1)
    extra = (float(values["speed_of_sound"]), float(values["ua_time_step"]), SKEW_CYCLE_STRIDE) if loads == "ua_cycle" else ()
    modes = _blade_modes(values)
    if modes is not None:
        extra += (modes, float(values["rho"]), float(values["blade_flap_axis_deg"]), MODAL_MODES,
                  np.asarray(MODAL_TSR_GRID), np.asarray(MODAL_SKEW_GRID))
    key = (blade, np.asarray(SKEW_TSR_GRID), np.asarray(SKEW_GRID), float(pitch), options,
           float(values["skew_redistribution_factor"]), SKEW_AZIMUTH_POINTS, values["skew_end_nodes"], loads, ua,
           np.asarray(mach), extra)
    what = (f"{values['name']}'s skewed-BEM rotor tables ({SKEW_TSR_GRID.size} tip-speed ratios × {SKEW_GRID.size} skews"
            f" × {mach.size} tip Mach numbers{', UnsteadyAero through the revolution' if loads == 'ua_cycle' else ''}"
            f"{', the modal blades' if modes is not None else ''})")
    from furl_twin.model.rotor.skew_bem import reusing_inflow  # the tip-Mach slabs share each induction solve

    return _disk_cached("skew_tables", key, lambda: reusing_inflow(_skew_tables, values, blade, pitch, options, ua,
                                                                   mach, modes), what)


def compile_table_builder(values: dict[str, Any]) -> float:
    """Compile (or load from numba's cache) the numba code that solves the tables of validated values,
    by a build of them on grids of a few points, so that a later cold build of the full tables only
    solves (`furl-twin compile` runs it). Returns the seconds it took."""
    import time

    from furl_twin.io import airfoil
    from furl_twin.model.rotor import bem
    from furl_twin.model.rotor.skew_bem import reusing_inflow

    t0 = time.perf_counter()
    blade, options, pitch = rotor_inputs(values)
    bem.rotor_tables(blade, TSR_GRID[::100], pitch=pitch, rho=values["rho"], options=options)
    if any("skew_tables" in m.table_sets for m in schema.models(values)):
        ua = None if values["skew_airfoil_loads"] == "table" else airfoil.blade_ua_parameters(
            blade, Path(values["blade_file"]).parent)
        mach = SKEW_TIP_MACH_GRID[-1:] if ua is not None else np.zeros(1)
        reusing_inflow(_skew_tables, values, blade, pitch, options, ua, mach, _blade_modes(values),
                       SKEW_TSR_GRID[::20], SKEW_GRID[::7], MODAL_TSR_GRID[::5], MODAL_SKEW_GRID[::3])
    return time.perf_counter() - t0


def _blade_modes(values: dict[str, Any]):
    """The ElastoDyn blade modes that blade_flap_static 'modes' tabulates, or None."""
    if not schema.field_active(values, "blade_flap_static") or values["blade_flap_static"] != "modes":
        return None
    if values["skew_airfoil_loads"] != "ua_cycle":
        raise ConfigError(f"rotor.blade_flap_static: 'modes' needs skew_airfoil_loads 'ua_cycle' (its tables are "
                          f"dimensional, over the tip-Mach slabs), not {values['skew_airfoil_loads']!r}")
    if values["blade_modes_file"] in NOT_A_FILE:
        raise ConfigError("rotor.blade_modes_file: blade_flap_static 'modes' needs the ElastoDyn blade file")
    from furl_twin.io.openfast import read_blade_modes

    try:
        return read_blade_modes(values["blade_modes_file"], values["R"], values["R_hub"], values["blade_modes_nodes"])
    except FurlTwinError as e:
        raise ConfigError(f"rotor.blade_modes_file: {e}") from None


def _skew_tables(values, blade, pitch, options, ua, mach, modes=None, skew_tsr_grid=None, skew_grid=None,
                 modal_tsr_grid=None, modal_skew_grid=None) -> dict[str, np.ndarray]:
    """The tables of _cached_skew_tables (on the module's grids unless given), their progress on
    stderr (io.progress)."""
    skew_tsr_grid = SKEW_TSR_GRID if skew_tsr_grid is None else skew_tsr_grid
    skew_grid = SKEW_GRID if skew_grid is None else skew_grid
    modal_tsr_grid = MODAL_TSR_GRID if modal_tsr_grid is None else modal_tsr_grid
    modal_skew_grid = MODAL_SKEW_GRID if modal_skew_grid is None else modal_skew_grid
    from furl_twin.io.progress import counted, steps
    from furl_twin.model.rotor import modal_blade, skew_bem, unsteady_airfoil

    factor, fixed = float(values["skew_redistribution_factor"]), values["skew_end_nodes"] == "aerodyn"
    ratio = skew_bem.flap_damping_ratios(blade, skew_tsr_grid, skew_grid, pitch, options, factor,
                                         SKEW_AZIMUTH_POINTS, fixed)
    flap = np.stack([ratio, ratio, np.zeros_like(ratio)])
    slabs = []
    shear = []
    for m in counted(mach, f"the hub loads, per tip Mach number ({len(mach)})"):
        station_loads = None if ua is None else unsteady_airfoil.station_coefficients(
            blade.polars, ua, blade.r, blade.tip_radius, float(m), skew_bem.POLAR_GRID)
        st = skew_bem.skewed_rotor_tables(blade, skew_tsr_grid, skew_grid, pitch, options, skew_factor=factor,
                                          n_azimuth=SKEW_AZIMUTH_POINTS, load_coefficients=station_loads,
                                          fixed_end_nodes=fixed)
        slab = np.concatenate([st.coef, st.asym, st.flap_loads])
        cone = skew_bem.coning_moments(blade, skew_tsr_grid, skew_grid, pitch, options, factor, SKEW_AZIMUTH_POINTS,
                                       station_loads, fixed)
        rows = flap
        if values["skew_airfoil_loads"] == "ua_cycle":
            k = SKEW_CYCLE_STRIDE
            sub_t, sub_c = skew_tsr_grid[::k], skew_grid[::k]
            cy = skew_bem.cycle_rotor_tables(blade, sub_t, sub_c, ua, float(m), float(values["speed_of_sound"]),
                                             float(values["ua_time_step"]), pitch, options, factor,
                                             SKEW_AZIMUTH_POINTS, fixed)
            delta = np.concatenate([cy.coef, cy.asym, cy.flap_loads]) - slab[:, ::k, ::k]
            slab = slab + _regrid(delta, sub_c, sub_t, skew_grid, skew_tsr_grid)
            # UnsteadyAero's flap damping rows: their change to the re-solved ratio, interpolated the same way
            ua_flap = skew_bem.flap_ua_ratios(blade, sub_t, sub_c, ua, float(m), float(values["speed_of_sound"]),
                                              float(values["ua_time_step"]), pitch, options, factor,
                                              SKEW_AZIMUTH_POINTS, fixed) - flap[1:, ::k, ::k]
            rows = np.concatenate([flap[:1], flap[1:] + _regrid(ua_flap, sub_c, sub_t, skew_grid, skew_tsr_grid)])
        # model.tables' order: hub loads, flap damping, the flap mode's loads, coning (the modal rows below)
        slabs.append(np.concatenate([slab[:skew_bem.MN], rows, slab[skew_bem.MN:], cone]))
        k = SKEW_SHEAR_STRIDE
        sub = skew_bem.shear_tables(blade, skew_tsr_grid[::k], skew_grid[::k], pitch, options, factor,
                                    SKEW_AZIMUTH_POINTS, station_loads, fixed)
        sh = _regrid(sub, skew_grid[::k], skew_tsr_grid[::k], skew_grid, skew_tsr_grid)
        if values["skew_airfoil_loads"] == "ua_cycle":
            k, ds = SKEW_SHEAR_CYCLE_STRIDE, SKEW_SHEAR_CYCLE_DS
            sub_t, sub_c = skew_tsr_grid[::k], skew_grid[::k]
            cycle = (ua, float(m), float(values["speed_of_sound"]), float(values["ua_time_step"]))
            delta = (skew_bem.shear_tables(blade, sub_t, sub_c, pitch, options, factor, SKEW_AZIMUTH_POINTS, None,
                                           fixed, ds, cycle)
                     - skew_bem.shear_tables(blade, sub_t, sub_c, pitch, options, factor, SKEW_AZIMUTH_POINTS,
                                             station_loads, fixed, ds))
            sh = sh + _regrid(delta, sub_c, sub_t, skew_grid, skew_tsr_grid)
        shear.append(sh)
    coef = slabs[0] if len(slabs) == 1 else np.stack(slabs, axis=1)
    shear = shear[0] if len(shear) == 1 else np.stack(shear, axis=1)
    static = np.zeros((4,) + coef.shape[1:])
    if modes is not None:
        system = modal_blade.modal_system(modes, MODAL_MODES, math.radians(values["blade_flap_axis_deg"]), blade.r)
        sub = modal_blade.static_tables(blade, system, modal_tsr_grid, modal_skew_grid, mach,
                                        float(values["speed_of_sound"]), float(values["rho"]), pitch, options,
                                        float(values["skew_redistribution_factor"]), values["skew_end_nodes"] == "aerodyn",
                                        ua, float(values["ua_time_step"]),
                                        progress=steps(f"the modal blades' steady tables ({modal_tsr_grid.size} "
                                                       f"tip-speed ratios × {modal_skew_grid.size} skews × {len(mach)} "
                                                       "tip Mach numbers)"))
        static = _regrid(sub, modal_skew_grid, modal_tsr_grid, skew_grid, skew_tsr_grid)
        if len(slabs) == 1:
            static = static[:, 0]
    # model.tables' order: … the modal rows, then the rigid rotor's response to shear
    coef = np.concatenate([coef, static, shear])
    return {"skew_tsr": st.tsr, "skew_chi": st.skew, "skew_mach": np.asarray(mach, dtype=float), "skew_coef": coef}


def _regrid(values: np.ndarray, y, x, y_new, x_new) -> np.ndarray:
    """Bilinear interpolation of values (..., y, x) onto y_new × x_new (held beyond the ends)."""
    rows = np.apply_along_axis(lambda v: np.interp(x_new, x, v), -1, values)
    return np.apply_along_axis(lambda v: np.interp(y_new, y, v), -2, rows)


def rotor_inputs(values: dict[str, Any]):
    """(blade, BEM options, pitch rad) of validated values: what every rotor table is solved from."""
    from furl_twin.io import airfoil
    from furl_twin.model.rotor import bem

    blade = airfoil.read_blade_table(values["blade_file"], n_blades=values["n_blades"], tip_radius=values["R"],
                                     hub_radius=values["R_hub"])
    options = bem.BemOptions(tip_loss=values["bem_tip_loss"], hub_loss=values["bem_hub_loss"],
                             tangential_induction=values["bem_tangential_induction"],
                             axial_drag=values["bem_axial_drag"], tangential_drag=values["bem_tangential_drag"])
    return blade, options, math.radians(values["pitch_deg"])


def _skew_set(values: dict[str, Any], blade, pitch: float, options) -> dict[str, np.ndarray]:
    """Table set 'skew_tables': the skewed-BEM hub-load tables (_cached_skew_tables)."""
    return _cached_skew_tables(values, blade, pitch, options)


def _generator_set(values: dict[str, Any], blade, pitch: float, options) -> dict[str, np.ndarray]:
    """Table set 'generator_table': the generator's torque–speed table file (speed rad/s, torque N·m)."""
    from furl_twin.io.generator_table import read_speed_torque_table

    gen = read_speed_torque_table(values["generator_table"])
    return {"gen_speed": np.asarray(gen.speed, dtype=float), "gen_torque": np.asarray(gen.torque, dtype=float)}


#: each table set a model may need (Component.table_sets) -> its builder (values, blade, pitch, BEM
#: options) -> the TurbineSpec fields it fills
TABLE_SETS: dict[str, Callable[..., dict[str, np.ndarray]]] = {"skew_tables": _skew_set, "generator_table": _generator_set}


def build_spec(values: dict[str, Any], source: str = "") -> TurbineSpec:
    """Tables for validated values: the turbine's BEM rotor tables and vane polar, and the table sets
    of the models the values choose (TABLE_SETS)."""
    from furl_twin.io import airfoil
    from furl_twin.model import polar as polar_mod

    for k in PATH_FIELDS:
        v = values.get(k)
        if isinstance(v, str) and v not in NOT_A_FILE and not Path(v).is_file():
            raise ConfigError(f"{schema.BY_NAME[k].section}.{k}: file {v} not found")
    blade, options, pitch = rotor_inputs(values)
    tables = _cached_rotor_tables(blade, pitch, values["rho"], options, values["name"])
    if values["vane_polar"] == "flat_plate":
        vp = polar_mod.flat_plate_polar(lift_slope=values["vane_cl_alpha"], stall_angle=math.radians(values["vane_stall_deg"]),
                                        cd_max=values["vane_cd_max"], cd0=values["vane_cd0"])
    else:
        vp = airfoil.read_airfoil(values["vane_polar"])
    cl = np.interp(ALPHA_GRID, vp.alpha, vp.cl)
    cd = np.interp(ALPHA_GRID, vp.alpha, vp.cd)
    own: dict[str, np.ndarray] = {}
    built: set[str] = set()
    for m in schema.models(values):
        for name in m.table_sets:
            if name not in TABLE_SETS:
                raise ConfigError(f"{m.choice} {m.name!r}: table set {name!r} has no builder (known: {', '.join(TABLE_SETS)})")
            if name not in built:
                built.add(name)
                own.update(TABLE_SETS[name](values, blade, pitch, options))
    return TurbineSpec(values=values, rotor_tsr=np.asarray(tables.tsr), rotor_ct=np.asarray(tables.ct),
                       rotor_cq=np.asarray(tables.cq), rotor_a=np.asarray(tables.a_mean),
                       vane_alpha=ALPHA_GRID, vane_cl=cl, vane_cd=cd, source=source, **own)
