"""TurbSim full-field files (`.bts`, InflowWind WindType 3) -> `GridField`.

The header is checked strictly before weio reads the data (`weio.turbsim_file.TurbSimFile`): the
format identifier (7: not periodic, 8: periodic), the grid (ny, nz >= 2, tower points >= 0, frames
>= 2), steps dz, dy, dt > 0, the hub speed and height, the description's length, and the size the
header claims against the file's own (a truncated or padded file is refused), all before anything
is allocated; a field whose values take more than MAX_FIELD_BYTES is refused with its size. The
sampling rules (Taylor's frozen turbulence, bilinear in y-z, linear in time, the tower points and
the ground, the ends) are `furl_twin.wind.grid`'s.

`from=`/`to=` (seconds on the field's time axis) shift the field so that `from` becomes t = 0 and
end it at `to`.
"""
from __future__ import annotations

import math
import struct
from pathlib import Path

from furl_twin.errors import WindError
from furl_twin.io.weiofile import weio_call
from furl_twin.wind.grid import GridField

#: Largest field (its velocities as float64) read into memory, bytes.
MAX_FIELD_BYTES = 512 * 2**20
_HEAD = struct.Struct("<h4l6f6fl")  # ID, nz, ny, nTwr, nt; dz, dy, dt, uHub, zHub, zBottom; 6 scalings; nChar


def read_header(path: Path) -> dict:
    """The checked header of a .bts file (module doc); every problem is one WindError naming the file."""
    try:
        size = path.stat().st_size
        with open(path, "rb") as f:
            raw = f.read(_HEAD.size)
    except OSError as e:
        raise WindError(f"wind log {path}: cannot read ({e.strerror})") from None
    if len(raw) < _HEAD.size:
        raise WindError(f"wind log {path}: not a TurbSim .bts file: {size} bytes, shorter than its "
                        f"{_HEAD.size}-byte header")
    ident, nz, ny, ntwr, nt, dz, dy, dt, uhub, zhub, zbot, *scale, nchar = _HEAD.unpack(raw)
    if ident not in (7, 8):
        raise WindError(f"wind log {path}: not a TurbSim .bts file (format identifier {ident}, expected 7 or 8)")
    for name, v, lo in (("NumGrid_Z", nz, 2), ("NumGrid_Y", ny, 2), ("tower points", ntwr, 0), ("time steps", nt, 2),
                        ("description length", nchar, 0)):
        if v < lo:
            raise WindError(f"wind log {path}: header {name} must be >= {lo}, got {v}")
    for name, v in (("dz", dz), ("dy", dy), ("dt", dt), ("hub speed", uhub), ("hub height", zhub),
                    ("grid bottom", zbot)):
        if not math.isfinite(v) or v <= 0.0:
            raise WindError(f"wind log {path}: header {name} must be a finite number > 0, got {v:g}")
    if not all(math.isfinite(v) for v in scale) or any(v == 0.0 for v in scale[::2]):
        raise WindError(f"wind log {path}: header scalings must be finite with nonzero slopes, got {scale}")
    values = 3 * nt * (ny * nz + ntwr)
    claimed = _HEAD.size + nchar + 2 * values
    if claimed != size:
        what = "truncated" if size < claimed else "longer than its header says"
        raise WindError(f"wind log {path}: {what}: the header ({nt} steps of {ny} x {nz} points + {ntwr} tower "
                        f"points) makes {claimed} bytes, the file has {size}")
    if 8 * values > MAX_FIELD_BYTES:
        raise WindError(f"wind log {path}: the field takes {8 * values / 2**20:.0f} MB in memory, more than the "
                        f"{MAX_FIELD_BYTES / 2**20:.0f} MB budget (a shorter or coarser field fits)")
    return {"id": ident, "nz": nz, "ny": ny, "ntwr": ntwr, "nt": nt, "dz": dz, "dy": dy, "dt": dt, "uhub": uhub,
            "zhub": zhub, "zbottom": zbot}


def _seconds(text: str | None, name: str, path: Path) -> float | None:
    if text is None:
        return None
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not math.isfinite(v) or v < 0.0:
        raise WindError(f"wind log {path}: --{name} {text}: a .bts field's time is in seconds >= 0")
    return v


def read_turbsim(path, options=None) -> GridField:
    """A TurbSim `.bts` full field as a `GridField` (module doc); `options`: a LogOptions (from=, to= only)."""
    from weio.turbsim_file import TurbSimFile

    path = Path(path)
    extra = [k for k in (options.given if options else ()) if k not in ("from", "to")]
    if extra:
        raise WindError(f"wind log {path}: option {extra[0]}= is for field logs (CSV, TOA5); a .bts field takes "
                        f"only from= and to=")
    h = read_header(path)
    ts = weio_call(lambda: TurbSimFile(str(path)), f"wind log {path}", WindError)
    vel = ts["u"].transpose(1, 2, 3, 0)  # (3, nt, ny, nz) -> (nt, ny, nz, 3)
    tower = ts["uTwr"].transpose(1, 2, 0) if h["ntwr"] else None
    field = GridField(vel, y0=float(ts["y"][0]), dy=h["dy"], z0=h["zbottom"], dz=h["dz"], dt=h["dt"],
                      u_mean=h["uhub"], z_ref=h["zhub"], periodic=h["id"] == 8, tower=tower, label=path.name)
    t_from = _seconds(options.t_from if options else None, "from", path)
    t_to = _seconds(options.t_to if options else None, "to", path)
    end = field.duration if field.duration is not None else math.inf
    if t_from is not None:
        if t_from >= end:
            raise WindError(f"wind log {path}: --from {t_from:g} s is past the field's end ({end:g} s)")
        field.time_offset_s = t_from
    start = t_from or 0.0
    if t_to is not None:
        if t_to <= start:
            raise WindError(f"wind log {path}: --to {t_to:g} s must be after --from {start:g} s")
        end = min(end, t_to)
    field.duration = None if math.isinf(end) else end - start
    return field
