"""A measured trace: the one type every comparison takes, whatever it was recorded in.

`MeasuredTrace` holds yaw, furl, their rates, rotor speed, thrust and the 3-D wind of a turbine
record, cleaned, with the defects counted (`TopicQuality`) and where it came from. Constructors:
`from_bag` (a bag of the project layout, furl_twin.io.bag.layout, any form `open_bag` reads) and
`from_openfast` (an OpenFAST .outb or .out, or FAST v7's text .out, through
furl_twin.io.openfast's readers, with the same field mapping as `output_to_bag`, except that the
thrust is AeroDyn's RtAeroFxh when the output has it: `thrust_channel` says which). Cleaning
(`clean_series`): out-of-order stamps are re-sorted, repeated stamps dropped (first kept), samples
without a finite value for a needed joint or component dropped as missing; an interval longer than
`max_gap_s` (default furl_twin.wind.fieldlog.gap_limit) is a gap, shorter ones count their missing
samples. Times are seconds from `start_s` (absolute seconds of the record's clock).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from furl_twin.errors import BagError, FurlTwinError
from furl_twin.io.bag import layout
from furl_twin.wind.fieldlog import gap_limit, missing_limit

# what a record may hold (beyond it the twin cannot be driven and every metric would be null):
# quantity -> (bound on |value|, unit)
BOUNDS = {"wind": (100.0, "m/s"), "yaw": (1e4, "rad"), "furl": (2.0 * math.pi, "rad"), "yaw_rate": (100.0, "rad/s"),
          "furl_rate": (100.0, "rad/s"), "rotor_speed": (1e4, "rad/s"), "thrust": (1e8, "N")}


def finite_or_none(x) -> float | None:
    """JSON-safe float (None for NaN/inf)."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


class CompareError(FurlTwinError):
    """A bag cannot be compared (too short, no overlapping wind and joints, bad option)."""


# ---------------------------------------------------------------------------------- cleaning
@dataclass
class TopicQuality:
    """What was wrong with one topic and what was done about it."""

    topic: str
    messages: int
    used: int = 0
    out_of_order: int = 0
    duplicates: int = 0
    missing_values: int = 0
    missing_samples: int = 0
    gaps: list[tuple[float, float]] = field(default_factory=list)
    median_dt_s: float = math.nan
    time_source: str = "header"

    def as_dict(self) -> dict[str, Any]:
        return {"topic": self.topic, "messages": self.messages, "used": self.used,
                "out_of_order": self.out_of_order, "duplicates": self.duplicates,
                "missing_values": self.missing_values, "missing_samples": self.missing_samples,
                "gaps": [[round(a, 6), round(b, 6)] for a, b in self.gaps],
                "median_dt_s": finite_or_none(self.median_dt_s), "time_source": self.time_source}


def clean_series(topic: str, t: np.ndarray, values: np.ndarray, need: Sequence[int] | None = None,
                 max_gap_s: float | None = None, time_source: str = "header") -> tuple[np.ndarray, np.ndarray, TopicQuality]:
    """Sorted, de-duplicated samples with finite needed columns, and the quality report.

    values (n, k); `need` the columns that must be finite (default all). Gaps are intervals longer
    than `max_gap_s` (default `gap_limit`: GAP_FACTOR median intervals).
    """
    t = np.asarray(t, dtype=float)
    v = np.asarray(values, dtype=float).reshape(t.size, -1)
    q = TopicQuality(topic=topic, messages=int(t.size), time_source=time_source)
    if t.size:
        running = np.maximum.accumulate(t)
        q.out_of_order = int(np.count_nonzero(t[1:] < running[:-1]))
    cols = list(range(v.shape[1])) if need is None else list(need)
    good = np.isfinite(t) & np.all(np.isfinite(v[:, cols]), axis=1)
    q.missing_values = int(np.count_nonzero(~good))
    t, v = t[good], v[good]
    order = np.argsort(t, kind="stable")
    t, v = t[order], v[order]
    if t.size > 1:
        keep = np.concatenate([[True], np.diff(t) > 0.0])
        q.duplicates = int(np.count_nonzero(~keep))
        t, v = t[keep], v[keep]
    q.used = int(t.size)
    if t.size > 1:
        d = np.diff(t)
        q.median_dt_s = float(np.median(d))
        limit = gap_limit(q.median_dt_s, max_gap_s)
        big = np.flatnonzero(d > limit)
        q.gaps = [(float(t[i]), float(t[i + 1])) for i in big]
        small = d[(d <= limit) & (d > missing_limit(q.median_dt_s))]
        q.missing_samples = int(np.sum(np.rint(small / q.median_dt_s) - 1)) if small.size else 0
    return t, v, q


# ---------------------------------------------------------------------------------- the trace
@dataclass
class MeasuredTrace:
    """A measured record, cleaned; times in s from `start_s`. Angles rad (yaw as measured, may be
    wrapped), rates rad/s, NaN where the record has none; wind (k, 3) ENU m/s, z up; thrust (k, 3) N
    in frame rotor."""

    path: str
    start_s: float
    t: np.ndarray  # joint sample times
    yaw: np.ndarray
    furl: np.ndarray
    yaw_rate: np.ndarray
    furl_rate: np.ndarray
    rotor_speed: np.ndarray
    wind_t: np.ndarray
    wind: np.ndarray
    thrust_t: np.ndarray | None
    thrust: np.ndarray | None
    quality: dict[str, TopicQuality]
    source: str  # "bag", "OpenFAST" or "FAST v7"
    topics: dict[str, str] = field(default_factory=dict)  # a bag's topics and their types
    twin: dict[str, np.ndarray] | None = None  # a comparison bag's /twin/joint_states (t, yaw, furl, rotor_speed[, thrust_t, thrust])
    recovered: list[dict[str, Any]] = field(default_factory=list)  # files salvaged because they were cut short (Bag.recovered_info)
    provenance: str = ""  # what wrote it (an OpenFAST text output's first line)
    thrust_channel: str = ""  # where `thrust` came from: a bag's topic, an OpenFAST channel (RtAeroFxh, RotThrust)

    @property
    def duration_s(self) -> float:
        return float(self.t[-1] - self.t[0]) if self.t.size > 1 else 0.0

    @property
    def label(self) -> str:
        """What and where it is, for messages: "bag PATH", "OpenFAST output PATH"."""
        return f"bag {self.path}" if self.source == "bag" else f"{self.source} output {self.path}"

    @property
    def wind_xy(self) -> np.ndarray:
        """Horizontal wind (k, 2) ENU m/s."""
        return self.wind[:, :2]

    @property
    def wind_z(self) -> np.ndarray:
        """Vertical wind (k,) m/s, up."""
        return self.wind[:, 2]

    @classmethod
    def from_bag(cls, path: str | Path, *, wind_topic: str = layout.WIND, joints_topic: str = layout.JOINT_STATES,
                 yaw_joint: str = layout.MEASURED_JOINTS[0], furl_joint: str = layout.MEASURED_JOINTS[1],
                 thrust_topic: str = layout.THRUST,
                 max_gap_s: float | None = None, twin_topic: str = layout.twin_topic(layout.JOINT_STATES)) -> MeasuredTrace:
        """Read and clean a bag of the project's layout (any form `open_bag` opens)."""
        return _from_bag(path, wind_topic, joints_topic, yaw_joint, furl_joint, thrust_topic, max_gap_s, twin_topic)

    @classmethod
    def from_openfast(cls, path: str | Path, max_gap_s: float | None = None) -> MeasuredTrace:
        """Read an OpenFAST .outb/.out or a FAST v7 text .out: yaw NacYaw, furl TailFurl, rotor speed
        RotSpeed, thrust (RotThrust, 0, 0), the hub wind in 3-D (furl_twin.io.openfast.output_series)."""
        return _from_openfast(Path(path), max_gap_s)

    def at(self, t_abs: np.ndarray) -> dict[str, np.ndarray]:
        """Yaw (unwrapped), furl, their rates and rotor speed interpolated at absolute times `t_abs`
        (e.g. FAST v7 on OpenFAST's samples); nothing is extrapolated."""
        t = np.asarray(t_abs, dtype=float) - self.start_s
        if t[0] < self.t[0] - 1e-9 or t[-1] > self.t[-1] + 1e-9:
            raise CompareError(f"{self.label}: covers {self.start_s + self.t[0]:g}..{self.start_s + self.t[-1]:g} s, "
                               f"not {t_abs[0]:g}..{t_abs[-1]:g} s")
        return {name: np.interp(t, self.t, v) for name, v in (
            ("yaw", np.unwrap(self.yaw)), ("furl", self.furl), ("yaw_rate", self.yaw_rate),
            ("furl_rate", self.furl_rate), ("rotor_speed", self.rotor_speed))}


def _stamp_choice(bag, read, topic: str, **kw):
    """Read with header stamps; fall back to log times when every stamp is zero."""
    out = read(topic, time="header", **kw)
    if out[0].size and not np.any(out[0]):
        return read(topic, time="log", **kw), "log"
    return out, "header"


def _from_bag(path, wind_topic: str, joints_topic: str, yaw_joint: str, furl_joint: str, thrust_topic: str,
              max_gap_s: float | None, twin_topic: str) -> MeasuredTrace:
    from furl_twin.io.bag import open_bag

    bag = open_bag(path)
    try:
        recovered = bag.recovered_info()
        topics = bag.topics()
        for need in (joints_topic, wind_topic):
            if need not in topics:
                listing = ", ".join(f"{k} [{v}]" for k, v in topics.items()) or "none"
                raise BagError(f"bag {path} has no topic {need} (topics: {listing})")
        try:
            (tj, pos, vel, _), tsrc = _stamp_choice(bag, bag.read_joint_states, joints_topic,
                                                    joints=(yaw_joint, furl_joint, layout.JOINTS[2]))
            has_rotor = True
        except BagError:
            (tj, pos, vel, _), tsrc = _stamp_choice(bag, bag.read_joint_states, joints_topic,
                                                    joints=(yaw_joint, furl_joint))
            has_rotor = False
        (tw, vx, vy, vz), wsrc = _stamp_choice(bag, bag.read_wind3, wind_topic)
        thrust = None
        if thrust_topic in topics:
            (tt, force, _), thsrc = _stamp_choice(bag, bag.read_thrust, thrust_topic)
            thrust = (tt, force, thsrc)
        twin = None
        if twin_topic in topics and twin_topic != joints_topic:
            try:
                (tx, px, vx_, _), _ = _stamp_choice(bag, bag.read_joint_states, twin_topic, joints=layout.JOINTS)
            except BagError:
                (tx, px, vx_, _), _ = _stamp_choice(bag, bag.read_joint_states, twin_topic, joints=layout.MEASURED_JOINTS)
            twin_thrust = layout.twin_topic(thrust_topic)
            tth = _stamp_choice(bag, bag.read_thrust, twin_thrust)[0][:2] if twin_thrust in topics else None
            twin = (tx, px, vx_, tth)
    finally:
        close = getattr(bag, "close", None)
        if close:
            close()
    if tj.size == 0:
        raise CompareError(f"bag {path}: topic {joints_topic} has no messages")
    if tw.size == 0:
        raise CompareError(f"bag {path}: topic {wind_topic} has no messages")
    rot = vel[:, 2] if has_rotor else np.full(tj.size, np.nan)
    jv = np.column_stack([pos[:, 0], pos[:, 1], vel[:, 0], vel[:, 1], rot])
    starts = [float(np.nanmin(tj)), float(np.nanmin(tw))]
    start = min(starts)
    tj_c, jv_c, qj = clean_series(joints_topic, tj - start, jv, need=(0, 1), max_gap_s=max_gap_s, time_source=tsrc)
    tw_c, wv_c, qw = clean_series(wind_topic, tw - start, np.column_stack([vx, vy, vz]), max_gap_s=max_gap_s, time_source=wsrc)
    quality = {"joints": qj, "wind": qw}
    th_t = th = None
    if thrust is not None:
        th_t, th, qt = clean_series(thrust_topic, thrust[0] - start, thrust[1], max_gap_s=max_gap_s, time_source=thrust[2])
        quality["thrust"] = qt
    twin_d = None
    if twin is not None:
        rot = twin[2][:, 2] if twin[2].shape[1] > 2 else np.full(twin[0].size, np.nan)
        tx, px, _ = clean_series(twin_topic, twin[0] - start, np.column_stack([twin[1][:, :2], rot]), need=(0, 1),
                                 max_gap_s=max_gap_s)
        twin_d = {"t": tx, "yaw": px[:, 0], "furl": px[:, 1], "rotor_speed": px[:, 2]}
        if twin[3] is not None:
            tt, ff, _ = clean_series(layout.twin_topic(thrust_topic), twin[3][0] - start, twin[3][1], max_gap_s=max_gap_s)
            twin_d.update(thrust_t=tt, thrust=ff)
    if tj_c.size < 3:
        raise CompareError(f"bag {path}: topic {joints_topic} has {tj_c.size} usable {yaw_joint}/{furl_joint} samples (need >= 3)")
    if tw_c.size < 2:
        raise CompareError(f"bag {path}: topic {wind_topic} has {tw_c.size} usable samples (need >= 2)")
    return check_bounds(MeasuredTrace(path=str(path), start_s=start, t=tj_c, yaw=jv_c[:, 0], furl=jv_c[:, 1],
                                      yaw_rate=jv_c[:, 2], furl_rate=jv_c[:, 3], rotor_speed=jv_c[:, 4], wind_t=tw_c,
                                      wind=wv_c, thrust_t=th_t, thrust=th, quality=quality, source="bag",
                                      topics=topics, twin=twin_d, recovered=recovered,
                                      thrust_channel=f"{thrust_topic} force x" if th is not None else ""))



def _from_openfast(path: Path, max_gap_s: float | None) -> MeasuredTrace:
    from furl_twin.io.openfast import output_series, read_output

    out = read_output(path)
    s = output_series(out)
    thrust_channel = next((c for c in ("RotThrust", "LSShftFxa") if out.has(c)), "") if s.thrust is not None else ""
    if out.has("RtAeroFxh"):  # AeroDyn's own force along the shaft; RotThrust adds the rotor's weight on the tilt
        s.thrust, thrust_channel = out.si("RtAeroFxh", "force"), "RtAeroFxh"
    provenance = "OpenFAST binary output"
    if path.suffix.lower() == ".out":
        with path.open("rb") as f:
            head = f.read(4096).decode("latin-1").splitlines()
        provenance = next((ln.strip() for ln in head if ln.strip()), "")[:160]
    source = "FAST v7" if "FAST (v7" in provenance else "OpenFAST"
    start = float(s.t[0])
    t = s.t - start
    n = t.size
    rot = s.rotor_speed if s.rotor_speed is not None else np.full(n, np.nan)
    jv = np.column_stack([s.yaw, s.furl, s.yaw_rate, s.furl_rate, rot])
    wz = s.wind_z if s.wind_z is not None else np.zeros(n)
    tj, jv_c, qj = clean_series(f"{path.name} yaw/furl", t, jv, need=(0, 1), max_gap_s=max_gap_s, time_source="file")
    tw, wv_c, qw = clean_series(f"{path.name} hub wind", t, np.column_stack([s.wind_xy, wz]), max_gap_s=max_gap_s,
                                time_source="file")
    quality = {"joints": qj, "wind": qw}
    th_t = th = None
    if s.thrust is not None:
        th_t, th, quality["thrust"] = clean_series(f"{path.name} thrust", t, np.column_stack([s.thrust, np.zeros((n, 2))]),
                                                   max_gap_s=max_gap_s, time_source="file")
    return check_bounds(MeasuredTrace(path=str(path), start_s=start, t=tj, yaw=jv_c[:, 0], furl=jv_c[:, 1],
                                      yaw_rate=jv_c[:, 2], furl_rate=jv_c[:, 3], rotor_speed=jv_c[:, 4], wind_t=tw,
                                      wind=wv_c, thrust_t=th_t, thrust=th, quality=quality, source=source,
                                      provenance=provenance, thrust_channel=thrust_channel))


def check_bounds(m: MeasuredTrace) -> MeasuredTrace:
    """`m`, or a CompareError naming the first sample beyond BOUNDS (a 1e6 m/s wind, a 1e300 rad yaw)."""
    for name, (t, v) in {"wind": (m.wind_t, m.wind), "yaw": (m.t, m.yaw), "furl": (m.t, m.furl),
                         "yaw_rate": (m.t, m.yaw_rate), "furl_rate": (m.t, m.furl_rate),
                         "rotor_speed": (m.t, m.rotor_speed), "thrust": (m.thrust_t, m.thrust)}.items():
        if v is None:
            continue
        limit, unit = BOUNDS[name]
        a = np.abs(np.asarray(v, dtype=float).reshape(len(t), -1))
        bad = np.flatnonzero(np.any(a > limit, axis=1))  # NaN (no value) passes
        if bad.size:
            i = int(bad[0])
            raise CompareError(f"{m.label}: {name} {float(np.nanmax(a[i])):g} {unit} at t = {float(t[i]):.3f} s is "
                               f"beyond the ±{limit:g} {unit} a record may hold; not a turbine's record")
    return m


def recovered_text(m: MeasuredTrace) -> str:
    """One line saying that (and how much of) a bag was salvaged, or '' for a whole bag."""
    if not m.recovered:
        return ""
    parts = [f"{Path(r['file']).name}: {r['messages']} messages up to {r['until_s']:.1f} s from the bag's start "
             f"({r['bytes_read']} of {r['file_bytes']} bytes readable; {r['reason']})" for r in m.recovered]
    return (f"bag {m.path} was cut short (its writer did not close it) and was salvaged: " + "; ".join(parts)
            + f"; the record used ends at {m.duration_s:.1f} s")
