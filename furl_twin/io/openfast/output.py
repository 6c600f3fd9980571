"""OpenFAST results: .outb and text .out (OpenFAST and FAST v7 alike; FAST v7's unit row is not
UTF-8) through weio's FASTOutputFile, any weio failure one OpenFastError line.

Units come from the file's unit row (as weio gives them: no parentheses) and are converted to SI.
Wind: OpenFAST's inertial X, Y (X downwind at zero wind direction, Y left) are the twin's world
x (east), y (north); from Wind1VelX/Y, uWind/vWind, or FAST v7's TotWindV/HorWndDir/VerWndDir
(HorWndDir is FAST's counter-clockwise direction the wind blows to).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from furl_twin.io.openfast.deck import OpenFastError
from furl_twin.io.weiofile import weio_call

_UNIT = {
    # unit (normalized) -> (dimension, factor to SI)
    "s": ("time", 1.0), "sec": ("time", 1.0),
    "deg": ("angle", math.pi / 180.0), "rad": ("angle", 1.0),
    "deg/s": ("rate", math.pi / 180.0), "rad/s": ("rate", 1.0), "rpm": ("rate", math.pi / 30.0),
    "deg/s^2": ("accel", math.pi / 180.0), "rad/s^2": ("accel", 1.0),
    "m/s": ("speed", 1.0),
    "n": ("force", 1.0), "kn": ("force", 1e3),
    "n-m": ("moment", 1.0), "nm": ("moment", 1.0), "n.m": ("moment", 1.0),
    "kn-m": ("moment", 1e3), "knm": ("moment", 1e3), "kn.m": ("moment", 1e3),
    "m": ("length", 1.0), "-": ("none", 1.0), "": ("none", 1.0),
}


def _norm_unit(u: str) -> str:
    u = u.strip().strip("()[]").strip().lower()
    u = u.replace("·", "-").replace("\u00b7", "-").replace("*", "-")
    u = re.sub(r"[^\x21-\x7e]", "-", u)  # FAST v7 writes a non-ASCII dot in kN·m
    return u


@dataclass
class OpenFastOutput:
    """One OpenFAST/FAST result file: time (s) and raw channels with their units as written."""

    path: Path
    t: np.ndarray
    channels: dict[str, np.ndarray]
    units: dict[str, str]

    def has(self, name: str) -> bool:
        return name.lower() in self._lower()

    def _lower(self) -> dict[str, str]:
        return {k.lower(): k for k in self.channels}

    def si(self, name: str, dimension: str) -> np.ndarray:
        """Channel `name` converted to SI, after checking its unit is a `dimension` unit."""
        key = self._lower().get(name.lower())
        if key is None:
            raise OpenFastError(f"{self.path}: no channel {name} (channels: {', '.join(list(self.channels)[:40])})")
        unit = _norm_unit(self.units.get(key, ""))
        dim = _UNIT.get(unit)
        if dim is None or dim[0] != dimension:
            raise OpenFastError(f"{self.path}: channel {key} has unit {self.units.get(key, '')!r}, not a unit of {dimension}")
        return self.channels[key] * dim[1]


def _read_fast_output(path: Path) -> OpenFastOutput:
    """A text .out or binary .outb through weio's FASTOutputFile: channel names, units, float columns."""
    from weio.fast_output_file import FASTOutputFile

    f = weio_call(lambda: FASTOutputFile(str(path)), f"OpenFAST output {path}", OpenFastError)
    names = [str(n) for n in (f.channels or [])]
    units = [str(u) for u in (f.units or [])]
    try:
        data = np.asarray(f.data, dtype=float)
    except (TypeError, ValueError):
        raise OpenFastError(f"OpenFAST output {path}: non-numeric values in the data rows") from None
    if not names or data.ndim != 2 or data.shape[1] != len(names):
        raise OpenFastError(f"OpenFAST output {path}: {data.shape[-1] if data.ndim == 2 else 0} data columns "
                            f"for {len(names)} channels")
    if len(units) != len(names):
        raise OpenFastError(f"OpenFAST output {path}: {len(units)} units for {len(names)} channels")
    if len(set(names)) != len(names):
        raise OpenFastError(f"OpenFAST output {path}: a channel name appears twice")
    if data.shape[0] < 2:
        raise OpenFastError(f"OpenFAST output {path}: fewer than 2 data rows")
    ch = {n: data[:, i].copy() for i, n in enumerate(names)}
    return OpenFastOutput(path, ch[names[0]], ch, dict(zip(names, units)))


def read_output(path) -> OpenFastOutput:
    """Read an OpenFAST .outb or a text .out (OpenFAST or FAST v7)."""
    p = Path(path)
    if not p.is_file():
        raise OpenFastError(f"OpenFAST output {path}: no such file")
    if p.suffix.lower() not in (".outb", ".out"):
        raise OpenFastError(f"OpenFAST output {path}: expected a .outb or .out file")
    out = _read_fast_output(p)
    if not np.all(np.isfinite(out.t)) or np.any(np.diff(out.t) <= 0):
        raise OpenFastError(f"OpenFAST output {path}: time must be finite and increasing")
    return out


def _first(out: OpenFastOutput, names: tuple[str, ...]) -> str | None:
    return next((n for n in names if out.has(n)), None)


@dataclass
class OutputSeries:
    """The channels the twin compares, in SI: wind (N, 2) ENU m/s, angles rad, rates rad/s, thrust N."""

    t: np.ndarray
    wind_xy: np.ndarray
    yaw: np.ndarray
    furl: np.ndarray
    yaw_rate: np.ndarray
    furl_rate: np.ndarray
    rotor_speed: np.ndarray | None
    thrust: np.ndarray | None
    furl_moment: np.ndarray | None
    wind_z: np.ndarray | None


def output_series(out: OpenFastOutput) -> OutputSeries:
    """Wind, yaw, furl, their rates, rotor speed and thrust from an OpenFAST or FAST v7 result."""
    t = out.si(next(iter(out.channels)), "time")
    wz = None
    if out.has("Wind1VelX") and out.has("Wind1VelY"):
        wx, wy = out.si("Wind1VelX", "speed"), out.si("Wind1VelY", "speed")
        wz = out.si("Wind1VelZ", "speed") if out.has("Wind1VelZ") else None
    elif out.has("uWind") and out.has("vWind"):
        wx, wy = out.si("uWind", "speed"), out.si("vWind", "speed")
        wz = out.si("wWind", "speed") if out.has("wWind") else None
    elif out.has("TotWindV") and out.has("HorWndDir"):
        tot = out.si("TotWindV", "speed")
        hdir = out.si("HorWndDir", "angle")
        vdir = out.si("VerWndDir", "angle") if out.has("VerWndDir") else np.zeros_like(tot)
        wx, wy = tot * np.cos(vdir) * np.cos(hdir), tot * np.cos(vdir) * np.sin(hdir)
        wz = tot * np.sin(vdir)
    else:
        raise OpenFastError(f"{out.path}: no hub wind channels (Wind1VelX/Y, uWind/vWind or TotWindV/HorWndDir)")
    yname = _first(out, ("NacYawP", "NacYaw", "YawPzn"))
    fname = _first(out, ("TailFurlP", "TailFurl"))
    if yname is None or fname is None:
        raise OpenFastError(f"{out.path}: needs NacYawP (or NacYaw) and TailFurlP (or TailFurl) channels")
    yaw, furl = out.si(yname, "angle"), out.si(fname, "angle")
    yvn = _first(out, ("NacYawV", "YawRzn"))
    yaw_rate = out.si(yvn, "rate") if yvn else np.gradient(yaw, t)
    fvn = _first(out, ("TailFurlV",))
    furl_rate = out.si(fvn, "rate") if fvn else np.gradient(furl, t)
    rs = _first(out, ("RotSpeed", "LSSTipVxa"))
    thr = _first(out, ("RotThrust", "LSShftFxa"))
    fm = _first(out, ("TFrlBrM",))
    return OutputSeries(t=t, wind_xy=np.column_stack([wx, wy]), yaw=yaw, furl=furl, yaw_rate=yaw_rate,
                        furl_rate=furl_rate, rotor_speed=out.si(rs, "rate") if rs else None,
                        thrust=out.si(thr, "force") if thr else None,
                        furl_moment=out.si(fm, "moment") if fm else None, wind_z=wz)


def output_to_bag(path, bag_path, start_time_ns: int = 0) -> Path:
    """Convert an OpenFAST result into a bag of the project layout; returns the bag path.

    /wind from the hub wind (X, Y -> ENU x, y), /joint_states yaw = NacYaw, furl = TailFurl (rad,
    rad/s; efforts NaN: OpenFAST writes no generalized moments of these joints), rotor = RotSpeed
    when written, /rotor/thrust force x = RotThrust (N, along the shaft, frame `rotor`). Stamps are
    the file's own time (from start_time_ns).
    """
    from furl_twin.io.bag import write_run_bag

    s = output_series(read_output(path))
    n = s.t.size
    nan = np.full(n, np.nan)
    thrust = np.zeros((n, 3))
    thrust[:, 0] = s.thrust if s.thrust is not None else np.nan
    bag = Path(bag_path)
    if bag.exists():
        raise OpenFastError(f"bag {bag}: already exists (remove it or choose another name)")
    wind = s.wind_xy if s.wind_z is None else np.column_stack([s.wind_xy, s.wind_z])
    write_run_bag(bag, s.t, wind, s.yaw, s.furl, s.yaw_rate, s.furl_rate, nan, nan, thrust,
                  rotor_speed=s.rotor_speed, start_time_ns=start_time_ns)
    return bag
