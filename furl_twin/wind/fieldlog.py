"""Field wind logs as loggers write them: Campbell Scientific TOA5 and delimited text with a header.

Read in chunks of CHUNK_ROWS rows with numpy, so memory grows with the rows kept (the window), not
with the file, and a bad row is reported (file:line, column, reason) when the reader reaches it.
The options (`LogOptions`, from the `log:PATH?key=value&...` query of a wind spec) and every rule
are described once, in docs/wind_logs.md; `LOG_OPTIONS_HELP` is their one-paragraph summary.
"""
from __future__ import annotations

import bisect
import contextlib
import contextvars
import math
import re
import time
import warnings
from dataclasses import dataclass, field
from datetime import datetime, timezone
from itertools import repeat
from pathlib import Path

import numpy as np

from furl_twin.errors import WindError
from furl_twin.model.frames import met_dir_to_heading
from furl_twin.numbers import finite_number

CHUNK_ROWS = 1 << 14
CHUNK_CHARS = 1 << 21   # a chunk's rows x its widest line: numpy pads every line of a chunk to the widest
MAX_LINE_CHARS = 1 << 16
MAX_CELL_CHARS = 256
MAX_TZ_CHARS = 64
MAX_SPEED_MPS = 100.0   # as furl_twin.wind.base.MAX_WIND_MPS
DIR_RANGE_DEG = (-360.0, 720.0)
MAX_WINDOW_S = 1e10     # --from/--to in seconds: about 300 years
UNIX_RANGE_S = (-62135596800.0, 253402300799.0)  # years 1 .. 9999, as datetime
MEMORY_FIXED_BYTES = 64 * 2**20   # reading a log takes at most this plus MEMORY_PER_FILE_BYTE x its size
MEMORY_PER_FILE_BYTE = 16
_QUOTE = contextvars.ContextVar("furl_twin_fieldlog_quote", default=True)
_DEADLINE = contextvars.ContextVar("furl_twin_fieldlog_deadline", default=None)
DEFAULT_SENTINELS = (-9999.0, 9999.0)
MISSING_TOKENS = frozenset({"", "nan", "na", "n/a", "null", "none"})
GAP_FACTOR = 5.0        # a gap is longer than 5 median intervals (wind logs and compared records alike)
MISSING_FACTOR = 1.5    # an interval longer than 1.5 median intervals has missing samples
POLICIES = ("interpolate", "hold", "stop")
DUPLICATES = ("error", "drop", "mean")
AFTER_END = ("stop", "hold")
SPEED_UNITS = {
    "m/s": 1.0, "mps": 1.0, "m s-1": 1.0, "m s^-1": 1.0, "ms-1": 1.0, "meters/second": 1.0,
    "meter/second": 1.0, "metres/second": 1.0,
    "km/h": 1.0 / 3.6, "kmh": 1.0 / 3.6, "kph": 1.0 / 3.6, "km/hr": 1.0 / 3.6,
    "mph": 0.44704, "mi/h": 0.44704, "miles/hour": 0.44704,
    "kn": 1852.0 / 3600.0, "kt": 1852.0 / 3600.0, "kts": 1852.0 / 3600.0, "knot": 1852.0 / 3600.0,
    "knots": 1852.0 / 3600.0,
}
_NAME_SUFFIX_UNITS = {"mps": "m/s", "ms": "m/s", "kmh": "km/h", "kph": "km/h", "mph": "mph", "kn": "kn",
                      "kt": "kn", "kts": "kn", "knots": "kn"}
OPTION_KEYS = ("time", "speed", "dir", "u", "v", "w", "units", "tz", "time_format", "dir_convention",
               "dir_offset", "missing", "gaps", "max_gap", "sep", "from", "to", "decimal", "duplicates", "after_end")
LOG_OPTIONS_HELP = ("log options (log:PATH?key=value&...; docs/wind_logs.md): time=, speed=, dir=, u=, v=, w= "
                    "(columns by name); units=m/s|km/h|mph|kn; tz=UTC|+01:00|Europe/Paris; time_format=STRPTIME "
                    "(or unix); dir_convention=from|towards; dir_offset=DEG; missing=-9999,9999; gaps=interpolate|hold|stop; "
                    "max_gap=S; sep=,|;|tab; decimal=.|, (a decimal comma needs another sep); duplicates=error|drop|mean "
                    "(repeated or backward stamps); after_end=stop|hold (a run longer than the log); from=, to= (timestamp or s)")

# column names recognised automatically (lower case, units and separators stripped)
_TIME_NAMES = re.compile(r"^(time_s|time|timestamp|tmstamp|datetime|date_time|datetimeutc|date_time_utc|"
                         r"time_utc|utc|epoch|unix_?time|t)$")
_SPEED_NAMES = re.compile(r"^(speed_mps|speed|wind_speed|windspeed|wspd|ws|ws_.*|wspd_.*|wind_?speed_.*|"
                          r"speed_.*)$")
_DIR_NAMES = re.compile(r"^(direction_deg|direction|dir|wind_dir|wind_direction|winddir|wdir|wd|wd_.*|wdir_.*|"
                        r"wind_?dir(ection)?_.*|dir_.*|direction_.*)$")
_U_NAMES = re.compile(r"^(u|ux|u_x|vx|vx_mps|u_mps|u_e|ue|u_east)$")
_V_NAMES = re.compile(r"^(v|uy|u_y|vy|vy_mps|v_mps|v_n|vn|v_north)$")
_W_NAMES = re.compile(r"^(w|uz|u_z|vz|vz_mps|w_mps|w_up)$")
_STAT_SUFFIX = re.compile(r"_(std|stdev|sd|max|min|sigma|var|tot)$")


@dataclass
class LogOptions:
    """What a `log:` query may say (docs/wind_logs.md), parsed; None: found from the file or the default."""

    time: str | None = None
    speed: str | None = None
    dir: str | None = None
    u: str | None = None
    v: str | None = None
    w: str | None = None
    units: str | None = None
    tz: str | None = None
    time_format: str | None = None
    dir_convention: str = "from"
    dir_offset: float = 0.0
    missing: tuple[float, ...] = DEFAULT_SENTINELS
    gaps: str = "interpolate"
    max_gap: float | None = None
    sep: str | None = None
    t_from: str | None = None
    t_to: str | None = None
    decimal: str = "."
    duplicates: str = "error"
    after_end: str = "stop"
    given: tuple[str, ...] = ()

    @classmethod
    def from_query(cls, items: dict[str, str]) -> "LogOptions":
        """Options from `key=value` pairs (keys in OPTION_KEYS); each bad value is one WindError."""
        o = cls(given=tuple(items))
        for key, value in items.items():
            if key not in OPTION_KEYS:
                raise WindError(f"unknown log option {key!r} (options: {', '.join(OPTION_KEYS)})")
            if value == "":
                raise WindError(f"log option {key}= needs a value")
            if key in ("time", "speed", "dir", "u", "v", "w", "time_format"):
                setattr(o, key, value)
            elif key == "tz":
                _Zone(value)
                o.tz = value
            elif key == "units":
                o.units = _unit_name(value, "units=")
            elif key == "dir_convention":
                if value.lower() not in ("from", "towards"):
                    raise WindError(f"dir_convention must be 'from' (meteorological) or 'towards', got {value!r}")
                o.dir_convention = value.lower()
            elif key == "dir_offset":
                o.dir_offset = _option_number("dir_offset", value)
            elif key == "missing":
                o.missing = tuple(_option_number("missing", x) for x in value.split(",") if x.strip())
            elif key == "gaps":
                if value.lower() not in POLICIES:
                    raise WindError(f"gaps must be one of {', '.join(POLICIES)}, got {value!r}")
                o.gaps = value.lower()
            elif key == "max_gap":
                o.max_gap = _option_number("max_gap", value)
                if o.max_gap <= 0.0:
                    raise WindError(f"max_gap must be > 0 s, got {value!r}")
            elif key == "decimal":
                if value not in (".", ","):
                    raise WindError(f"decimal must be . or , got {value!r}")
                o.decimal = value
            elif key == "duplicates":
                if value.lower() not in DUPLICATES:
                    raise WindError(f"duplicates must be one of {', '.join(DUPLICATES)}, got {value!r}")
                o.duplicates = value.lower()
            elif key == "after_end":
                if value.lower() not in AFTER_END:
                    raise WindError(f"after_end must be stop or hold, got {value!r}")
                o.after_end = value.lower()
            elif key == "sep":
                seps = {",": ",", ";": ";", "tab": "\t", "\\t": "\t", "|": "|"}
                if value.lower() not in seps:
                    raise WindError(f"sep must be one of , ; tab |, got {value!r}")
                o.sep = seps[value.lower()]
            else:
                setattr(o, "t_from" if key == "from" else "t_to", value)
        if o.decimal == "," and o.sep == ",":
            raise WindError("decimal=, needs another column separator: sep=; or sep=tab")
        if (o.u is None) != (o.v is None):
            raise WindError("u= and v= go together (the two horizontal components)")
        if o.u is not None and (o.speed is not None or o.dir is not None):
            raise WindError("give either speed= (and dir=) or u=&v=, not both")
        return o


@contextlib.contextmanager
def contents_hidden():
    """Within it, errors name a file's line and column but never quote its text (a live change,
    whose messages go to a log other people read, must not leak the file it was pointed at)."""
    token = _QUOTE.set(False)
    try:
        yield
    finally:
        _QUOTE.reset(token)


@contextlib.contextmanager
def deadline(monotonic_s: float):
    """Within it, a read still running at time.monotonic() = monotonic_s stops with a WindError
    (a live change's build that overran its budget ends instead of running on)."""
    token = _DEADLINE.set(monotonic_s)
    try:
        yield
    finally:
        _DEADLINE.reset(token)


def memory_bound(size_bytes: float) -> float:
    """The most bytes reading a field log of `size_bytes` holds at once (docs/reliability.md, Wind logs):
    chunks of at most CHUNK_CHARS padded characters, and about 24-48 bytes per kept row of >= 4 bytes."""
    return MEMORY_FIXED_BYTES + MEMORY_PER_FILE_BYTE * float(size_bytes)


def _clip(text, limit: int = 40) -> str:
    """A file's text as an error shows it: at most `limit` characters, or not at all (contents_hidden)."""
    text = str(text)
    if not _QUOTE.get():
        return f"<{len(text)} characters, not shown>"
    return text if len(text) <= limit else text[:limit - 3] + "..."


def quote(text, limit: int = 40) -> str:
    """A file's text as an error quotes it: `_clip`, in quotes when shown (every log reader's errors)."""
    return repr(_clip(text, limit)) if _QUOTE.get() else _clip(text, limit)


def _option_number(name: str, text: str) -> float:
    return finite_number(f"log option {name}=", text, WindError)


def _unit_name(text: str, where: str) -> str:
    key = text.strip().lower()
    if key not in SPEED_UNITS:
        raise WindError(f"{where} unknown speed unit {text!r}; expected m/s, km/h, mph or kn (knots)")
    return key


# ------------------------------------------------------------------------------- report
@dataclass
class Span:
    """Missing wind between two good samples (or at an end): times in s on the source's axis."""

    start_s: float
    end_s: float
    line: int
    rows: int

    @property
    def length_s(self) -> float:
        return self.end_s - self.start_s


@dataclass
class LogReport:
    """What the reader found and did: rows kept, missing values, missing spans and gaps (spans
    longer than max_gap), the policy, the columns and units used."""

    path: str
    rows: int = 0
    missing_values: int = 0
    missing_by_column: dict[str, int] = field(default_factory=dict)
    spans: list[Span] = field(default_factory=list)
    max_gap_s: float = math.nan
    median_dt_s: float = math.nan
    policy: str = "interpolate"
    columns: dict[str, str] = field(default_factory=dict)
    units: str = "m/s"
    epoch_s: float | None = None
    tz: str | None = None          # the zone naive stamps were read in; None: time in seconds
    decimal: str = "."
    duplicates: str = "error"
    dropped: int = 0               # rows dropped (duplicates=drop) or merged (mean) for their stamp

    @property
    def gaps(self) -> list[Span]:
        return [s for s in self.spans if s.length_s > self.max_gap_s]

    def longest(self) -> Span | None:
        return max(self.spans, key=lambda s: s.length_s) if self.spans else None

    def where(self, s: Span) -> str:
        """`line N, A..B s` and the absolute times when the log has them."""
        text = f"line {s.line}, {s.start_s:.6g}..{s.end_s:.6g} s"
        if self.epoch_s is not None:
            text += f" ({_iso(self.epoch_s + s.start_s)} .. {_iso(self.epoch_s + s.end_s)})"
        return text

    def summary(self) -> str:
        text = f"{self.rows} rows, {self.missing_values} missing values, {len(self.spans)} missing spans"
        gaps = self.gaps
        if self.spans:
            lg = self.longest()
            text += f" (longest {lg.length_s:.4g} s at {self.where(lg)})"
        text += f", {len(gaps)} gaps > {self.max_gap_s:.4g} s, gaps={self.policy}"
        if self.dropped:
            text += f", {self.dropped} rows {'dropped' if self.duplicates == 'drop' else 'merged'} for their stamps"
        return text + "; " + self.assumed()

    def assumed(self) -> str:
        """The columns, units, time zone and decimal mark the reader took, as one phrase."""
        cols = ", ".join(f"{k}={v}" for k, v in self.columns.items())
        zone = f"stamps in {self.tz}" if self.tz else "time in seconds"
        return f"read {cols}; speeds in {self.units}; {zone}; decimal '{self.decimal}'"

    def as_dict(self) -> dict:
        lg = self.longest()
        return {"path": self.path, "rows": self.rows, "missing_values": self.missing_values,
                "missing_by_column": dict(self.missing_by_column), "missing_spans": len(self.spans),
                "gaps": [{"start_s": s.start_s, "end_s": s.end_s, "length_s": s.length_s, "line": s.line}
                         for s in self.gaps],
                "longest_s": lg.length_s if lg else 0.0, "longest_line": lg.line if lg else None,
                "max_gap_s": _finite(self.max_gap_s), "median_dt_s": _finite(self.median_dt_s), "policy": self.policy,
                "columns": dict(self.columns), "units": self.units, "epoch_s": self.epoch_s, "tz": self.tz,
                "decimal": self.decimal, "duplicates": self.duplicates, "dropped": self.dropped}


def _finite(x: float) -> float | None:
    return x if math.isfinite(x) else None


def _iso(epoch_s: float) -> str:
    return datetime.fromtimestamp(epoch_s, tz=timezone.utc).isoformat(timespec="milliseconds").replace("+00:00", "Z")


# ------------------------------------------------------------------------------- header
@dataclass
class _Layout:
    """Where the data is: format, delimiter, column names, units, the header's last line."""

    kind: str
    sep: str
    names: list[str]
    units: list[str]
    header_line: int


def _clean(text: str) -> str:
    return text.strip().strip('"').strip()


def _key(name: str) -> str:
    """A column name reduced for matching: lower case, units in brackets dropped, separators as '_'."""
    base = re.sub(r"[\[(].*?[\])]", "", name).strip().lower()
    return re.sub(r"[\s.\-/]+", "_", base).strip("_")


def _unit_of_name(name: str) -> str:
    m = re.search(r"[\[(]\s*([^\])]+?)\s*[\])]", name)
    if m:
        return m.group(1)
    m = re.search(r"_(mps|ms|kmh|kph|mph|kn|kt|kts|knots)$", name.strip().lower())
    return _NAME_SUFFIX_UNITS[m.group(1)] if m else ""


def _sniff_sep(header: str) -> str:
    counts = {s: header.count(s) for s in (",", ";", "\t", "|")}
    sep = max(counts, key=counts.get)
    return sep if counts[sep] else ","


def file_error(path: Path, e: OSError) -> WindError:
    """The one-line error of a wind log that cannot be opened or read."""
    if isinstance(e, FileNotFoundError):
        return WindError(f"wind log {path}: file not found")
    if isinstance(e, IsADirectoryError):
        return WindError(f"wind log {path}: is a directory, expected a file")
    return WindError(f"wind log {path}: cannot read ({e.strerror})")


class _Lines:
    """A text file's lines, streamed, numbered from 1; decoding errors are WindErrors."""

    def __init__(self, path: Path):
        self.path = path
        try:
            self.f = open(path, encoding="utf-8-sig")
        except OSError as e:
            raise file_error(path, e) from None
        self.lineno = 0

        self.pending: list[str] = []

    def chunk(self, n: int) -> list[str]:
        """Up to n lines, fewer when n x the widest would pass CHUNK_CHARS; a line longer than
        MAX_LINE_CHARS is a WindError before more than MAX_LINE_CHARS of it is read."""
        end_by = _DEADLINE.get()
        if end_by is not None and time.monotonic() > end_by:
            raise WindError(f"wind log {self.path}: reading it took longer than its time budget (stopped at line "
                            f"{self.lineno})")
        out, self.pending = self.pending[:n], self.pending[n:]
        width = max(map(len, out), default=0)
        read = self.f.readline
        while len(out) < n and len(out) * width <= CHUNK_CHARS:
            try:
                got = list(map(read, repeat(MAX_LINE_CHARS + 1, min(256, n - len(out)))))
            except UnicodeDecodeError as e:
                raise WindError(f"wind log {self.path}: not a text file ({e.reason} after line "
                                f"{self.lineno + len(out)})") from None
            end = not got[-1]
            got = [x for x in got if x] if end else got
            for k, x in enumerate(got):
                if len(x) > MAX_LINE_CHARS and not x.endswith("\n"):
                    raise WindError(f"{self.path}:{self.lineno + len(out) + k + 1}: line longer than "
                                    f"{MAX_LINE_CHARS} characters; not a wind log's row")
            out += got
            width = max(width, max(map(len, got), default=0))
            if end:
                break
        keep = max(1, CHUNK_CHARS // max(width, 1))
        if len(out) > keep:
            out, self.pending = out[:keep], out[keep:] + self.pending
        return out

    def next(self) -> str | None:
        lines = self.chunk(1)
        if not lines:
            return None
        self.lineno += 1
        return lines[0].rstrip("\r\n")

    def close(self) -> None:
        self.f.close()


def _read_layout(src: _Lines, opts: LogOptions) -> _Layout:
    path = src.path
    line = src.next()
    while line is not None and (not line.strip() or line.lstrip().startswith("#")):
        line = src.next()
    if line is None:
        raise WindError(f"{path}: empty, expected a header (e.g. time_s,speed_mps[,direction_deg]) or a TOA5 file")
    names_at = src.lineno
    if _clean(line.split(",")[0]) == "TOA5":
        names_at = src.lineno + 1
        names_line, units_line, proc_line = src.next(), src.next(), src.next()
        if proc_line is None:
            raise WindError(f"{path}: TOA5 file ends inside its 4-line header (environment, names, units, processing)")
        sep = ","
        names = [_clean(x) for x in names_line.split(sep)]
        units = [_clean(x) for x in units_line.split(sep)]
        if len(units) != len(names):
            raise WindError(f"{path}:3: TOA5 units row has {len(units)} fields, the names row {len(names)}")
        kind = "TOA5"
    else:
        sep = opts.sep or _sniff_sep(line)
        names = [_clean(x) for x in line.split(sep)]
        units = [_unit_of_name(n) for n in names]
        kind = "text"
    seen: dict[str, int] = {}
    for name in names:
        if name in seen:
            raise WindError(f"{path}:{names_at}: column {quote(name)} appears twice in the header")
        seen[name] = 1
    return _Layout(kind, sep, names, units, names_at)


def _choose(layout: _Layout, opts: LogOptions, path: Path) -> dict[str, int]:
    """Column index per role (time, speed, dir | u, v; w), by name or automatically."""
    names = layout.names
    where = f"{path}:{layout.header_line}"
    got = _clip(",".join(names), 160)

    def named(role: str, name: str) -> int:
        if name in names:
            return names.index(name)
        low = [n.lower() for n in names]
        if name.lower() in low:
            return low.index(name.lower())
        raise WindError(f"{where}: {role}={name}: no such column (columns: {got})")

    def auto(pattern, exclude=()) -> list[int]:
        found = [k for k, n in enumerate(names) if k not in exclude and pattern.match(_key(n))]
        if len(found) > 1:
            plain = [k for k in found if not _STAT_SUFFIX.search(_key(names[k]))]
            found = plain or found
        if len(found) > 1:
            avg = [k for k in found if _key(names[k]).endswith("_avg")]
            found = avg if len(avg) == 1 else found
        return found

    def one(role: str, pattern, exclude=()) -> int | None:
        found = auto(pattern, exclude)
        if len(found) > 1:
            raise WindError(f"{where}: more than one {role} column ({', '.join(names[k] for k in found)}); "
                            f"choose one with {role}=NAME in log:PATH?{role}=NAME")
        return found[0] if found else None

    cols: dict[str, int] = {}
    if opts.time and "+" in opts.time and opts.time not in names:
        date, _, clock = opts.time.partition("+")
        cols["date"], cols["time"] = named("time", date.strip()), named("time", clock.strip())
    else:
        cols["time"] = named("time", opts.time) if opts.time else one("time", _TIME_NAMES)
        dates = [k for k, n in enumerate(names) if _key(n) == "date" and k != cols["time"]]
        if opts.time is None and cols["time"] is not None and _key(names[cols["time"]]) == "time" and len(dates) == 1:
            cols["date"] = dates[0]
    if cols["time"] is None:
        raise WindError(f"{where}: header lacks column 'time_s' (or a TIMESTAMP column; name it with "
                        f"time=NAME; got {got!r})")
    taken = {cols["time"], cols.get("date")}
    if opts.u is not None:
        cols["u"], cols["v"] = named("u", opts.u), named("v", opts.v)
    elif opts.speed is not None:
        cols["speed"] = named("speed", opts.speed)
    else:
        speed = one("speed", _SPEED_NAMES, taken)
        u = auto(_U_NAMES, taken)
        v = auto(_V_NAMES, taken)
        if speed is not None and (u or v):
            raise WindError(f"{where}: both a speed column ({names[speed]}) and components "
                            f"({', '.join(names[k] for k in u + v)}); choose with speed=NAME or u=NAME&v=NAME")
        if speed is not None:
            cols["speed"] = speed
        elif len(u) == 1 and len(v) == 1:
            cols["u"], cols["v"] = u[0], v[0]
        elif len(u) > 1 or len(v) > 1:
            raise WindError(f"{where}: more than one component column ({', '.join(names[k] for k in u + v)}); "
                            f"choose with u=NAME&v=NAME")
        else:
            raise WindError(f"{where}: header lacks column 'speed_mps' (or another wind speed column, e.g. "
                            f"WS_80m_Avg, or components Ux, Uy; name it with speed=NAME or u=NAME&v=NAME; "
                            f"got {got!r})")
    taken |= {cols[k] for k in ("speed", "u", "v") if k in cols}
    if "speed" in cols:
        if opts.dir is not None:
            cols["dir"] = named("dir", opts.dir)
        else:
            d = one("dir", _DIR_NAMES, taken)
            if d is not None:
                cols["dir"] = d
    elif opts.dir is not None:
        raise WindError(f"{where}: dir= is for a speed column; components u, v carry the direction")
    taken |= {cols["dir"]} if "dir" in cols else set()
    if opts.w is not None:
        cols["w"] = named("w", opts.w)
    else:
        w = auto(_W_NAMES, taken)
        if len(w) == 1:
            cols["w"] = w[0]
    return cols


# ------------------------------------------------------------------------------- time stamps
_ISO = re.compile(r"^(\d{4})[-/](\d{1,2})[-/](\d{1,2})(?:[T ](\d{1,2}):(\d{2})(?::(\d{2}(?:\.\d*)?))?)?"
                  r"\s*(Z|[+-]\d{2}(?::?\d{2})?)?$")
_DMY = re.compile(r"^(\d{1,2})[/.\-](\d{1,2})[/.\-](\d{4})(?:[T ]+(\d{1,2}):(\d{2})(?::(\d{2}(?:\.\d*)?))?)?"
                  r"\s*(Z|[+-]\d{2}(?::?\d{2})?)?$")


def _zone_offset_s(text: str) -> float:
    if text == "Z":
        return 0.0
    sign = -1.0 if text[0] == "-" else 1.0
    digits = text[1:].replace(":", "")
    return sign * (int(digits[:2]) * 3600 + (int(digits[2:4]) * 60 if len(digits) > 2 else 0))


class _Zone:
    """The `tz=` of naive stamps: UTC (default), a fixed offset, or an IANA name (DST-aware)."""

    def __init__(self, text: str | None):
        self.text = text or "UTC"
        if len(self.text) > MAX_TZ_CHARS:
            raise WindError(f"tz=: {len(self.text)} characters, longer than any time zone name ({MAX_TZ_CHARS})")
        self.fixed: float | None = None
        self.zone = None
        t = self.text.strip()
        if t.upper() in ("UTC", "Z", "GMT"):
            self.fixed = 0.0
        elif re.fullmatch(r"[+-]\d{2}(:?\d{2})?", t):
            self.fixed = _zone_offset_s(t)
        elif re.fullmatch(r"UTC[+-]\d{1,2}", t.upper()):
            self.fixed = float(int(t[3:]) * 3600)
        else:
            from zoneinfo import ZoneInfo, ZoneInfoNotFoundError

            try:
                self.zone = ZoneInfo(t)
            except (ZoneInfoNotFoundError, ValueError, OSError):
                raise WindError(f"tz={t}: unknown time zone; expected UTC, +HH:MM or a name like Europe/Paris") from None

    def offsets(self, local_s: np.ndarray) -> np.ndarray:
        """UTC offset (s) of each naive local time (epoch-like seconds read as if UTC)."""
        if self.fixed is not None:
            return np.full(local_s.shape, self.fixed)
        hours = np.floor(local_s / 3600.0)
        uniq, inv = np.unique(hours, return_inverse=True)
        off = np.array([datetime.fromtimestamp(h * 3600.0, tz=timezone.utc).replace(tzinfo=None)
                        .replace(tzinfo=self.zone).utcoffset().total_seconds() for h in uniq])
        return off[inv]


class _Stamps:
    """Parses a column of time stamps to UTC epoch microseconds; the format is fixed by the first value."""

    def __init__(self, first: str, opts: LogOptions, where: str, column: str):
        self.zone = _Zone(opts.tz)
        self.fmt = opts.time_format
        self.column = column
        self.order = None
        if self.fmt is None:
            if _ISO.match(first):
                self.order = "ymd"
            elif _DMY.match(first):
                self.order = "dmy"
            else:
                raise WindError(f"{where}: {column}: time {quote(first)} is neither seconds nor a time stamp "
                                f"(ISO 8601, dd/mm/yyyy hh:mm:ss); give its format with time_format=%d.%m.%Y %H:%M")

    def parse(self, values: list[str], lines: np.ndarray, path: Path) -> np.ndarray:
        """int64 UTC microseconds per value; the first bad value is a WindError naming its line."""
        if self.fmt is None:
            fast = self._fast(values)
            if fast is not None:
                return fast
        out = np.empty(len(values), dtype=np.int64)
        local = np.zeros(len(values), dtype=bool)
        for k, text in enumerate(values):
            us, naive = self._one(str(text), f"{path}:{lines[k]}")
            out[k] = us
            local[k] = naive
        if local.any():
            secs = out[local] / 1e6
            out[local] -= np.rint(self.zone.offsets(secs) * 1e6).astype(np.int64)
        return out

    def _fast(self, values: list[str]) -> np.ndarray | None:
        """numpy's C parser for zero-padded stamps of one zone style; None: take the slow path."""
        a = np.asarray(values, dtype=str)
        a = np.strings.strip(a)
        zone = np.zeros(a.shape)
        if self.order == "dmy":
            s2, s5 = np.strings.slice(a, 2, 3), np.strings.slice(a, 5, 6)
            if np.any(np.strings.str_len(a) < 10) or not np.all(np.isin(s2, list("/.-")) & np.isin(s5, list("/.-"))):
                return None                  # not zero-padded: the exact path
            a = np.strings.add(np.strings.add(np.strings.add(np.strings.slice(a, 6, 10), "-"),
                                              np.strings.add(np.strings.add(np.strings.slice(a, 3, 5), "-"),
                                                             np.strings.slice(a, 0, 2))),
                               np.strings.slice(a, 10, None))
        if not (np.all(np.strings.str_len(a) >= 10) and np.all(np.strings.isdigit(np.strings.slice(a, 0, 4)))
                and np.all(np.strings.slice(a, 4, 5) == "-") and np.all(np.strings.slice(a, 7, 8) == "-")):
            return None                      # numpy also reads NaT, now, today, 2025, 2024-04: the exact path
        naive = True
        last = np.strings.slice(a, -1, None)
        if np.all(last == "Z"):
            a = np.strings.slice(a, 0, -1)
            naive = False
        else:
            t6 = np.strings.slice(a, -6, None)
            sign = np.strings.slice(t6, 0, 1)
            if np.all(((sign == "+") | (sign == "-")) & (np.strings.slice(t6, 3, 4) == ":")):
                try:
                    hh = np.strings.slice(t6, 1, 3).astype(np.int64)
                    mm = np.strings.slice(t6, 4, 6).astype(np.int64)
                except ValueError:
                    return None
                zone = np.where(sign == "-", -1.0, 1.0) * (hh * 3600 + mm * 60)
                a = np.strings.slice(a, 0, -6)
                naive = False
        clock = np.strings.slice(a, 10, None)
        if any(np.any(np.strings.find(clock, c) >= 0) for c in "+-Z"):
            return None                      # a zone of another style (or a mix): the exact path
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", UserWarning)  # numpy's deprecated zone parsing
                us = np.array(a, dtype="datetime64[us]").astype(np.int64)
        except (ValueError, UserWarning):
            return None                      # the exact path reads it, or names the line
        if naive:
            zone = self.zone.offsets(us / 1e6)
        return us - np.rint(zone * 1e6).astype(np.int64)

    def _one(self, text: str, where: str) -> tuple[int, bool]:
        text = text.strip()
        if self.fmt is not None:
            try:
                d = datetime.strptime(text, self.fmt)
            except ValueError:
                raise WindError(f"{where}: {self.column}: time {quote(text)} does not match time_format={self.fmt}") from None
            naive = d.tzinfo is None
            base = d.replace(tzinfo=timezone.utc) if naive else d
            return int(round(base.timestamp() * 1e6)), naive
        m = (_ISO if self.order == "ymd" else _DMY).match(text)
        if not m:
            form = "yyyy-mm-dd hh:mm:ss" if self.order == "ymd" else "dd/mm/yyyy hh:mm:ss"
            raise WindError(f"{where}: {self.column}: time stamp {quote(text)} is not like the first one ({form})")
        g = m.groups()
        y, mo, d = (int(g[0]), int(g[1]), int(g[2])) if self.order == "ymd" else (int(g[2]), int(g[1]), int(g[0]))
        try:
            day = datetime(y, mo, d, tzinfo=timezone.utc)
        except ValueError as e:
            raise WindError(f"{where}: {self.column}: time stamp {quote(text)}: {e}") from None
        h, mi, s = int(g[3] or 0), int(g[4] or 0), float(g[5] or 0.0)
        if h > 24 or mi > 59 or s >= 61.0:
            raise WindError(f"{where}: {self.column}: time stamp {quote(text)}: clock out of range")
        us = int(round((day.timestamp() + h * 3600 + mi * 60 + s) * 1e6))
        if g[6]:
            return us - int(round(_zone_offset_s(g[6]) * 1e6)), False
        return us, True


def parse_instant(text: str, opts: LogOptions, what: str) -> int:
    """A --from/--to stamp (ISO 8601 or dd/mm/yyyy hh:mm:ss, `tz=` if naive) in UTC microseconds."""
    if (opts.time_format or "").lower() == "unix":
        opts = LogOptions(tz=opts.tz)
    try:
        stamps = _Stamps(text.strip(), opts, what, "time")
        return int(stamps.parse([text], np.array([0]), Path(what))[0])
    except WindError:
        form = f"time_format={opts.time_format}" if opts.time_format else "2024-03-14T10:00:00 or 14/03/2024 10:00:00"
        raise WindError(f"{what}: neither seconds nor a time stamp ({form})") from None


# ------------------------------------------------------------------------------- numbers
def _numbers(lines: list[str], k: list[int], layout: _Layout, lines_no: np.ndarray, path: Path,
             labels: list[str]) -> np.ndarray:
    """(n, len(k)) floats of columns k; missing tokens -> NaN; the first bad cell is a WindError."""
    try:
        a = np.loadtxt(lines, delimiter=layout.sep, quotechar='"', usecols=k, ndmin=2, dtype=np.float64,
                       comments=None)
        if a.shape == (len(lines), len(k)):
            return a
    except ValueError:
        pass
    out = np.empty((len(lines), len(k)))
    for i, line in enumerate(lines):
        fields = line.split(layout.sep)
        for j, c in enumerate(k):
            text = _clean(fields[c])
            if text.lower() in MISSING_TOKENS:
                out[i, j] = np.nan
                continue
            try:
                out[i, j] = float(text)
            except ValueError:
                raise WindError(f"{path}:{lines_no[i]}: {labels[j]} must be a number, got {quote(text)}") from None
    return out


# ------------------------------------------------------------------------------- reading
@dataclass
class _Window:
    """--from/--to: seconds on the log's axis (float) or absolute UTC microseconds (int)."""

    lo: float | int | None = None
    hi: float | int | None = None

    @classmethod
    def parse(cls, opts: LogOptions, absolute: bool) -> "_Window":
        w = cls()
        for name, text in (("from", opts.t_from), ("to", opts.t_to)):
            if text is None:
                continue
            value: float | int
            if _is_number(text):
                value = float(text)
                if abs(value) > MAX_WINDOW_S:
                    raise WindError(f"--{name} {text}: seconds must be within ±{MAX_WINDOW_S:g}")
            elif not absolute:
                raise WindError(f"--{name} {text}: this log's time is in seconds; give --{name} in seconds")
            else:
                value = parse_instant(text, opts, f"--{name} {text}")
            setattr(w, "lo" if name == "from" else "hi", value)
        return w


def read_field_log(path, opts: LogOptions | None = None, *, chunk_rows: int = CHUNK_ROWS):
    """(t, vx, vy, vz or None, epoch_s or None, report) of a TOA5 or delimited text log (module doc)."""
    path = Path(path)
    opts = opts or LogOptions()
    src = _Lines(path)
    try:
        return _read(src, opts, chunk_rows)
    finally:
        src.close()


class _LineMap:
    """The file line of every kept data row, stored per chunk (an array only where lines were skipped)."""

    def __init__(self):
        self.starts: list[int] = []
        self.chunks: list[int | np.ndarray] = []
        self.n = 0

    def add(self, nos: np.ndarray) -> None:
        if not nos.size:
            return
        contiguous = int(nos[-1] - nos[0]) == nos.size - 1
        self.starts.append(self.n)
        self.chunks.append(int(nos[0]) if contiguous else nos.astype(np.int32))
        self.n += int(nos.size)

    def __call__(self, i: int) -> int:
        k = bisect.bisect_right(self.starts, int(i)) - 1
        c = self.chunks[k]
        return c + int(i) - self.starts[k] if isinstance(c, int) else int(c[int(i) - self.starts[k]])


def _read(src: _Lines, opts: LogOptions, chunk_rows: int):
    path = src.path
    layout = _read_layout(src, opts)
    cols = _choose(layout, opts, path)
    names, ncol = layout.names, len(layout.names)
    roles = [r for r in ("speed", "dir", "u", "v", "w") if r in cols]
    vk = [cols[r] for r in roles]
    labels = [f"{names[c]} (column {c + 1})" for c in vk]
    tcol = cols["time"]
    tlabel = f"{names[tcol]} (column {tcol + 1})"
    dcol = cols.get("date")
    if dcol is not None:
        tlabel = f"{names[dcol]} + {tlabel} (columns {dcol + 1}, {tcol + 1})"
    unit = opts.units or _speed_unit(layout, cols, path)
    scale = SPEED_UNITS[unit]
    sentinels = np.array(opts.missing, dtype=np.float64)
    stamps: _Stamps | None = None
    numeric_time: bool | None = None
    unix = (opts.time_format or "").lower() == "unix"
    window: _Window | None = None
    parts: dict[str, list[np.ndarray]] = {"t": [], "vx": [], "vy": [], "vz": []}
    line_of = _LineMap()
    missing_by = np.zeros(len(roles), dtype=np.int64)
    last_t = first_t = None
    dropped = 0
    origin = None
    done = False
    while not done:
        raw = src.chunk(chunk_rows)
        if not raw:
            break
        if opts.decimal == ",":
            raw = [x.replace(",", ".") for x in raw]
        start = src.lineno + 1
        src.lineno += len(raw)
        a = np.array(raw, dtype=str)
        body = np.strings.strip(a)
        keep = np.strings.str_len(body) > 0
        if layout.kind == "text":
            keep &= ~np.strings.startswith(body, "#")
        nos = start + np.flatnonzero(keep)
        if not keep.all():
            a = a[keep]
            lines = [raw[i] for i in np.flatnonzero(keep)]
        else:
            lines = raw
        del body, keep
        if not lines:
            continue
        counts = np.strings.count(a, layout.sep)
        bad = np.flatnonzero(counts != ncol - 1)
        if bad.size:
            i = int(bad[0])
            raise WindError(f"{path}:{nos[i]}: expected {ncol} columns, got {counts[i] + 1}")
        if a.dtype.itemsize // 4 > MAX_CELL_CHARS:
            _check_cells(a, layout.sep, [c for c in (tcol, dcol, *vk) if c is not None], nos, path, names)
        times = _field(a, layout.sep, tcol)
        if dcol is not None:
            times = np.strings.add(np.strings.add(_field(a, layout.sep, dcol), " "), times)
        del a
        if numeric_time is None:
            numeric_time = _is_number(str(times[0])) and not unix
            if not (numeric_time or unix):
                stamps = _Stamps(str(times[0]), opts, f"{path}:{nos[0]}", tlabel)
            window = _Window.parse(opts, absolute=not numeric_time)
        if numeric_time or unix:
            t = _numbers(lines, [tcol], layout, nos, path, [tlabel])[:, 0]
            badt = np.flatnonzero(~np.isfinite(t))
            if badt.size:
                i = int(badt[0])
                raise WindError(f"{path}:{nos[i]}: {tlabel} must be a finite number, got {quote(times[i])}")
            if unix:
                out = np.flatnonzero((t < UNIX_RANGE_S[0]) | (t > UNIX_RANGE_S[1]))
                if out.size:
                    i = int(out[0])
                    raise WindError(f"{path}:{nos[i]}: {tlabel}: unix time {t[i]:g} s is outside the years 1..9999")
                t = np.rint(t * 1e6).astype(np.int64)
        else:
            t = stamps.parse(times, nos, path)
            out = np.flatnonzero((t < UNIX_RANGE_S[0] * 1e6) | (t > UNIX_RANGE_S[1] * 1e6))
            if out.size:
                i = int(out[0])
                raise WindError(f"{path}:{nos[i]}: {tlabel}: time stamp {quote(times[i])} is outside the years 1..9999")
        if origin is None:
            if not numeric_time:
                for side in ("lo", "hi"):
                    val = getattr(window, side)
                    if isinstance(val, float):
                        setattr(window, side, int(t[0]) + int(round(val * 1e6)))
            origin = window.lo if window.lo is not None else (0.0 if numeric_time else int(t[0]))
        first_t = t[0] if first_t is None else first_t
        if opts.duplicates == "drop":
            before = np.maximum.accumulate(np.concatenate([[t[0] - 1 if last_t is None else last_t], t]))[:-1]
            later = t > before
            if not later.all():
                dropped += int((~later).sum())
                t, nos = t[later], nos[later]
                lines = [ln for ln, k in zip(lines, later) if k]
                if not t.size:
                    continue
        _check_order(path, t, last_t, nos, numeric_time, tlabel, strict=opts.duplicates != "mean")
        last_t = t[-1]
        if window.lo is not None and t[-1] < window.lo:
            continue
        keep = np.ones(t.shape, dtype=bool)
        if window.lo is not None:
            keep &= t >= window.lo
        if window.hi is not None:
            over = t > window.hi
            keep &= ~over
            done = bool(over.any())
        if not keep.all():
            t, lines, nos = t[keep], [ln for ln, k in zip(lines, keep) if k], nos[keep]
        if not t.size:
            continue
        values = _numbers(lines, vk, layout, nos, path, labels)
        _check_values(path, values, sentinels, nos, roles, labels, scale)
        missing_by += np.isnan(values).sum(axis=0)
        parts["t"].append((t - origin) if numeric_time else (t - origin) / 1e6)
        vx, vy = _horizontal(values, roles, scale, opts)
        parts["vx"].append(vx)
        parts["vy"].append(vy)
        if "w" in roles:
            parts["vz"].append(values[:, roles.index("w")] * scale)
        line_of.add(nos)
    if numeric_time is None:
        raise WindError(f"{path}: no data rows after the header")
    if not parts["t"]:
        unit_t = 1.0 if numeric_time else 1e-6
        covers = f"the log covers {_show_t(first_t, unit_t)} .. {_show_t(last_t, unit_t)}"
        if window.lo is not None and last_t is not None and last_t < window.lo:
            raise WindError(f"{path}: --from {opts.t_from} is after the log's end ({covers})")
        given = " ".join(f"--{k} {v}" for k, v in (("from", opts.t_from), ("to", opts.t_to)) if v is not None)
        raise WindError(f"{path}: no rows in the window {given} ({covers})")
    table = {k: _join(parts[k]) if parts[k] else None for k in ("t", "vx", "vy", "vz")}
    if opts.duplicates == "mean":
        table, line_of, merged = _merge_equal_stamps(table, line_of)
        dropped += merged
    epoch = None if numeric_time else origin / 1e6
    report = LogReport(path=str(path), policy=opts.gaps, epoch_s=epoch, units=unit,
                       columns={r: names[cols[r]] for r in ["date", "time"] + roles if r in cols},
                       missing_by_column={names[c]: int(m) for c, m in zip(vk, missing_by) if m},
                       tz=None if numeric_time else (opts.tz or "UTC") if not unix else "UTC (unix time)",
                       decimal=opts.decimal, duplicates=opts.duplicates, dropped=dropped)
    return _finish(path, table, line_of, opts, report)


def _merge_equal_stamps(table: dict, line_of):
    """duplicates=mean: rows of one stamp become one, the mean of their values (a missing value
    stays missing); the line of the first of them is kept. (table, line_of, rows merged away)."""
    t = table["t"]
    first = np.flatnonzero(np.concatenate([[True], np.diff(t) > 0]))
    if first.size == t.size:
        return table, line_of, 0
    counts = np.diff(np.append(first, t.size))
    out = {"t": t[first]}
    for k in ("vx", "vy", "vz"):
        c = table[k]
        out[k] = None if c is None else np.add.reduceat(c, first) / counts
    return out, (lambda i: line_of(int(first[int(i)]))), int(t.size - first.size)


def _field(a: np.ndarray, sep: str, k: int) -> np.ndarray:
    """Field k of every line (quotes and blanks stripped), vectorised."""
    lo = np.zeros(a.shape, dtype=np.int64)
    for _ in range(k):
        lo = np.strings.find(a, sep, lo) + 1
    hi = np.strings.find(a, sep, lo)
    hi = np.where(hi < 0, np.strings.str_len(a), hi)
    return np.strings.strip(np.strings.slice(a, lo, hi), '" \t\r\n')


def _join(chunks: list[np.ndarray]) -> np.ndarray:
    """One array of the chunks, which are released (one column at a time bounds the peak)."""
    out = np.concatenate(chunks)
    chunks.clear()
    return out


def _check_order(path: Path, t: np.ndarray, last_t, nos: np.ndarray, numeric_time: bool, label: str,
                 strict: bool = True) -> None:
    """Time increasing (strictly, or not decreasing for duplicates=mean), else a WindError at the line."""
    prev = np.concatenate([[last_t], t[:-1]]) if last_t is not None else t[:-1]
    cur = t if last_t is not None else t[1:]
    back = np.flatnonzero(cur <= prev if strict else cur < prev)
    if back.size:
        k = int(back[0])
        i = k if last_t is not None else k + 1
        unit = 1.0 if numeric_time else 1e-6
        how = "increase strictly" if strict else "not go back"
        hint = "; repeated or swapped stamps: duplicates=drop or duplicates=mean" if strict else "; duplicates=drop drops it"
        raise WindError(f"{path}:{nos[i]}: time must {how}, got {_show_t(t[i], unit)} "
                        f"after {_show_t(prev[k], unit)} ({label}){hint}")


def _check_cells(a: np.ndarray, sep: str, used: list[int], nos: np.ndarray, path: Path, names) -> None:
    """A cell of a used column longer than MAX_CELL_CHARS is a WindError at its line."""
    for c in used:
        long = np.flatnonzero(np.strings.str_len(_field(a, sep, c)) > MAX_CELL_CHARS)
        if long.size:
            i = int(long[0])
            raise WindError(f"{path}:{nos[i]}: {names[c]} (column {c + 1}): a cell longer than {MAX_CELL_CHARS} "
                            "characters; not a wind log's value")


def _check_values(path: Path, values: np.ndarray, sentinels: np.ndarray, nos: np.ndarray, roles, labels,
                  scale: float = 1.0) -> None:
    """Sentinels -> NaN in place; an infinite value, a speed outside [0, MAX_SPEED_MPS], a component
    beyond ±MAX_SPEED_MPS or a direction outside DIR_RANGE_DEG is a WindError at its line."""
    if sentinels.size:
        values[np.isin(values, sentinels)] = np.nan
    inf = np.argwhere(np.isinf(values))
    if inf.size:
        i, j = inf[0]
        raise WindError(f"{path}:{nos[i]}: {labels[j]} must be finite, got {values[i, j]:g}")
    if "speed" in roles:
        j = roles.index("speed")
        neg = np.flatnonzero(values[:, j] < 0.0)
        if neg.size:
            i = int(neg[0])
            raise WindError(f"{path}:{nos[i]}: {labels[j]} must be >= 0, got {values[i, j]:g}")
    for j, role in enumerate(roles):
        lo, hi = DIR_RANGE_DEG if role == "dir" else (-MAX_SPEED_MPS / scale, MAX_SPEED_MPS / scale)
        out = np.flatnonzero((values[:, j] < lo) | (values[:, j] > hi))
        if out.size:
            i = int(out[0])
            v = values[i, j]
            what = (f"direction {v:g}° is outside {lo:g}..{hi:g}°" if role == "dir" else
                    f"{v * scale:g} m/s is beyond the ±{MAX_SPEED_MPS:g} m/s a wind may have")
            raise WindError(f"{path}:{nos[i]}: {labels[j]}: {what}")


def _show_t(v, unit: float) -> str:
    return _iso(v * unit) if unit != 1.0 else f"{v:g}"


def _is_number(text: str) -> bool:
    try:
        return math.isfinite(float(text))
    except ValueError:
        return False


def _speed_unit(layout: _Layout, cols: dict[str, int], path: Path) -> str:
    """The unit of the speed (or component) columns from the header, m/s when it says none."""
    found = set()
    for role in ("speed", "u", "v", "w"):
        if role in cols:
            text = layout.units[cols[role]].strip()
            if not text:
                continue
            key = text.lower()
            if key not in SPEED_UNITS:
                raise WindError(f"{path}: column {layout.names[cols[role]]}: unknown speed unit {quote(text)} in the "
                                f"header; give it with units=m/s|km/h|mph|kn")
            found.add(_canonical(key))
    if len(found) > 1:
        raise WindError(f"{path}: the wind columns have different units ({', '.join(sorted(found))}); "
                        f"convert the file or choose columns of one unit")
    return found.pop() if found else "m/s"


def _canonical(key: str) -> str:
    f = SPEED_UNITS[key]
    return {1.0: "m/s", 1.0 / 3.6: "km/h", 0.44704: "mph"}.get(f, "kn")


def _finish(path, table: dict, line_of, opts: LogOptions, report: LogReport):
    """Missing values and spans: report them, apply the policy; (t, vx, vy, vz, epoch_s, report).

    `table` {t, vx, vy, vz} is emptied as it goes, so a filtered column replaces its original."""
    ts = table["t"]
    bad = np.isnan(table["vx"]) | np.isnan(table["vy"])
    if table["vz"] is not None:
        bad |= np.isnan(table["vz"])
    report.rows = int(ts.size)
    report.missing_values = int(bad.sum())
    d = np.diff(ts)
    median = float(np.median(d)) if ts.size > 1 else math.nan
    report.median_dt_s = median
    report.max_gap_s = gap_limit(median, opts.max_gap)
    if report.missing_values == ts.size:
        raise WindError(f"{path}: no row with every wind value present ({report.missing_values} rows missing)")
    report.spans = _spans(ts, bad, line_of, d, median)
    del d
    if opts.gaps == "stop" and report.spans:
        s = report.spans[0]
        raise WindError(f"{path}:{s.line}: missing wind ({s.rows} rows, {s.length_s:.4g} s; "
                        f"{len(report.spans)} missing spans in all) and gaps=stop; choose gaps=interpolate or hold")
    if opts.gaps == "interpolate" and report.gaps:
        gaps = report.gaps
        s, lg = gaps[0], max(gaps, key=lambda g: g.length_s)
        raise WindError(f"{path}:{s.line}: gap of {s.length_s:.4g} s in the wind ({report.where(s)}) is longer than "
                        f"max_gap={report.max_gap_s:.4g} s ({len(gaps)} such gaps, longest {lg.length_s:.4g} s at "
                        f"line {lg.line}); nothing is interpolated across it: choose gaps=hold, a larger max_gap=, "
                        f"or a --from/--to window without it")
    del ts
    if report.missing_values:
        good = ~bad
        for k, c in table.items():
            if c is not None:
                table[k] = None
                table[k] = c[good]
                del c
    del bad
    ts, vx, vy, vz = table.pop("t"), table.pop("vx"), table.pop("vy"), table.pop("vz")
    if opts.gaps == "hold":
        ts, (vx, vy, vz) = _hold(ts, [vx, vy, vz], report.spans, median)
    return ts, vx, vy, vz, report.epoch_s, report


def gap_limit(median_dt_s: float, max_gap_s: float | None = None) -> float:
    """The longest interval between samples that is no gap: `max_gap_s` where given, else
    GAP_FACTOR median intervals (no limit without a median)."""
    if max_gap_s is not None:
        return float(max_gap_s)
    return GAP_FACTOR * median_dt_s if math.isfinite(median_dt_s) else math.inf


def missing_limit(median_dt_s: float) -> float:
    """An interval longer than this has samples missing: MISSING_FACTOR median intervals."""
    return MISSING_FACTOR * median_dt_s if math.isfinite(median_dt_s) else math.inf


def _spans(ts, bad, line_of, d: np.ndarray, median: float) -> list[Span]:
    """Missing stretches: each run of rows with a missing value (from the good row before it to the
    good row after it, or the log's end) and each long interval between two good rows; `d` = diff(ts)."""
    lim = missing_limit(median)
    n = ts.size
    spans = []
    rows = np.flatnonzero(bad)
    if rows.size:
        cut = np.flatnonzero(np.diff(rows) > 1)
        for r0, r1 in zip(np.r_[rows[0], rows[cut + 1]], np.r_[rows[cut], rows[-1]]):
            start = ts[r0 - 1] if r0 > 0 else ts[r0]
            end = ts[r1 + 1] if r1 + 1 < n else ts[r1]
            spans.append(Span(float(start), float(end), line_of(r0), int(r1 - r0 + 1)))
    for i in np.flatnonzero(d > lim):
        if not (bad[i] or bad[i + 1]):
            spans.append(Span(float(ts[i]), float(ts[i + 1]), line_of(i + 1), 0))
    return sorted(spans, key=lambda s: s.start_s)


def _hold(t, columns, spans, median):
    """The last good value held across every inner span, until one median interval before the next."""
    inner = [s for s in spans if s.start_s >= t[0] and s.end_s <= t[-1]]
    if not inner:
        return t, columns
    step = median if math.isfinite(median) else 0.0
    a = np.array([s.start_s for s in inner])
    at = np.array([s.end_s for s in inner]) - step
    ok = at > a
    idx = np.searchsorted(t, a[ok])
    return np.insert(t, idx + 1, at[ok]), [None if c is None else np.insert(c, idx + 1, c[idx]) for c in columns]


def _horizontal(vals, roles, scale, opts: LogOptions):
    """(vx, vy) ENU m/s from speed[, dir] or components u, v; dir_offset turns the wind clockwise."""
    if "speed" in roles:
        speed = vals[:, roles.index("speed")] * scale
        if "dir" in roles:
            d = vals[:, roles.index("dir")] + opts.dir_offset
            if opts.dir_convention == "towards":
                d = d + 180.0
        else:
            d = np.full(speed.shape, 270.0 + opts.dir_offset)
        h = met_dir_to_heading(d)
        return speed * np.cos(h), speed * np.sin(h)
    u = vals[:, roles.index("u")] * scale
    v = vals[:, roles.index("v")] * scale
    if opts.dir_offset:
        a = -math.radians(opts.dir_offset)
        c, s = math.cos(a), math.sin(a)
        return c * u - s * v, s * u + c * v
    return u, v


def epoch_text(epoch_s: float | None) -> str | None:
    """An absolute time as ISO 8601 UTC, or None."""
    return None if epoch_s is None else _iso(epoch_s)


__all__ = ["LogOptions", "LogReport", "Span", "read_field_log", "parse_instant", "LOG_OPTIONS_HELP",
           "CHUNK_ROWS", "epoch_text", "contents_hidden", "quote", "deadline", "memory_bound", "MAX_LINE_CHARS",
           "MAX_CELL_CHARS"]
