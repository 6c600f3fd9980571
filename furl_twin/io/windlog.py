"""Wind logs -> `Tabulated` wind sources: CSV, OpenFAST/AeroDyn uniform wind (.wnd/.hh), bags.

CSV
    optional `#` comment lines, then a header naming `time_s`, `speed_mps` and optionally
    `direction_deg` (meteorological, where the wind comes from, clockwise from north; default
    270), in any order; other columns are ignored. Time in s, strictly increasing, used as given.
OpenFAST uniform wind (InflowWind WindType = 2)
    comment lines start with `!`, `#` or `%`; 8 or 9 columns (space, tab or comma separated):
    time, horizontal speed V, direction δ, vertical speed V_z, horizontal shear, vertical power-law
    shear, linear vertical shear, gust speed V_g, [upflow angle α]. At the hub (the reference
    point) the shears vanish and InflowWind gives V_h = cos α (V + V_g) − sin α V_z along
    (cos δ, −sin δ) of its inertial X, Y: δ > 0 turns the wind from +X towards −Y. With X = east,
    Y = north (the twin's ENU) the meteorological direction is DIR = 270° + δ. Pinned against
    OpenFAST's own Wind1VelX/Y output in test/test_wind_logs.py.
Bag (MCAP / rosbag2 .db3 / rosbag2 directory)
    the wind topic (default /wind) read by `furl_twin.io.bag.open_bag(path).read_wind(topic)`;
    time is made relative to the first wind message.

Rows are turned into (vx, vy) and the components are interpolated linearly (a 359° -> 1° turn
stays short). Every problem is one WindError line naming `file:line` and the column.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from furl_twin.errors import FurlTwinError, WindError
from furl_twin.model.frames import met_dir_to_heading
from furl_twin.sim.wind import Tabulated

CSV_COLUMNS = ("time_s", "speed_mps", "direction_deg")
OPENFAST_SUFFIXES = (".wnd", ".hh")
BAG_SUFFIXES = (".mcap", ".db3")
DEFAULT_WIND_TOPIC = "/wind"
DEFAULT_DIRECTION_DEG = 270.0


def _read_lines(path: Path) -> list[str]:
    try:
        return path.read_text(encoding="utf-8-sig").splitlines()
    except FileNotFoundError:
        raise WindError(f"wind log {path}: file not found") from None
    except IsADirectoryError:
        raise WindError(f"wind log {path}: is a directory, expected a file") from None
    except UnicodeDecodeError as e:
        raise WindError(f"wind log {path}: not a text file ({e.reason} at byte {e.start})") from None
    except OSError as e:
        raise WindError(f"wind log {path}: cannot read ({e.strerror})") from None


def _number(text: str, where: str, column: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise WindError(f"{where}: {column} must be a number, got {text.strip()!r}") from None
    if not math.isfinite(v):
        raise WindError(f"{where}: {column} must be finite, got {text.strip()!r}")
    return v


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


def _csv_row(fields: list[str], where: str, ncol: int, cols: tuple, labels: tuple) -> tuple[float, ...]:
    """One data row -> (time, speed, direction), or the WindError naming its first bad column."""
    if len(fields) != ncol:
        raise WindError(f"{where}: expected {ncol} columns, got {len(fields)}")
    it, is_, id_ = cols
    t = _number(fields[it], where, labels[0])
    speed = _number(fields[is_], where, labels[1])
    if speed < 0.0:
        raise WindError(f"{where}: {labels[1]} must be >= 0, got {speed:g}")
    direction = DEFAULT_DIRECTION_DEG if id_ is None else _number(fields[id_], where, labels[2])
    return t, speed, direction


def read_csv_wind(path) -> Tabulated:
    """Wind from a CSV `time_s,speed_mps[,direction_deg]` (see module doc)."""
    path = Path(path)
    header, data, line_of = None, [], []
    for lineno, raw in enumerate(_read_lines(path), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if header is None:
            header = [f.strip() for f in line.split(",")]
            header_line = lineno
            continue
        data.append(line)
        line_of.append(lineno)
    if header is None:
        raise WindError(f"{path}: empty, expected a header time_s,speed_mps[,direction_deg]")
    index = {}
    for k, name in enumerate(header):
        if name in index:
            raise WindError(f"{path}:{header_line}: column {name!r} appears twice in the header")
        index[name] = k
    for name in CSV_COLUMNS[:2]:
        if name not in index:
            raise WindError(f"{path}:{header_line}: header lacks column {name!r} "
                            f"(expected time_s,speed_mps[,direction_deg], got {','.join(header)!r})")
    if not data:
        raise WindError(f"{path}: no data rows after the header")
    cols = (index["time_s"], index["speed_mps"], index.get("direction_deg"))
    labels = tuple(f"{n} (column {c + 1})" if c is not None else n for n, c in zip(CSV_COLUMNS, cols))
    ncol = len(header)
    try:  # fast path: numpy's C parser; any doubt falls back to the row-by-row check
        table = np.loadtxt(data, delimiter=",", comments=None, ndmin=2, dtype=np.float64)
        ok = table.shape == (len(data), ncol)
    except ValueError:
        ok = False
    if ok:
        t, speed = table[:, cols[0]], table[:, cols[1]]
        direction = table[:, cols[2]] if cols[2] is not None else np.full(t.shape, DEFAULT_DIRECTION_DEG)
        bad = ~(np.isfinite(t) & np.isfinite(speed) & np.isfinite(direction) & (speed >= 0.0))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            _csv_row(data[i].split(","), f"{path}:{line_of[i]}", ncol, cols, labels)
    else:
        rows = [_csv_row(line.split(","), f"{path}:{n}", ncol, cols, labels) for line, n in zip(data, line_of)]
        t, speed, direction = (np.array(c, dtype=np.float64) for c in zip(*rows))
    tt, vx, vy = _to_table(path, line_of, t, speed, direction)
    return Tabulated(tt, vx, vy, label=path.name)


def read_openfast_wind(path) -> Tabulated:
    """Wind from an OpenFAST/AeroDyn uniform (hub-height) wind file `.wnd`/`.hh` (see module doc)."""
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
    a = np.asarray(data)
    upflow = np.deg2rad(a[:, 8])
    horizontal = np.cos(upflow) * (a[:, 1] + a[:, 7]) - np.sin(upflow) * a[:, 3]
    t, vx, vy = _to_table(path, line_of, a[:, 0], horizontal, DEFAULT_DIRECTION_DEG + a[:, 2])
    return Tabulated(t, vx, vy, label=path.name)


def is_bag_path(path) -> bool:
    """True for an .mcap/.db3 file or a rosbag2 directory (one holding metadata.yaml)."""
    path = Path(path)
    return path.suffix.lower() in BAG_SUFFIXES or (path.is_dir() and (path / "metadata.yaml").is_file())


def read_bag_wind(path, topic: str = DEFAULT_WIND_TOPIC) -> Tabulated:
    """Wind from a bag's wind topic (Vector3Stamped or TwistStamped, ENU m/s, header stamps).

    Time is made relative to the first wind message, so a recorded run replays from t = 0;
    messages are put in stamp order and, of messages with the same stamp, the last one is kept.
    """
    path = Path(path)
    if not path.exists():
        raise WindError(f"wind log {path}: file not found")
    from furl_twin.io.bag import open_bag

    try:
        with open_bag(path) as bag:
            t, vx, vy = bag.read_wind(topic)
    except FurlTwinError as e:
        raise WindError(str(e)) from None
    t = np.asarray(t, dtype=np.float64)
    if t.size == 0:
        raise WindError(f"wind log {path}: topic {topic} has no messages")
    order = np.argsort(t, kind="stable")
    t, vx, vy = t[order], np.asarray(vx, dtype=np.float64)[order], np.asarray(vy, dtype=np.float64)[order]
    keep = np.append(np.diff(t) > 0.0, True)
    return Tabulated(t[keep] - t[0], vx[keep], vy[keep], label=f"{path.name}#{topic}")


def load_wind_log(path, topic: str | None = None) -> Tabulated:
    """Read any supported wind log, chosen by its name: .csv, .wnd/.hh, .mcap/.db3 or a rosbag2 dir."""
    path = Path(path)
    suffix = path.suffix.lower()
    if is_bag_path(path):
        return read_bag_wind(path, topic or DEFAULT_WIND_TOPIC)
    if topic is not None:
        raise WindError(f"wind log {path}: a '#topic' suffix is only for bags (.mcap, .db3, rosbag2 directory)")
    if not path.exists():
        raise WindError(f"wind log {path}: file not found")
    if suffix == ".csv":
        return read_csv_wind(path)
    if suffix in OPENFAST_SUFFIXES:
        return read_openfast_wind(path)
    if path.is_dir():
        raise WindError(f"wind log {path}: directory without metadata.yaml, not a rosbag2 bag")
    raise WindError(f"wind log {path}: unknown kind {suffix or '(no extension)'!r}; expected .csv, "
                    f".wnd/.hh (OpenFAST), .mcap/.db3 or a rosbag2 directory")
