"""Airfoil polars and blade tables from files, turned into model objects (`Polar`, `Blade`).

Formats read:
- AeroDyn airfoil files (AirfoilInfo v1.01, "value Keyword ! comment" lines, one or more tables
  each with `Re` and `NumAlf` rows of alpha(deg) cl cd [cm]) and plain column files (alpha_deg cl
  cd [cm], `!` or `#` comments). Tables covering only the attached range are extended to ±180°
  by Viterna–Corrigan. With several tables the first is used (what AeroDyn does with AFTabMod=1)
  unless a Reynolds number is asked for, then the nearest one.
- AeroDyn blade files (BlSpn BlCrvAC BlSwpAC BlCrvAng BlTwist BlChord BlAFID …) given the airfoil
  list the AeroDyn input assigns to BlAFID, and the OpenFAST AeroDyn + ElastoDyn pair
  (`read_openfast_rotor`).
- furl_twin blade tables (the config's `rotor.blade_file`), self-contained::

      ! comment lines start with ! or #
      airfoil 1 SH3052Mod_AllRe_Hanley.dat          (file relative to the table; optional re=3e5)
      r_m  chord_m  twist_deg  airfoil
      0.12 0.136    31.4       1

  r from the rotor centre, twist positive towards feather (AeroDyn's BlTwist).
Every problem raises a one-line error naming the file.
"""
from __future__ import annotations

import math
import shlex
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from furl_twin.errors import FurlTwinError, ModelError
from furl_twin.io.textfile import read_text
from furl_twin.io.weiofile import clean, entry, fast_input_file, read_fast_input, weio_call
from furl_twin.model.polar import Polar, viterna_extrapolate
from furl_twin.model.rotor.bem import BemOptions, Blade
from furl_twin.model.rotor.unsteady_airfoil import UA_DEFAULTS, UaParameters
from furl_twin.numbers import finite_number


class AirfoilFileError(FurlTwinError, ValueError):
    """An airfoil polar file cannot be read or used."""


class BladeFileError(FurlTwinError, ValueError):
    """A blade table, AeroDyn or ElastoDyn file cannot be read or used."""


@dataclass(frozen=True)
class AirfoilTable:
    """One table of an airfoil file: Reynolds number (plain, not millions; nan if not given),
    AeroDyn UserProp, and the raw rows (alpha in degrees as in the file)."""

    reynolds: float
    user_prop: float
    alpha_deg: np.ndarray
    cl: np.ndarray
    cd: np.ndarray
    cm: np.ndarray | None


def _read_text(path: Path, err: type[FurlTwinError], what: str) -> list[str]:
    return read_text(path, err, what).splitlines()


def _shape(toks: list[str]) -> str:
    """What a refused line looks like, without quoting it (error messages never echo file contents)."""
    words = sum(1 for t in toks if not _is_number(t))
    return f"{len(toks)} field(s), {words} not a number"


def _tokens(line: str) -> list[str]:
    """Whitespace/comma tokens of a line, quotes removed, everything after a `!` comment dropped."""
    body = line.split("!", 1)[0]
    try:
        toks = shlex.split(body.replace(",", " "), posix=True)
    except ValueError:
        toks = body.replace(",", " ").replace('"', " ").split()
    return toks


def _is_number(tok: str) -> bool:
    try:
        float(tok)
        return True
    except ValueError:
        return False


def _numbers(toks: list[str]) -> list[float] | None:
    try:
        return [float(t) for t in toks]
    except ValueError:
        return None


def _content(lines: list[str]) -> list[tuple[int, str]]:
    """(line number, text) of the lines that are neither blank nor whole-line comments."""
    out = []
    for i, ln in enumerate(lines, 1):
        s = ln.strip()
        if s and not s.startswith(("!", "#")):
            out.append((i, s))
    return out


def read_airfoil_tables(path) -> list[AirfoilTable]:
    """Every table in an AeroDyn airfoil file (or the one table of a plain column file)."""
    path = Path(path)
    lines = _read_text(path, AirfoilFileError, "airfoil file")
    body = _content(lines)
    tables: list[AirfoilTable] = []
    is_aerodyn = any(len(t := _tokens(s)) >= 2 and t[1].lower() == "numalf" for _, s in body)
    if not is_aerodyn:
        rows = []
        for ln, s in body:
            nums = _numbers(_tokens(s))
            if nums is None or len(nums) < 3:
                raise AirfoilFileError(f"{path}:{ln}: expected 'alpha_deg cl cd [cm]' numbers, got {_shape(_tokens(s))}")
            rows.append(nums)
        if not rows:
            raise AirfoilFileError(f"{path}: no polar rows found")
        return [_table(path, rows, math.nan, 0.0, f"table at line {body[0][0]}")]
    f = weio_call(lambda: fast_input_file(path), f"{path}", AirfoilFileError)
    re_val, user_prop = math.nan, 0.0
    for item in f.data:
        label = str(item.get("label", "")).lower()
        if label == "re":
            re_val = _key_number(path, item["value"], "Re") * 1e6
        elif label == "userprop":
            user_prop = _key_number(path, item["value"], "UserProp")
        elif label == "afcoeff":
            where = f"table {len(tables) + 1}"
            try:
                arr = np.asarray(item["value"], dtype=float)
            except (TypeError, ValueError):
                raise AirfoilFileError(f"{path}: {where} has values that are not numbers") from None
            if arr.ndim != 2 or arr.shape[0] < 2 or arr.shape[1] < 3:
                raise AirfoilFileError(f"{path}: {where} must have >= 2 rows of 'alpha_deg cl cd [cm]', "
                                       f"got shape {arr.shape}")
            tables.append(_table(path, arr.tolist(), re_val, user_prop, where))
            re_val, user_prop = math.nan, 0.0
    return tables


def read_ua_parameters(path) -> UaParameters:
    """The unsteady-aerodynamics constants of the first table of an AeroDyn airfoil file (the one
    AeroDyn uses with AFTabMod = 1), AeroDyn's defaults where it says "default"; an error if that
    table has no unsteady-aerodynamics data (InclUAdata) or lacks alpha0, C_nalpha or Cd0."""
    path = Path(path)
    _read_text(path, AirfoilFileError, "airfoil file")
    f = weio_call(lambda: fast_input_file(path), f"{path}", AirfoilFileError)
    wanted = {"incluadata", "alpha0", "c_nalpha", "cd0", "cn1", "cn2", *UA_DEFAULTS}
    found: dict[str, object] = {}
    for item in f.data:
        label = str(item.get("label", "")).lower()
        if label == "afcoeff":
            break  # the first table ends with its coefficients
        if label in wanted and label not in found:
            found[label] = item["value"]
    if found.get("incluadata") is not True:
        raise AirfoilFileError(f"{path}: InclUAdata: the first table has no unsteady-aerodynamics data")
    for key in ("alpha0", "c_nalpha", "cd0"):
        if key not in found:
            raise AirfoilFileError(f"{path}: {key}: missing from the first table's unsteady-aerodynamics data")
    c_nalpha = _key_number(path, found["c_nalpha"], "C_nalpha")
    if c_nalpha <= 0.0:
        raise AirfoilFileError(f"{path}: C_nalpha must be > 0 (got {c_nalpha:g})")
    dyn = {}
    for key, default in UA_DEFAULTS.items():
        value = found.get(key, "default")
        if isinstance(value, str) and value.strip().strip('"').lower() == "default":
            dyn[key] = default
            continue
        dyn[key] = _key_number(path, value, key)
        if dyn[key] <= 0.0:
            raise AirfoilFileError(f"{path}: {key} must be > 0 (got {dyn[key]:g})")
    cn = {k: _key_number(path, found[k], k.capitalize()) for k in ("cn1", "cn2") if k in found}
    return UaParameters(math.radians(_key_number(path, found["alpha0"], "alpha0")), c_nalpha,
                        _key_number(path, found["cd0"], "Cd0"), dyn["t_f0"], dyn["t_v0"], dyn["t_p"],
                        dyn["t_vl"], dyn["b1"], dyn["b2"], dyn["b5"], dyn["a1"], dyn["a2"], dyn["a5"],
                        dyn["st_sh"], dyn["filtcutoff"], cn.get("cn1", math.inf), cn.get("cn2", -math.inf))


def blade_ua_parameters(blade: Blade, folder) -> tuple[UaParameters, ...]:
    """The UA constants of every station's airfoil, read from the files named by the blade's polars
    in `folder` (where `furl-twin import-openfast` copies them beside the blade table)."""
    folder = Path(folder)
    cache: dict[str, UaParameters] = {}
    out = []
    for p in blade.polars:
        if p.name not in cache:
            cache[p.name] = read_ua_parameters(folder / p.name)
        out.append(cache[p.name])
    return tuple(out)


def _key_number(path: Path, value, key: str) -> float:
    return finite_number(f"{path}: {key}", value, AirfoilFileError)


# the coefficients an airfoil table may hold (a flat plate's cd is about 2, stalled cl about 1.3)
POLAR_BOUNDS = {"cl": (-5.0, 5.0), "cd": (-0.5, 5.0), "cm": (-5.0, 5.0)}


def _table(path: Path, rows: list[list[float]], re_val: float, user_prop: float, where: str) -> AirfoilTable:
    width = min(len(r) for r in rows)
    arr = np.array([r[:width] for r in rows], dtype=float)
    if not np.all(np.isfinite(arr)):
        raise AirfoilFileError(f"{path}: {where} has non-finite values")
    a = arr[:, 0]
    if np.any(np.diff(a) <= 0.0):
        i = int(np.argmax(np.diff(a) <= 0.0))
        raise AirfoilFileError(f"{path}: {where}: alpha must increase, but {a[i]:g} deg is followed by {a[i + 1]:g} deg")
    if a[0] < -180.0 - 1e-9 or a[-1] > 180.0 + 1e-9:
        raise AirfoilFileError(f"{path}: {where}: alpha {a[0]:g}..{a[-1]:g} deg goes beyond -180..180 deg")
    for k, name in enumerate(("cl", "cd", "cm")[:width - 1], start=1):
        lo, hi = POLAR_BOUNDS[name]
        bad = np.flatnonzero((arr[:, k] < lo) | (arr[:, k] > hi))
        if bad.size:
            i = int(bad[0])
            raise AirfoilFileError(f"{path}: {where}: {name} {arr[i, k]:g} at alpha {a[i]:g} deg is outside "
                                   f"{lo:g}..{hi:g}; not an airfoil's coefficient")
    cm = arr[:, 3].copy() if width >= 4 else None
    return AirfoilTable(re_val, user_prop, a.copy(), arr[:, 1].copy(), arr[:, 2].copy(), cm)


def read_airfoil(path, reynolds: float | None = None, *, extrapolate: bool = True,
                 cd_max: float | None = None, name: str | None = None) -> Polar:
    """A full-range `Polar` from an airfoil file: the first table, or the one nearest `reynolds`
    (plain Re, compared on a log scale). A table that stops short of ±180° is extended by
    Viterna–Corrigan (cd_max: drag at 90°, default from aspect ratio 10) unless extrapolate=False."""
    path = Path(path)
    tables = read_airfoil_tables(path)
    if not tables:
        raise AirfoilFileError(f"{path}: no airfoil table (NumAlf block) found")
    tab = tables[0]
    if reynolds is not None:
        if not (math.isfinite(reynolds) and reynolds > 0.0):
            raise AirfoilFileError(f"{path}: requested Reynolds number {reynolds!r} must be > 0")
        known = [t for t in tables if math.isfinite(t.reynolds) and t.reynolds > 0.0]
        if not known:
            raise AirfoilFileError(f"{path}: a Reynolds number was requested but no table gives one")
        tab = min(known, key=lambda t: abs(math.log(t.reynolds / reynolds)))
    label = name if name is not None else path.name
    alpha = np.radians(tab.alpha_deg)
    full = tab.alpha_deg[0] <= -180.0 + 1e-6 and tab.alpha_deg[-1] >= 180.0 - 1e-6
    try:
        if full:
            alpha[0], alpha[-1] = -np.pi, np.pi
            return Polar(alpha, tab.cl, tab.cd, tab.cm, label)
        if not extrapolate:
            raise AirfoilFileError(f"{path}: table covers {tab.alpha_deg[0]:g}..{tab.alpha_deg[-1]:g} deg, "
                                   "not -180..180 deg (allow extrapolation to extend it)")
        return viterna_extrapolate(alpha, tab.cl, tab.cd, cd_max=cd_max, name=label)
    except ModelError as e:
        raise AirfoilFileError(f"{path}: {e}") from None


def read_aerodyn_blade_rows(path) -> dict[str, np.ndarray]:
    """The node table of an AeroDyn v15 blade file (read by weio): BlSpn, BlCrvAC, BlSwpAC (m),
    BlCrvAng, BlTwist (rad), BlChord (m), BlAFID (int); plus BlCb, BlCenBn, BlCenBt when present."""
    path = Path(path)
    f = read_fast_input(path, BladeFileError, "AeroDyn blade file")
    try:
        n_nodes, table = entry(f, "NumBlNds"), entry(f, "BldAeroNodes")
    except KeyError:
        raise BladeFileError(f"{path}: no NumBlNds node table (not an AeroDyn v15 blade file?)") from None
    n_nodes = _whole(n_nodes)
    if n_nodes is None or n_nodes < 2:
        raise BladeFileError(f"{path}: NumBlNds must be a whole number >= 2")
    try:
        arr = np.asarray(table, dtype=float)
    except (TypeError, ValueError):
        raise BladeFileError(f"{path}: blade table has values that are not numbers") from None
    if arr.ndim != 2 or arr.shape[0] != n_nodes:
        rows = arr.shape[0] if arr.ndim == 2 else 0
        raise BladeFileError(f"{path}: blade table has {rows} of NumBlNds = {n_nodes} rows")
    width = arr.shape[1]
    if width < 7:
        raise BladeFileError(f"{path}: expected at least 7 columns (BlSpn BlCrvAC BlSwpAC BlCrvAng BlTwist BlChord "
                             f"BlAFID), got {width}")
    if not np.all(np.isfinite(arr)):
        raise BladeFileError(f"{path}: blade table has non-finite values")
    out = {"BlSpn": arr[:, 0], "BlCrvAC": arr[:, 1], "BlSwpAC": arr[:, 2], "BlCrvAng": np.radians(arr[:, 3]),
           "BlTwist": np.radians(arr[:, 4]), "BlChord": arr[:, 5], "BlAFID": arr[:, 6].astype(int)}
    if np.any(arr[:, 6] != np.round(arr[:, 6])):
        raise BladeFileError(f"{path}: BlAFID must be whole numbers")
    for j, nm in enumerate(("BlCb", "BlCenBn", "BlCenBt")):
        if width > 7 + j:
            out[nm] = arr[:, 7 + j]
    return out


def _whole(value) -> int | None:
    """``value`` as an int when it is a finite whole number (weio gives ints, floats or strings)."""
    if isinstance(value, bool) or not _is_number(str(value)):
        return None
    v = float(value)
    return int(v) if math.isfinite(v) and v == int(v) else None


def _polars_for(path: Path, ids: np.ndarray, airfoils: Sequence, base: Path) -> tuple[Polar, ...]:
    cache: dict[int, Polar] = {}
    out = []
    for afid in ids:
        i = int(afid)
        if not 1 <= i <= len(airfoils):
            raise BladeFileError(f"{path}: airfoil id {i} is not among the {len(airfoils)} airfoils given")
        if i not in cache:
            af = airfoils[i - 1]
            cache[i] = af if isinstance(af, Polar) else read_airfoil(base / Path(af))
        out.append(cache[i])
    return tuple(out)


def _make_blade(path: Path, **kw) -> Blade:
    try:
        return Blade(**kw)
    except ModelError as e:
        raise BladeFileError(f"{path}: {e}") from None


def read_aerodyn_blade(path, airfoils: Sequence, n_blades: int, hub_radius: float,
                       tip_radius: float | None = None, name: str = "") -> Blade:
    """A `Blade` from an AeroDyn blade file: r = hub_radius + BlSpn (no precone, curve or sweep);
    `airfoils` are the polars (or airfoil file paths, relative to the blade file) that BlAFID 1, 2, …
    refer to; tip_radius defaults to the last node."""
    path = Path(path)
    rows = read_aerodyn_blade_rows(path)
    if np.any(np.abs(rows["BlCrvAC"]) > 0.0) or np.any(np.abs(rows["BlSwpAC"]) > 0.0):
        raise BladeFileError(f"{path}: curved or swept blades (BlCrvAC/BlSwpAC != 0) are not supported")
    r = float(hub_radius) + rows["BlSpn"]
    polars = _polars_for(path, rows["BlAFID"], airfoils, path.parent)
    tip = float(r[-1]) if tip_radius is None else float(tip_radius)
    return _make_blade(path, r=r, chord=rows["BlChord"], twist=rows["BlTwist"], polars=polars,
                       n_blades=n_blades, tip_radius=tip, hub_radius=float(hub_radius), name=name or path.stem)


def read_blade_table(path, n_blades: int, tip_radius: float | None = None, hub_radius: float | None = None,
                     name: str = "") -> Blade:
    """A `Blade` from a furl_twin blade table (format in the module docstring). tip_radius and
    hub_radius default to the outermost and innermost station."""
    path = Path(path)
    lines = _read_text(path, BladeFileError, "blade table")
    files: dict[int, tuple[str, float | None]] = {}
    header_seen = False
    rows = []
    for ln, s in _content(lines):
        t = _tokens(s)
        if t and t[0].lower() == "airfoil" and not header_seen:
            if len(t) < 3 or not t[1].isdigit():
                raise BladeFileError(f"{path}:{ln}: expected 'airfoil <id> <file> [re=<Reynolds>]', got {_shape(t)}")
            re_val = None
            for extra in t[3:]:
                if not extra.lower().startswith("re=") or not _is_number(extra[3:]):
                    raise BladeFileError(f"{path}:{ln}: unknown airfoil option (only re=<Reynolds number>)")
                re_val = float(extra[3:])
            if Path(t[2]).is_absolute() or ".." in Path(t[2]).parts:
                raise BladeFileError(f"{path}:{ln}: airfoil {t[1]}: the file must lie in the blade table's folder "
                                     "(no absolute path, no '..')")
            files[int(t[1])] = (t[2], re_val)
            continue
        if not header_seen:
            names = [x.lower() for x in t]
            if names[:4] not in (["r", "chord", "twist_deg", "airfoil"], ["r_m", "chord_m", "twist_deg", "airfoil"]):
                raise BladeFileError(f"{path}:{ln}: expected the column header 'r_m chord_m twist_deg airfoil', got {_shape(t)} "
                                     "(not a blade table?)")
            header_seen = True
            continue
        nums = _numbers(t)
        if nums is None or len(nums) != 4:
            raise BladeFileError(f"{path}:{ln}: expected 4 numbers 'r_m chord_m twist_deg airfoil', got {_shape(t)}")
        if not all(math.isfinite(x) for x in nums):
            raise BladeFileError(f"{path}:{ln}: a value is not finite")
        if nums[3] != int(nums[3]) or int(nums[3]) not in files:
            raise BladeFileError(f"{path}:{ln}: airfoil id {nums[3]:g} is not declared by an 'airfoil' line")
        rows.append(nums)
    if not header_seen or len(rows) < 2:
        raise BladeFileError(f"{path}: needs a column header and at least 2 station rows")
    arr = np.array(rows, dtype=float)
    cache: dict[int, Polar] = {}
    polars = []
    for afid in arr[:, 3].astype(int):
        if afid not in cache:
            fname, re_val = files[afid]
            fpath = path.parent / fname
            try:
                cache[afid] = read_airfoil(fpath, re_val)
            except AirfoilFileError as e:
                raise BladeFileError(f"{path}: airfoil {afid}: {e}") from None
        polars.append(cache[afid])
    r = arr[:, 0]
    return _make_blade(path, r=r, chord=arr[:, 1], twist=np.radians(arr[:, 2]), polars=tuple(polars),
                       n_blades=n_blades, tip_radius=float(r[-1]) if tip_radius is None else float(tip_radius),
                       hub_radius=float(r[0]) if hub_radius is None else float(hub_radius), name=name or path.stem)


def write_blade_table(path, r, chord, twist, airfoil_ids, airfoil_files: dict[int, str], comment: str = "") -> None:
    """Write a furl_twin blade table (twist in rad here, degrees in the file)."""
    out = [f"! {ln}" if ln else "!" for ln in comment.splitlines()]
    for afid, fname in sorted(airfoil_files.items()):
        out.append(f"airfoil {afid} {fname}")
    out.append(f"{'r_m':>10} {'chord_m':>10} {'twist_deg':>10} {'airfoil':>7}")
    for ri, ci, ti, ai in zip(r, chord, twist, airfoil_ids):
        out.append(f"{ri:10.5f} {ci:10.5f} {math.degrees(ti):10.4f} {int(ai):7d}")
    try:
        Path(path).write_text("\n".join(out) + "\n", encoding="utf-8")
    except OSError as e:
        raise BladeFileError(f"{path}: cannot write blade table ({e.strerror or e})") from None


def _get(path: Path, f, key: str, kind: str):
    """``key`` of a weio input file as a bool, str or finite float, else a BladeFileError naming it."""
    try:
        v = entry(f, key)
    except KeyError:
        raise BladeFileError(f"{path}: missing {key}") from None
    v = clean(v)
    if kind == "bool":
        if isinstance(v, bool):
            return v
        if isinstance(v, str) and v.lower() in ("true", "t", "false", "f"):
            return v.lower() in ("true", "t")
        raise BladeFileError(f"{path}: {key} must be True or False")
    if kind == "str":
        return str(v)
    if isinstance(v, bool) or not _is_number(str(v)) or not math.isfinite(float(v)):
        raise BladeFileError(f"{path}: {key} must be a number")
    return float(v)


@dataclass(frozen=True)
class OpenFastRotor:
    """The rotor of an OpenFAST model: blade, BEM switches, pitch of blade 1, precone and shaft
    tilt (rad; not used by the BEM, for the geometry), read from AeroDyn + ElastoDyn inputs."""

    blade: Blade
    options: BemOptions
    pitch: float
    precone: float
    shaft_tilt: float


def read_openfast_rotor(aerodyn_file, elastodyn_file) -> OpenFastRotor:
    """Blade (from ADBlFile(1) and AFNames), BEM switches (TipLoss, HubLoss, TanInd, AIDrag,
    TIDrag), and NumBl, TipRad, HubRad, BlPitch(1), PreCone(1), ShftTilt from ElastoDyn."""
    ad, ed = Path(aerodyn_file), Path(elastodyn_file)
    akv = read_fast_input(ad, BladeFileError, "AeroDyn input file")
    ekv = read_fast_input(ed, BladeFileError, "ElastoDyn input file")
    n_af = _get(ad, akv, "NumAFfiles", "num")
    if n_af != int(n_af) or n_af < 1:
        raise BladeFileError(f"{ad}: NumAFfiles {n_af:g} must be a whole number >= 1")
    try:
        listed = entry(akv, "AFNames")
    except KeyError:
        raise BladeFileError(f"{ad}: missing AFNames") from None
    listed = [listed] if isinstance(listed, str) else list(listed) if isinstance(listed, (list, tuple)) else []
    names = [str(nm).strip().strip('"').strip("'") for nm in listed]
    if len(names) != int(n_af) or not all(names):
        raise BladeFileError(f"{ad}: AFNames lists {len(names)} file names, NumAFfiles is {int(n_af)}")
    pitch = math.radians(_get(ed, ekv, "BlPitch(1)", "num"))
    options = BemOptions(tip_loss=_get(ad, akv, "TipLoss", "bool"), hub_loss=_get(ad, akv, "HubLoss", "bool"),
                         tangential_induction=_get(ad, akv, "TanInd", "bool"),
                         axial_drag=_get(ad, akv, "AIDrag", "bool"), tangential_drag=_get(ad, akv, "TIDrag", "bool"))
    n_bl = _get(ed, ekv, "NumBl", "num")
    tip, hub = _get(ed, ekv, "TipRad", "num"), _get(ed, ekv, "HubRad", "num")
    precone = math.radians(_get(ed, ekv, "PreCone(1)", "num"))
    tilt = math.radians(_get(ed, ekv, "ShftTilt", "num"))
    blfile = ad.parent / _get(ad, akv, "ADBlFile(1)", "str")
    polars = []
    for nm in names:
        try:
            polars.append(read_airfoil(ad.parent / nm))
        except AirfoilFileError as e:
            raise BladeFileError(f"{ad}: airfoil {nm!r}: {e}") from None
    if n_bl != int(n_bl):
        raise BladeFileError(f"{ed}: NumBl {n_bl:g} must be a whole number")
    blade = read_aerodyn_blade(blfile, polars, int(n_bl), hub, tip, name=blfile.stem)
    return OpenFastRotor(blade, options, pitch, precone, tilt)
