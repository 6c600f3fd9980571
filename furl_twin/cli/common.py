"""Argument helpers shared by the subcommands."""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from furl_twin.errors import FurlTwinError


class ArgError(FurlTwinError):
    """A command-line argument is unusable."""


def finite_float(name: str, lo: float | None = None, hi: float | None = None, lo_open: bool = False):
    def conv(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{name} must be finite, got {text!r}")
        if lo is not None and (v < lo or (lo_open and v == lo)):
            raise argparse.ArgumentTypeError(f"{name} must be {'>' if lo_open else '>='} {lo:g}, got {text!r}")
        if hi is not None and v > hi:
            raise argparse.ArgumentTypeError(f"{name} must be <= {hi:g}, got {text!r}")
        return v
    return conv


def positive_int(name: str):
    def conv(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a whole number, got {text!r}") from None
        if v < 1:
            raise argparse.ArgumentTypeError(f"{name} must be >= 1, got {text!r}")
        return v
    return conv


def positive_float(name: str):
    """A finite number > 0."""
    return finite_float(name, 0.0, lo_open=True)


def add_config(p: argparse.ArgumentParser, required: bool = False) -> None:
    p.add_argument("--config", metavar="PATH", required=required,
                   help="turbine config YAML (default: the paper turbine, config/paper.yaml)")


def add_wind(p: argparse.ArgumentParser, default: str | None = "sine:12,3,50") -> None:
    from furl_twin.io.wind_spec import WIND_SPEC_HELP

    p.add_argument("--wind", metavar="SPEC", default=default,
                   help=WIND_SPEC_HELP + (f" (default {default})" if default else ""))


def add_window(p: argparse.ArgumentParser) -> None:
    """--from/--to: the window of a `log:` wind (its `from=`/`to=`)."""
    p.add_argument("--from", dest="t_from", metavar="WHEN",
                   help="start a log: wind here: seconds on the log's time axis or a time stamp "
                        "(2024-03-14T10:00:00, 14/03/2024 10:00:00; the log's tz=); becomes t = 0")
    p.add_argument("--to", dest="t_to", metavar="WHEN", help="end a log: wind here (seconds or a time stamp)")


def print_json(obj) -> None:
    print(json.dumps(obj, indent=None, allow_nan=False, default=_default))


def _default(o):
    """numpy scalars and arrays, and paths, as JSON."""
    import numpy as np

    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def fmt(x, spec: str = ".2f", none: str = "—") -> str:
    """A number for a text table, or `none` for a missing one."""
    return none if x is None else format(x, spec)
