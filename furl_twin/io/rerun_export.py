"""Rerun recordings of the turbine: a 3D scene built from the config's geometry, and time series.

`write_recording` turns the traces of a bag (measured, and the twin's when present) into an .rrd
with a saved blueprint; `RerunStream` does the same live, sample by sample, for `furl-twin up`
and `furl-twin run --rerun`. Both draw through `TurbineScene`, so a file and a live view look
alike.

Entities (timeline `time`, a duration from the recording's start):
    world/tower, world/wind                    tower; wind arrow upwind of the rotor (ENU)
    world/<name>                               nacelle frame N: Transform3D (hub height, yaw)
    world/<name>/{nacelle,rotor,furl_axis}     static parts in N
    world/<name>/thrust                        rotor force arrow at the rotor centre
    world/<name>/tail                          Transform3D: rotation by the furl angle about k̂
    world/<name>/tail/{boom,vane}              tail boom and vane at zero furl
    world/<name>/wake                          the near-wake region of the model (shown while the
                                               vane is inside it), along the wind from the rotor
    plots/wind/{speed,direction}               m/s; meteorological degrees (from, clockwise from N)
    plots/{yaw_error,furl,yaw}/<name>          degrees
    plots/thrust/<name>, plots/rotor_speed/<name>   N along the shaft; rpm
    plots/{yaw,furl,rotor_speed}/ensemble_{p05,median,p95}   an ensemble's band (`bands=`), deg / rpm
<name> is `measured` or `twin`. The config holds no tower height: the tower is drawn
TOWER_HEIGHT_R rotor radii tall.
"""
from __future__ import annotations

import math
import os
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np
from numba import njit

from furl_twin import schema
from furl_twin.io.rerun_server import RerunError
from furl_twin.model import geometry as geom
from furl_twin.model.frames import heading_to_met_dir, wrap_angle
from furl_twin.model.wake import parabolic

TIMELINE = "time"
TOWER_HEIGHT_R = 4.0
WIND_ARROW_R_PER_MPS = 0.08  # wind arrow length, rotor radii per m/s
COLORS = {"measured": (31, 119, 180), "twin": (255, 127, 14)}
THRUST_COLORS = {"measured": (214, 39, 40), "twin": (227, 119, 194)}
WIND_COLOR = (44, 160, 44)
WAKE_RINGS = 6
_WAKE_CIRCLE = 48
PLOTS = (
    ("wind/speed", "wind speed [m/s]"),
    ("wind/direction", "wind direction [deg, from]"),
    ("yaw_error", "yaw misalignment [deg]"),
    ("furl", "furl angle [deg]"),
    ("thrust", "rotor thrust [N]"),
    ("rotor_speed", "rotor speed [rpm]"),
)


def _rr():
    """Import rerun with analytics off (it writes its config under XDG_CONFIG_HOME)."""
    os.environ.setdefault("RERUN_ANALYTICS", "0")
    import rerun as rr

    return rr


@dataclass
class JointTrace:
    """One turbine's traces, time in s from the recording's start, angles rad.

    `rotor_speed` rad/s at `t` (or None); `thrust` (k, 3) N in frame `rotor` (x along the shaft,
    downwind) at `thrust_t` (or None).
    """

    t: np.ndarray
    yaw: np.ndarray
    furl: np.ndarray
    rotor_speed: np.ndarray | None = None
    thrust_t: np.ndarray | None = None
    thrust: np.ndarray | None = None


@dataclass
class WindTrace:
    """Horizontal wind (ENU m/s) `xy` (k, 2) at `t` (s from the recording's start)."""

    t: np.ndarray
    xy: np.ndarray


def _quat_z(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    z = np.zeros_like(a)
    return np.column_stack([z, z, np.sin(0.5 * a), np.cos(0.5 * a)])


def _quat_axis(k: np.ndarray, a: np.ndarray) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    s = np.sin(0.5 * a)
    return np.column_stack([k[0] * s, k[1] * s, k[2] * s, np.cos(0.5 * a)])


def _quat_between(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Quaternion (xyzw) turning unit u onto unit v."""
    c = np.cross(u, v)
    w = 1.0 + float(u @ v)
    if w < 1e-9:
        c = np.array([0.0, 0.0, 1.0])
        w = 0.0
    q = np.array([c[0], c[1], c[2], w])
    return q / np.linalg.norm(q)


def _rotate_about(k: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Rodrigues rotation of fixed vector v about unit k by each angle a: (len(a), 3)."""
    c, s = np.cos(a)[:, None], np.sin(a)[:, None]
    return v * c + np.cross(k, v) * s + k * float(k @ v) * (1.0 - c)


@njit(cache=True)
def _in_wake(vane, rc, latx, laty, ux, uy, radius, width):
    """True where the vane point lies in the model's near wake (same test as the physics)."""
    out = np.zeros(vane.shape[0], dtype=np.bool_)
    for i in range(vane.shape[0]):
        b = parabolic.deficit(vane[i, 0], vane[i, 1], vane[i, 2], rc[0], rc[1], rc[2], latx, laty,
                              ux[i], uy[i], radius, 0.25, 1.0, width)
        out[i] = b > 0.0
    return out


def interp_wind(wind: WindTrace, t: np.ndarray, max_gap: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Wind at times t (linear between neighbouring samples) and a mask of the times it is known.

    A time farther than `max_gap` from both neighbouring wind samples (inside a gap of the log),
    or outside the log, is not known: the wind is not made up across gaps.
    """
    t = np.asarray(t, dtype=float)
    wt = np.asarray(wind.t, dtype=float)
    if wt.size == 0:
        return np.zeros((t.size, 2)), np.zeros(t.size, dtype=bool)
    xy = np.column_stack([np.interp(t, wt, wind.xy[:, 0]), np.interp(t, wt, wind.xy[:, 1])])
    ok = (t >= wt[0]) & (t <= wt[-1])
    if max_gap is not None and wt.size > 1:
        i = np.clip(np.searchsorted(wt, t), 1, wt.size - 1)
        ok &= (wt[i] - wt[i - 1]) <= max_gap
    return xy, ok


def default_max_gap(t: np.ndarray) -> float:
    """Largest step still treated as continuous: 5 median intervals, at least 0.5 s."""
    d = np.diff(np.asarray(t, dtype=float))
    d = d[d > 0]
    return max(0.5, 5.0 * float(np.median(d))) if d.size else 0.5


class TurbineScene:
    """Draws one or more turbines of one config into a Rerun recording stream."""

    def __init__(self, rec, values: dict, names: Sequence[str] = ("twin",), title: str = ""):
        self.rr = _rr()
        self.rec = rec
        self.values = values
        self.names = tuple(names)
        self.title = title
        self.g = geom.from_values(values)
        self.R = float(values["R"])
        self.H = TOWER_HEIGHT_R * self.R
        self.top = np.array([0.0, 0.0, self.H])
        self.width = float(values.get("wake_width", 1.0)) if schema.field_active(values, "wake_width") else 0.0
        a = self.g.rotor_axis
        lat = np.array([-a[1], a[0]]) / math.hypot(a[0], a[1])
        self.lat = lat
        # the thrust arrow is one rotor radius long at the thrust of C_T = 0.5 in 10 m/s
        self.thrust_scale = self.R / max(1.0, 0.5 * float(values.get("rho", 1.225)) * math.pi * self.R ** 2 * 0.5 * 10.0 ** 2)
        self._wake_state: dict[str, bool | None] = {n: None for n in self.names}
        self._wake_len = 1.25 * float(np.linalg.norm(self.g.vane_ac - self.g.rotor_center))
        self._static()

    # ------------------------------------------------------------------ static parts
    def _static(self) -> None:
        rr, rec, g, R = self.rr, self.rec, self.g, self.R
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log("world/tower", rr.LineStrips3D([[[0.0, 0.0, 0.0], self.top.tolist()]], radii=0.04 * R,
                                               colors=[(150, 150, 150)]), static=True)
        rec.log("world/ground", rr.LineStrips3D(self._ground(), radii=0.005 * R, colors=[(90, 90, 90)]), static=True)
        for name in self.names:
            self._static_turbine(name, COLORS.get(name, (200, 200, 200)))
        for path, label in PLOTS:
            if path.startswith("wind/"):
                rec.log(f"plots/{path}", rr.SeriesLines(colors=[WIND_COLOR], names=[label.split(" [")[0]]), static=True)
            else:
                for name in self.names:
                    rec.log(f"plots/{path}/{name}", rr.SeriesLines(colors=[COLORS.get(name, (200, 200, 200))], names=[name]),
                            static=True)
        for name in self.names:
            rec.log(f"plots/yaw/{name}", rr.SeriesLines(colors=[COLORS.get(name, (200, 200, 200))], names=[name]), static=True)

    def _ground(self) -> list[np.ndarray]:
        L = 3.0 * self.R
        ticks = np.linspace(-L, L, 7)
        lines = [np.array([[x, -L, 0.0], [x, L, 0.0]]) for x in ticks]
        lines += [np.array([[-L, y, 0.0], [L, y, 0.0]]) for y in ticks]
        return lines

    def _static_turbine(self, name: str, color: tuple[int, int, int]) -> None:
        rr, rec, g, R = self.rr, self.rec, self.g, self.R
        base = f"world/{name}"
        alpha = 255 if name != "twin" or len(self.names) == 1 else 170
        c = (*color, alpha)
        rc = g.rotor_center
        nac_len = max(0.25 * R, abs(float(rc[0])) * 1.2)
        rec.log(f"{base}/nacelle", rr.Boxes3D(centers=[[0.5 * float(rc[0]), 0.5 * float(rc[1]), 0.0]],
                                             half_sizes=[[0.5 * nac_len, 0.07 * R, 0.07 * R]],
                                             colors=[(120, 120, 120, alpha)], fill_mode="solid"), static=True)
        q = _quat_between(np.array([1.0, 0.0, 0.0]), g.rotor_axis)
        rec.log(f"{base}/rotor", rr.Ellipsoids3D(centers=[rc.tolist()], half_sizes=[[0.01 * R, R, R]], quaternions=[q.tolist()],
                                                 colors=[(*color, 70)], fill_mode="solid"), static=True)
        ring = self._circle(rc, g.rotor_axis, R)
        rec.log(f"{base}/rotor_rim", rr.LineStrips3D([ring], radii=0.01 * R, colors=[c]), static=True)
        k = g.furl_axis
        rec.log(f"{base}/furl_axis", rr.LineStrips3D([[(g.hinge - 0.3 * R * k).tolist(), (g.hinge + 0.3 * R * k).tolist()]],
                                                     radii=0.006 * R, colors=[(220, 40, 40)]), static=True)
        rec.log(f"{base}/tail/boom", rr.LineStrips3D([[g.hinge.tolist(), g.tail_cm.tolist(), g.vane_ac.tolist()]],
                                                     radii=0.015 * R, colors=[c]), static=True)
        area = float(self.values.get("vane_area", 0.25 * R * R))
        side = math.sqrt(area)
        ch, sp = g.vane_chord, g.vane_span
        quad = np.array([g.vane_ac + 0.5 * side * (a * ch + b * sp) for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
        rec.log(f"{base}/tail/vane", rr.Mesh3D(vertex_positions=quad, triangle_indices=[[0, 1, 2], [0, 2, 3]],
                                               albedo_factor=c), static=True)
        rec.log(f"{base}/tail/vane_edge", rr.LineStrips3D([np.vstack([quad, quad[:1]])], radii=0.006 * R, colors=[c]),
                static=True)

    @staticmethod
    def _circle(center: np.ndarray, normal: np.ndarray, radius: float, n: int = _WAKE_CIRCLE) -> np.ndarray:
        u = np.cross(normal, [0.0, 0.0, 1.0])
        if np.linalg.norm(u) < 1e-9:
            u = np.array([1.0, 0.0, 0.0])
        u /= np.linalg.norm(u)
        v = np.cross(normal, u)
        a = np.linspace(0.0, 2.0 * math.pi, n + 1)
        return center + radius * (np.cos(a)[:, None] * u + np.sin(a)[:, None] * v)

    def _unit_wake(self) -> list[np.ndarray]:
        """The wake region of unit length and unit half-widths along +x (scaled by its transform)."""
        a = np.linspace(0.0, 2.0 * math.pi, _WAKE_CIRCLE + 1)
        strips = [np.column_stack([np.full_like(a, x), np.cos(a), np.sin(a)]) for x in np.linspace(0.0, 1.0, WAKE_RINGS)]
        for b in np.linspace(0.0, 2.0 * math.pi, 8, endpoint=False):
            strips.append(np.array([[0.0, math.cos(b), math.sin(b)], [1.0, math.cos(b), math.sin(b)]]))
        # the deficit profile (the paraboloid K (1 − e)) drawn as a dome on the downwind end
        r = np.linspace(-1.0, 1.0, 25)
        for b in (0.0, 0.5 * math.pi):
            strips.append(np.column_stack([1.0 + 0.25 * (1.0 - r ** 2), r * math.cos(b), r * math.sin(b)]))
        return strips

    # ------------------------------------------------------------------ time-varying parts
    def send_wind(self, wind: WindTrace) -> None:
        """Wind arrow and the wind plots."""
        rr, rec = self.rr, self.rec
        t = np.asarray(wind.t, dtype=float)
        if t.size == 0:
            return
        xy = np.asarray(wind.xy, dtype=float)
        speed = np.hypot(xy[:, 0], xy[:, 1])
        idx = [rr.TimeColumn(TIMELINE, duration=t)]
        rec.send_columns("plots/wind/speed", indexes=idx, columns=rr.Scalars.columns(scalars=speed))
        rec.send_columns("plots/wind/direction", indexes=idx,
                         columns=rr.Scalars.columns(scalars=heading_to_met_dir(np.arctan2(xy[:, 1], xy[:, 0]))))
        vec = np.column_stack([xy * WIND_ARROW_R_PER_MPS * self.R, np.zeros(t.size)])
        unit = np.column_stack([xy / np.maximum(speed, 1e-9)[:, None], np.zeros(t.size)])
        origin = self.top - unit * 1.6 * self.R - vec
        rec.send_columns("world/wind", indexes=idx,
                         columns=rr.Arrows3D.columns(vectors=vec, origins=origin, radii=np.full(t.size, 0.03 * self.R),
                                                     colors=np.tile(np.array([*WIND_COLOR, 255], dtype=np.uint8), (t.size, 1))))

    def send_turbine(self, name: str, tr: JointTrace, wind: WindTrace | None, max_gap: float | None = None) -> None:
        """Nacelle and tail transforms, thrust arrow, wake region and the joint plots of one turbine."""
        rr, rec, g = self.rr, self.rec, self.g
        t = np.asarray(tr.t, dtype=float)
        if t.size == 0:
            return
        yaw = np.asarray(tr.yaw, dtype=float)
        furl = np.asarray(tr.furl, dtype=float)
        idx = [rr.TimeColumn(TIMELINE, duration=t)]
        base = f"world/{name}"
        rec.send_columns(base, indexes=idx, columns=rr.Transform3D.columns(
            translation=np.tile(self.top, (t.size, 1)), quaternion=_quat_z(yaw)))
        k, h = g.furl_axis, g.hinge
        rh = _rotate_about(k, h, furl)
        rec.send_columns(f"{base}/tail", indexes=idx, columns=rr.Transform3D.columns(
            translation=h[None, :] - rh, quaternion=_quat_axis(k, furl)))
        rec.send_columns(f"plots/furl/{name}", indexes=idx, columns=rr.Scalars.columns(scalars=np.degrees(furl)))
        rec.send_columns(f"plots/yaw/{name}", indexes=idx, columns=rr.Scalars.columns(scalars=np.degrees(wrap_angle(yaw))))
        if tr.rotor_speed is not None:
            w = np.asarray(tr.rotor_speed, dtype=float)
            ok = np.isfinite(w)
            if ok.any():
                rec.send_columns(f"plots/rotor_speed/{name}", indexes=[rr.TimeColumn(TIMELINE, duration=t[ok])],
                                 columns=rr.Scalars.columns(scalars=w[ok] * 30.0 / math.pi))
        if tr.thrust is not None and tr.thrust_t is not None and len(tr.thrust_t):
            self._send_thrust(name, np.asarray(tr.thrust_t, dtype=float), np.asarray(tr.thrust, dtype=float))
        if wind is not None and len(wind.t):
            xy, ok = interp_wind(wind, t, max_gap)
            if ok.any():
                self._send_wake(name, t[ok], yaw[ok], furl[ok], xy[ok])

    def _send_thrust(self, name: str, t: np.ndarray, f_rotor: np.ndarray) -> None:
        rr, rec, g = self.rr, self.rec, self.g
        a = g.rotor_axis
        lat = np.cross([0.0, 0.0, 1.0], a)
        lat /= np.linalg.norm(lat)
        up = np.cross(a, lat)
        f = f_rotor[:, :1] * a + f_rotor[:, 1:2] * lat + f_rotor[:, 2:3] * up
        ok = np.all(np.isfinite(f), axis=1)
        if not ok.any():
            return
        t, f, fx = t[ok], f[ok], f_rotor[ok, 0]
        idx = [rr.TimeColumn(TIMELINE, duration=t)]
        color = np.array([*THRUST_COLORS.get(name, (200, 200, 200)), 255], dtype=np.uint8)
        rec.send_columns(f"world/{name}/thrust", indexes=idx, columns=rr.Arrows3D.columns(
            vectors=f * self.thrust_scale, origins=np.tile(g.rotor_center, (t.size, 1)),
            radii=np.full(t.size, 0.04 * self.R), colors=np.tile(color, (t.size, 1))))
        rec.send_columns(f"plots/thrust/{name}", indexes=idx, columns=rr.Scalars.columns(scalars=fx))

    def _send_wake(self, name: str, t: np.ndarray, yaw: np.ndarray, furl: np.ndarray, xy: np.ndarray) -> None:
        rr, rec, g = self.rr, self.rec, self.g
        speed = np.hypot(xy[:, 0], xy[:, 1])
        err = wrap_angle(yaw - np.arctan2(xy[:, 1], xy[:, 0]))
        err = np.atleast_1d(err)
        ux, uy = np.cos(-err), np.sin(-err)
        rec.send_columns(f"plots/yaw_error/{name}", indexes=[rr.TimeColumn(TIMELINE, duration=t)],
                         columns=rr.Scalars.columns(scalars=np.degrees(err)))
        if self.width <= 0.0:
            return
        d = g.vane_ac - g.hinge
        vane = g.hinge + _rotate_about(g.furl_axis, d, furl)
        inside = _in_wake(np.ascontiguousarray(vane), g.rotor_center, self.lat[0], self.lat[1],
                          np.ascontiguousarray(ux), np.ascontiguousarray(uy), self.R, self.width)
        inside &= speed > 1e-6
        half = self.width * self.R * np.abs(-self.lat[0] * uy + self.lat[1] * ux)
        scale = np.column_stack([np.full(t.size, self._wake_len), np.maximum(half, 1e-3), np.full(t.size, self.width * self.R)])
        rec.send_columns(f"world/{name}/wake", indexes=[rr.TimeColumn(TIMELINE, duration=t)],
                         columns=rr.Transform3D.columns(translation=np.tile(g.rotor_center, (t.size, 1)),
                                                        quaternion=_quat_z(-err), scale=scale))
        prev = self._wake_state.get(name)
        change = np.flatnonzero(np.diff(inside.astype(np.int8)) != 0) + 1
        rows = ([0] if prev is None or prev != bool(inside[0]) else []) + change.tolist()
        self._wake_state[name] = bool(inside[-1])
        if not rows:
            return
        unit = self._unit_wake()
        shown = [bool(inside[i]) for i in rows]
        strips = [s for on in shown if on for s in unit]
        lengths = [len(unit) if on else 0 for on in shown]
        color = np.array([100, 180, 255, 150], dtype=np.uint8)
        cols = rr.LineStrips3D.columns(strips=strips, radii=np.full(len(strips), 0.006 * self.R, dtype=np.float32),
                                       colors=np.tile(color, (len(strips), 1)))
        rec.send_columns(f"world/{name}/wake/region", indexes=[rr.TimeColumn(TIMELINE, duration=t[rows])],
                         columns=cols.partition(lengths))

    # ------------------------------------------------------------------ layout
    def blueprint(self, play_state: str | None = None):
        rrb = __import__("rerun.blueprint", fromlist=["Blueprint"])
        H, R = self.H, self.R
        eye = rrb.EyeControls3D(position=[-3.2 * R, -4.2 * R, H + 1.8 * R], look_target=[0.3 * R, 0.0, H - 0.3 * R])
        view3d = rrb.Spatial3DView(origin="world", name=self.title or "turbine", eye_controls=eye)
        rr = self.rr
        whole = rr.TimeRange(start=rr.TimeRangeBoundary.infinite(), end=rr.TimeRangeBoundary.infinite())
        axis = rrb.TimeAxis(view_range=whole)
        plots = [rrb.TimeSeriesView(origin=f"plots/{path}", name=label, axis_x=axis) for path, label in PLOTS]
        layout = rrb.Horizontal(view3d, rrb.Vertical(*plots), column_shares=[3, 2])
        return rrb.Blueprint(layout, rrb.TimePanel(timeline=TIMELINE, play_state=play_state),
                             rrb.BlueprintPanel(state="collapsed"), rrb.SelectionPanel(state="collapsed"))


def _open_stream(application_id: str, recording_id: str | None = None):
    rr = _rr()
    return rr.RecordingStream(application_id, recording_id=recording_id)


def write_recording(path: str | Path, values: dict, wind: WindTrace | None, traces: dict[str, JointTrace], *,
                    title: str = "", application_id: str = "furl_twin", recording_id: str | None = None,
                    play_state: str | None = None,
                    bands: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] | None = None) -> Path:
    """Write an .rrd of `traces` ({'measured': …, 'twin': …}) and the wind, with its blueprint;
    `bands` {plot: (t, 5 %, median, 95 %)} in the plot's unit (deg, rpm): an ensemble's band."""
    out = Path(path)
    if not out.parent.is_dir():
        raise RerunError(f"{out}: folder {out.parent} does not exist")
    if not traces:
        raise RerunError(f"{out}: nothing to draw (no joint traces)")
    rec = _open_stream(application_id, recording_id)
    try:
        rec.save(str(out))
    except Exception as e:  # rerun raises several kinds on an unwritable path
        raise RerunError(f"{out}: cannot write the recording ({e})") from None
    scene = TurbineScene(rec, values, names=list(traces), title=title)
    rec.send_blueprint(scene.blueprint(play_state), make_active=True, make_default=True)
    if title:
        rec.send_recording_name(title)
    max_gap = default_max_gap(wind.t) if wind is not None and len(wind.t) > 1 else None
    if wind is not None:
        scene.send_wind(wind)
    for name, tr in traces.items():
        scene.send_turbine(name, tr, wind, max_gap)
    rr = scene.rr
    for plot, (t, *curves) in (bands or {}).items():
        idx = [rr.TimeColumn(TIMELINE, duration=np.asarray(t, dtype=float))]
        for label, y in zip(("p05", "median", "p95"), curves):
            rec.send_columns(f"plots/{plot}/ensemble_{label}", indexes=idx,
                             columns=rr.Scalars.columns(scalars=np.asarray(y, dtype=float)))
    _finish(rec, out)
    return out


def no_display() -> str | None:
    """Why a Rerun viewer cannot open a window here (a Linux machine with neither DISPLAY nor
    WAYLAND_DISPLAY set), or None."""
    import sys

    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return "no display here (DISPLAY and WAYLAND_DISPLAY are unset), so the Rerun viewer cannot open a window"
    return None


def _finish(rec, out) -> None:
    """Flush and disconnect `rec`; a file sink that failed (a full or read-only disk) is one
    RerunError naming the file (Rerun logs the OS's reason itself; its flush says only that its
    file-writer thread stopped); a viewer or server that went away is said to be that."""
    try:
        rec.flush()
        rec.disconnect()
    except RuntimeError as e:
        why = " ".join(str(e).split())[:200]
        if str(out).endswith(".rrd"):
            raise RerunError(f"{out}: cannot write the recording (Rerun's file writer stopped: {why}; a full or "
                             f"read-only disk?)") from None
        raise RerunError(f"--rerun {out}: the viewer's connection ended before the run was sent ({why}); the viewer "
                         "was closed or could not start") from None


class RerunStream:
    """Live view of one twin: `log(t, yaw, furl, wind_xy, thrust, rotor_speed)` per sample.

    `sink` is `spawn` (start a viewer), a `rerun+http://…/proxy` URL (connect to a viewer),
    `serve` (a gRPC server on `bind`:`port`, default loopback:9876, that viewers connect to: the
    Rerun CLI in its own process, ended with this stream or its process, `io.rerun_server`), or a
    path ending `.rrd` (written as it goes). Samples are buffered and sent every `batch` samples (and on `flush`/`close`).
    `thrust` is N along the shaft (a number) or the force in frame `rotor` (3 numbers).
    """

    def __init__(self, values: dict, sink: str, *, name: str = "twin", application_id: str = "furl_twin",
                 title: str = "furl_twin live", batch: int = 10, port: int | None = None, bind: str = "127.0.0.1"):
        self.name = name
        self.batch = max(1, int(batch))
        self.url: str | None = None
        self.server = None
        rec = _open_stream(application_id)
        self.rec = rec
        sink = str(sink)
        self.sink = sink
        self.scene_ready = False
        try:
            if sink.endswith(".rrd"):
                p = Path(sink)
                if not p.parent.is_dir():
                    raise RerunError(f"--rerun {sink}: folder {p.parent} does not exist")
                rec.save(sink)
            elif sink == "spawn":
                why = no_display()
                if why:
                    raise RerunError(f"--rerun spawn: {why}; use --rerun FILE.rrd, or --rerun serve and connect a "
                                     "viewer from a machine with a display")
                rec.spawn()
            elif sink == "serve":  # not rec.serve_grpc: it listens on every interface
                from furl_twin.io.rerun_server import RerunServer

                self.server = RerunServer.grpc(bind, 9876 if port is None else port)
                self.server.wait_listening()
                rec.connect_grpc(self.server.url)
                self.url = self.server.url
            elif sink.startswith("rerun+http") or sink.startswith("rerun://"):
                rec.connect_grpc(sink)
                self.url = sink
            else:
                raise RerunError(f"--rerun {sink!r}: expected 'spawn', 'serve', a rerun+http://…/proxy URL or a path ending .rrd")
        except RerunError:
            self._stop_server()
            raise
        except Exception as e:
            self._stop_server()
            raise RerunError(f"--rerun {sink}: {' '.join(str(e).split())[:200]}") from None
        self.scene = TurbineScene(rec, values, names=[name], title=title)
        rec.send_blueprint(self.scene.blueprint("following"), make_active=True, make_default=True)
        self._buf: list[tuple] = []
        self.closed = False

    def log(self, t: float, yaw: float, furl: float, wind_xy: Iterable[float], thrust=None, rotor_speed=None) -> None:
        """Buffer one sample (s, rad, rad, ENU m/s, N, rad/s); sends every `batch` samples."""
        w = tuple(float(x) for x in wind_xy)
        if thrust is None:
            f = (math.nan, math.nan, math.nan)
        elif np.ndim(thrust) == 0:
            f = (float(thrust), 0.0, 0.0)
        else:
            f = tuple(float(x) for x in thrust)
        self._buf.append((float(t), float(yaw), float(furl), w[0], w[1], *f,
                          math.nan if rotor_speed is None else float(rotor_speed)))
        if len(self._buf) >= self.batch:
            self.flush()

    def log_arrays(self, t, yaw, furl, wind_xy, thrust=None, rotor_speed=None) -> None:
        """Send many samples at once (arrays of the `log` arguments; thrust (n,) or (n, 3))."""
        self.flush()
        t = np.asarray(t, dtype=float)
        f = None
        if thrust is not None:
            f = np.asarray(thrust, dtype=float)
            if f.ndim == 1:
                f = np.column_stack([f, np.zeros_like(f), np.zeros_like(f)])
        wind = WindTrace(t, np.asarray(wind_xy, dtype=float).reshape(-1, 2))
        self.scene.send_wind(wind)
        self.scene.send_turbine(self.name, JointTrace(t, np.asarray(yaw, float), np.asarray(furl, float),
                                                      None if rotor_speed is None else np.asarray(rotor_speed, float),
                                                      t if f is not None else None, f), wind)

    def flush(self) -> None:
        """Send the buffered samples."""
        if not self._buf:
            return
        a = np.array(self._buf, dtype=float)
        self._buf = []
        t = a[:, 0]
        thrust = a[:, 5:8] if np.isfinite(a[:, 5]).any() else None
        rotor = a[:, 8] if np.isfinite(a[:, 8]).any() else None
        wind = WindTrace(t, a[:, 3:5])
        self.scene.send_wind(wind)
        self.scene.send_turbine(self.name, JointTrace(t, a[:, 1], a[:, 2], rotor, t if thrust is not None else None, thrust),
                                wind)

    def serve_until(self, stop: threading.Event) -> None:
        """Keep a `serve` sink alive (viewers connect to self.url) until `stop` is set (Ctrl-C or
        SIGTERM through `rerun_server.stop_requests`, entered before this stream) or the server
        ends; `close` then ends the server."""
        import sys

        self.flush()
        self.rec.flush()
        where = f" on {self.server.bind}" if self.server is not None else ""
        print(f"serving the recording{where} at {self.url} (connect: rerun --connect {self.url}); Ctrl-C stops",
              file=sys.stderr, flush=True)
        while self.server is not None and self.server.proc.poll() is None and not stop.wait(0.2):
            pass

    def _stop_server(self) -> None:
        if self.server is not None:
            self.server.stop()

    def close(self) -> None:
        """Send what is left and finish the recording (an .rrd gets its footer)."""
        if self.closed:
            return
        self.closed = True
        try:
            self.flush()
            _finish(self.rec, self.sink)
        finally:
            self._stop_server()

    def __enter__(self) -> "RerunStream":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
