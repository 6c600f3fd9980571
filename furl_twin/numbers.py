"""Numbers at the edges: as text for reports and tables (`fmt`), and checked on the way in
(`finite_number`: finite and in range, else one line of the caller's error naming the value)."""
from __future__ import annotations

import math
from typing import Any, Callable


def fmt(x, spec: str = ".2f", none: str = "n/a") -> str:
    """`x` formatted with `spec`, or `none` for a missing value."""
    return none if x is None else format(x, spec)


def finite_number(name: str, value: Any, err: type[Exception], *, lo: float | None = None, hi: float | None = None,
                  lo_open: bool = False, hi_open: bool = False, unit: str = "", hint: str = "",
                  shown: Callable[[Any], str] = repr) -> float:
    """`value` (a number or its text) as a finite float in the given range, else `err` in one line
    naming `name`; `shown` quotes the value given, `hint` follows the range."""
    if isinstance(value, bool):
        raise err(f"{name} must be a number, got {shown(value)}")
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        raise err(f"{name} must be a number, got {shown(value)}") from None
    if not math.isfinite(v):
        raise err(f"{name} must be a finite number, got {shown(value)}")
    u = f" {unit}" if unit else ""
    bad = ((lo is not None and (v <= lo if lo_open else v < lo))
           or (hi is not None and (v >= hi if hi_open else v > hi)))
    if bad:
        if lo is not None and hi is not None:
            rng = f"in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}{u}"
        elif lo is not None:
            rng = f"{'>' if lo_open else '>='} {lo:g}{u}"
        else:
            rng = f"{'<' if hi_open else '<='} {hi:g}{u}"
        raise err(f"{name} must be {rng}{hint}, got {v:g}")
    return v
