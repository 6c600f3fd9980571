"""Wind logs -> wind sources: field logs (TOA5, CSV/SCADA text), OpenFAST uniform wind, TurbSim fields, bags.

Field logs (.csv, .tsv, .txt, .dat, or any file whose first line is a TOA5 environment line)
    read by `furl_twin.wind.fieldlog` (streamed in chunks; columns, time stamps, units, direction
    conventions, missing values and gaps: docs/wind_logs.md). The plain `time_s,speed_mps[,direction_deg]`
    CSV is its simplest case: time in s used as given, direction default 270.
OpenFAST uniform wind (InflowWind WindType = 2)
    comment lines start with `!`, `#` or `%`; 8 or 9 columns (space, tab or comma separated):
    time, horizontal speed V, direction δ, vertical speed V_z, horizontal shear, vertical power-law
    shear, linear vertical shear, gust speed V_g, [upflow angle α]. At the hub (the reference
    point (0, 0, RefHt)) the shears vanish and InflowWind gives V_h = cos α (V + V_g) − sin α V_z along
    (cos δ, −sin δ) of its inertial X, Y (δ > 0 turns the wind from +X towards −Y), and the
    vertical W = sin α (V + V_g) + cos α V_z. With X = east, Y = north (the twin's ENU) the
    meteorological direction is DIR = 270° + δ. Pinned against OpenFAST's own Wind1VelX/Y/Z
    output in test/test_wind_logs.py. Read here, not by weio: its FASTWndFile takes neither
    commas nor `#`/`%` comments, passes bad cells on as strings and does not name the upflow column.
    A file with nonzero shear columns is a field (`UniformShearWind`, wind/uniform.py: InflowWind's
    formulas at any point) about RefHt and RefLength (`read_openfast_wind`); its hub wind is as above.
TurbSim full field (.bts, InflowWind WindType = 3)
    read by `furl_twin.wind.turbsim` (weio, header and size checked first) into a `GridField`.
Bag (MCAP / rosbag2 .db3 / rosbag2 directory)
    the wind topic (default /wind), x, y and z, read by `furl_twin.io.bag.open_bag(path).read_wind3(topic)`;
    time is made relative to the first wind message, whose absolute time is the source's `epoch_s`.

`from=`/`to=` (the commands' --from/--to) window every kind: seconds on the log's time axis (the
time column of a log in seconds; since the first sample of a time-stamped log or a bag) or, for
time-stamped logs and bags, an absolute time stamp; the window's start becomes t = 0. Rows are
turned into (vx, vy[, vz]) and the components are interpolated linearly (a 359° -> 1° turn stays
short). Every problem is one WindError line naming `file:line` and the column.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from furl_twin.errors import FurlTwinError, WindError
from furl_twin.io.bag import layout
from furl_twin.wind.fieldlog import LogOptions, file_error, parse_instant, quote, read_field_log
from furl_twin.model.frames import met_dir_to_heading
from furl_twin.numbers import finite_number
from furl_twin.wind import Tabulated, WindSource
from furl_twin.wind.uniform import UniformShearWind

FIELD_SUFFIXES = (".csv", ".tsv", ".txt", ".dat")
OPENFAST_SUFFIXES = (".wnd", ".hh")
FULL_FIELD_SUFFIXES = (".bts",)
BAG_SUFFIXES = (".mcap", ".db3")
DEFAULT_WIND_TOPIC = layout.WIND
DEFAULT_DIRECTION_DEG = 270.0
#: Largest |shear| a uniform wind file may give: the linear shears (per RefLength) and the power-law exponent.
MAX_LINEAR_SHEAR, MAX_POWER_LAW = 5.0, 2.0


def _read_lines(path: Path) -> list[str]:
    try:
        return path.read_text(encoding="utf-8-sig").splitlines()
    except UnicodeDecodeError as e:
        raise WindError(f"wind log {path}: not a text file ({e.reason} at byte {e.start})") from None
    except OSError as e:
        raise file_error(path, e) from None


def _number(text: str, where: str, column: str) -> float:
    return finite_number(f"{where}: {column}", text, WindError, shown=lambda t: quote(t.strip()))


def _to_table(path: Path, lines: list[int], t, speed, direction_deg) -> tuple[np.ndarray, ...]:
    """Check time order and speed sign row by row, then (t, vx, vy)."""
    t = np.asarray(t, dtype=np.float64)
    speed = np.asarray(speed, dtype=np.float64)
    bad = np.flatnonzero(np.diff(t) <= 0.0)
    if bad.size:
        i = int(bad[0]) + 1
        raise WindError(f"{path}:{lines[i]}: time must increase strictly, got {t[i]:g} after {t[i - 1]:g}")
    heading = met_dir_to_heading(np.asarray(direction_deg, dtype=np.float64))
    return t, speed * np.cos(heading), speed * np.sin(heading)


def read_csv_wind(path, options: LogOptions | None = None) -> Tabulated:
    """Wind from a field log: TOA5 or delimited text with a header (see module doc)."""
    path = Path(path)
    t, vx, vy, vz, epoch, report = read_field_log(path, options)
    return Tabulated(t, vx, vy, vz, label=path.name, epoch_s=epoch, report=report, copy=False)


def _window(path: Path, t, columns: list, opts: LogOptions | None, epoch: float | None):
    """Rows of an in-memory table inside from=/to=, time shifted so the window starts at t = 0."""
    if opts is None or (opts.t_from is None and opts.t_to is None):
        return t, columns, epoch
    bounds = []
    for name, text in (("from", opts.t_from), ("to", opts.t_to)):
        if text is None:
            bounds.append(None)
            continue
        try:
            v = float(text)
            if not math.isfinite(v):
                raise ValueError
        except ValueError:
            if epoch is None:
                raise WindError(f"--{name} {text}: {path.name}'s time is in seconds; give --{name} in seconds") from None
            v = parse_instant(text, opts, f"--{name} {text}") / 1e6 - epoch
        bounds.append(v)
    lo, hi = bounds
    keep = np.ones(t.shape, dtype=bool)
    if lo is not None:
        keep &= t >= lo
    if hi is not None:
        keep &= t <= hi
    if not keep.any():
        raise WindError(f"{path}: no samples in the window --from {opts.t_from} --to {opts.t_to} "
                        f"(the log covers {t[0]:g}..{t[-1]:g} s)")
    shift = lo if lo is not None else 0.0
    new_epoch = None if epoch is None else epoch + shift
    return t[keep] - shift, [None if c is None else c[keep] for c in columns], new_epoch


def _only_window(path: Path, options: LogOptions | None, kind: str) -> None:
    extra = [k for k in (options.given if options else ()) if k not in ("from", "to", "after_end")]
    if extra:
        raise WindError(f"wind log {path}: option {extra[0]}= is for field logs (CSV, TOA5); {kind} takes only "
                        f"from=, to= and after_end=")


# each column's range: (lo, hi) in its unit; a `.wnd`'s V + V_g lies in the speeds' range too
MAX_SPEED_MPS = 100.0
WND_BOUNDS = {1: (0.0, MAX_SPEED_MPS), 2: (-720.0, 720.0), 3: (-MAX_SPEED_MPS, MAX_SPEED_MPS),
              4: (-MAX_LINEAR_SHEAR, MAX_LINEAR_SHEAR), 5: (-MAX_POWER_LAW, MAX_POWER_LAW),
              6: (-MAX_LINEAR_SHEAR, MAX_LINEAR_SHEAR), 7: (-MAX_SPEED_MPS, MAX_SPEED_MPS), 8: (-90.0, 90.0)}


def check_bounds(where, names, a: np.ndarray, bounds: dict[int, tuple[float, float]]) -> None:
    """Every column k of `a` within bounds[k] and, for a `.wnd`, speed + gust within [0, MAX_SPEED_MPS]:
    otherwise a WindError naming where(row) and the column (a gust of -100 m/s reversed the wind)."""
    for k, (lo, hi) in bounds.items():
        bad = np.flatnonzero((a[:, k] < lo) | (a[:, k] > hi))
        if bad.size:
            i = int(bad[0])
            raise WindError(f"{where(i)}: {names[k]} (column {k + 1}) {a[i, k]:g} is outside {lo:g}..{hi:g}")
    if a.shape[1] > 7:
        total = a[:, 1] + a[:, 7]
        bad = np.flatnonzero((total < 0.0) | (total > MAX_SPEED_MPS))
        if bad.size:
            i = int(bad[0])
            raise WindError(f"{where(i)}: wind speed + gust speed (columns 2 + 8) is {total[i]:g} m/s, "
                            f"outside 0..{MAX_SPEED_MPS:g} m/s")


def companion_refs(path: Path) -> dict[str, float]:
    """RefHt_Uni and RefLength from the InflowWind file beside a uniform wind file (`STEM_InflowWind.dat`),
    read by weio; {} when there is none. A companion that turns the wind (PropagationDir, VFlowAng) is refused."""
    from furl_twin.io.weiofile import entry, read_fast_input

    companion = path.with_name(f"{path.stem}_InflowWind.dat")
    if not companion.is_file():
        return {}
    f = read_fast_input(companion, WindError, "InflowWind file")
    refs = {}
    for key, name in (("RefHt_Uni", "refht"), ("RefLength", "reflength")):
        try:
            refs[name] = _number(str(entry(f, key)), str(companion), key)
        except KeyError:
            continue
    for key in ("PropagationDir", "VFlowAng"):
        try:
            v = _number(str(entry(f, key)), str(companion), key)
        except KeyError:
            continue
        if v != 0.0:
            raise WindError(f"{companion}: {key} = {v:g} deg turns the whole wind; give the turn in the wind file's "
                            f"direction column instead (only 0 is read)")
    return refs


def read_openfast_wind(path, options: LogOptions | None = None, *, refht: float | None = None,
                       reflength: float | None = None, defaults: dict | None = None) -> Tabulated:
    """Wind from an OpenFAST/AeroDyn uniform (hub-height) wind file `.wnd`/`.hh` (see module doc).

    With shear columns the source is a `UniformShearWind` (InflowWind's field, wind/uniform.py),
    about RefHt and RefLength: `refht=`/`reflength=` if given, else the file's InflowWind companion's
    (`companion_refs`), else the turbine's hub height and rotor diameter (`defaults`: TURBINE_KEYS
    values of wind/spec.py, else its 18 m and 2.2 m)."""
    path = Path(path)
    names = ("time", "wind speed", "wind direction", "vertical speed", "horizontal shear",
             "vertical shear", "linear vertical shear", "gust speed", "upflow angle")
    data, line_of = [], []
    for lineno, raw in enumerate(_read_lines(path), start=1):
        line = raw.strip()
        if not line or line[0] in "!#%":
            continue
        fields = line.replace(",", " ").split()
        where = f"{path}:{lineno}"
        if len(fields) not in (8, 9):
            raise WindError(f"{where}: expected 8 or 9 columns (time, speed, direction, vertical speed, "
                            f"3 shears, gust[, upflow]), got {len(fields)}")
        row = [_number(f, where, f"{names[k]} (column {k + 1})") for k, f in enumerate(fields)]
        if row[1] < 0.0:
            raise WindError(f"{where}: wind speed (column 2) must be >= 0, got {row[1]:g}")
        data.append(row + [0.0] * (9 - len(row)))
        line_of.append(lineno)
    if not data:
        raise WindError(f"{path}: no data rows (comment lines start with '!')")
    _only_window(path, options, "OpenFAST wind")
    a = np.asarray(data)
    check_bounds(lambda i: f"{path}:{line_of[i]}", names, a, WND_BOUNDS)
    upflow = np.deg2rad(a[:, 8])
    horizontal = np.cos(upflow) * (a[:, 1] + a[:, 7]) - np.sin(upflow) * a[:, 3]
    vertical = np.sin(upflow) * (a[:, 1] + a[:, 7]) + np.cos(upflow) * a[:, 3]
    t, vx, vy = _to_table(path, line_of, a[:, 0], horizontal, DEFAULT_DIRECTION_DEG + a[:, 2])
    columns = [vx, vy, vertical, a[:, 1], np.deg2rad(a[:, 2]), upflow, a[:, 4], a[:, 5], a[:, 6]]
    t, columns, _ = _window(path, t, columns, options, None)
    vx, vy, vz, *shear = columns
    if not np.any(a[:, 4:7]):
        return Tabulated(t, vx, vy, vz, label=path.name)
    defaults = defaults or {}
    refs = {**{"refht": defaults.get("hub_height_m", 18.0), "reflength": defaults.get("rotor_diameter_m", 2.2)},
            **companion_refs(path), **{k: v for k, v in (("refht", refht), ("reflength", reflength)) if v is not None}}
    return UniformShearWind(t, vx, vy, vz, speed=shear[0], direction_rad=shear[1], upflow_rad=shear[2],
                            h_shear=shear[3], v_shear=shear[4], v_lin_shear=shear[5], ref_height_m=refs["refht"],
                            ref_length_m=refs["reflength"], label=path.name)


def is_bag_path(path) -> bool:
    """True for an .mcap/.db3 file or a rosbag2 directory (one holding metadata.yaml)."""
    path = Path(path)
    return path.suffix.lower() in BAG_SUFFIXES or (path.is_dir() and (path / "metadata.yaml").is_file())


def read_bag_wind(path, topic: str = DEFAULT_WIND_TOPIC, options: LogOptions | None = None) -> Tabulated:
    """Wind from a bag's wind topic (Vector3Stamped or TwistStamped, ENU m/s, z up, header stamps).

    Time is made relative to the first wind message (its absolute time: `epoch_s`), so a recorded
    run replays from t = 0; messages are put in stamp order and, of messages with the same stamp,
    the last one is kept.
    """
    path = Path(path)
    if not path.exists():
        raise WindError(f"wind log {path}: file not found")
    from furl_twin.io.bag import open_bag

    _only_window(path, options, "a bag")
    try:
        with open_bag(path) as bag:
            t, vx, vy, vz = bag.read_wind3(topic)
            recovered = bag.recovered_info()
    except FurlTwinError as e:
        raise WindError(str(e)) from None
    t = np.asarray(t, dtype=np.float64)
    if t.size == 0:
        raise WindError(f"wind log {path}: topic {topic} has no messages")
    order = np.argsort(t, kind="stable")
    t = t[order]
    vx, vy, vz = (np.asarray(c, dtype=np.float64)[order] for c in (vx, vy, vz))
    check_bounds(lambda i: f"wind log {path}: {topic} message {int(order[i]) + 1}", ["x", "y", "z"],
                 np.column_stack([vx, vy, vz]), {k: (-MAX_SPEED_MPS, MAX_SPEED_MPS) for k in range(3)})
    keep = np.append(np.diff(t) > 0.0, True)
    epoch = float(t[0])
    messages = int(t.size)
    t, (vx, vy, vz), epoch = _window(path, t[keep] - epoch, [vx[keep], vy[keep], vz[keep]], options, epoch)
    report = BagWindReport(str(path), topic, messages, float(t[-1]), recovered)
    return Tabulated(t, vx, vy, vz if np.any(vz) else None, label=f"{path.name}#{topic}", epoch_s=epoch,
                     report=report)


@dataclass
class BagWindReport:
    """What a `log:BAG` wind read: its topic's messages, how long the wind lasts and, for a bag
    that was cut short (its writer did not close it), what was salvaged (`Bag.recovered_info()`:
    messages, up to what time, bytes readable, why it stopped; `[]` for a whole bag)."""

    path: str
    topic: str
    messages: int
    duration_s: float
    recovered: list[dict] = field(default_factory=list)

    def salvaged_text(self) -> str:
        """One line naming the salvaged bag and how much of it was recovered, or '' for a whole bag."""
        if not self.recovered:
            return ""
        parts = [f"{Path(r['file']).name}: {r['messages']} messages up to {r['until_s']:.1f} s from the bag's start "
                 f"({r['bytes_read']} of {r['file_bytes']} bytes readable; {r['reason']})" for r in self.recovered]
        return (f"wind log bag {self.path} was cut short (its writer did not close it) and was salvaged: "
                + "; ".join(parts) + f"; the wind used ends at {self.duration_s:.1f} s")

    def summary(self) -> str:
        text = f"{self.messages} messages on {self.topic}"
        if self.recovered:
            until = max(r["until_s"] for r in self.recovered)
            text += f", from a bag cut short and salvaged (up to {until:.1f} s)"
        return text

    def as_dict(self) -> dict:
        return {"path": self.path, "topic": self.topic, "messages": self.messages, "duration_s": self.duration_s,
                "recovered": [dict(r) for r in self.recovered]}


def _is_toa5(path: Path) -> bool:
    try:
        with open(path, "rb") as f:
            head = f.read(8)
    except OSError:
        return False
    return head.lstrip(b"\xef\xbb\xbf").startswith((b'"TOA5"', b"TOA5,"))


def load_wind_log(path, topic: str | None = None, options: LogOptions | None = None, *,
                  uniform: dict | None = None) -> WindSource:
    """Read any supported wind log, chosen by its name (a TOA5 file also by its first line).
    `uniform`: keyword arguments of `read_openfast_wind` (refht, reflength, defaults) for .wnd/.hh files."""
    path = Path(path)
    suffix = path.suffix.lower()
    if is_bag_path(path):
        return read_bag_wind(path, topic or DEFAULT_WIND_TOPIC, options)
    if topic is not None:
        raise WindError(f"wind log {path}: a '#topic' suffix is only for bags (.mcap, .db3, rosbag2 directory)")
    if not path.exists():
        raise WindError(f"wind log {path}: file not found")
    if path.is_dir():
        raise WindError(f"wind log {path}: directory without metadata.yaml, not a rosbag2 bag")
    if suffix in FIELD_SUFFIXES or _is_toa5(path):
        return read_csv_wind(path, options)
    if suffix in OPENFAST_SUFFIXES:
        return read_openfast_wind(path, options, **(uniform or {}))
    if suffix in FULL_FIELD_SUFFIXES:
        from furl_twin.wind.turbsim import read_turbsim

        return read_turbsim(path, options)
    raise WindError(f"wind log {path}: unknown kind {suffix or '(no extension)'!r}; expected a field log "
                    f"(.csv, .tsv, .txt, .dat, TOA5), .wnd/.hh (OpenFAST), .bts (TurbSim), .mcap/.db3 or a rosbag2 directory")
