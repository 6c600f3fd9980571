"""Arguments and helpers shared by the analysis subcommands (sweep, roadmap, dynamic, energy)."""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from furl_twin.analysis.cases import AnalysisError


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


def add_parallel(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=positive_int("--workers"), default=None, metavar="N",
                   help="local worker processes (default: one per core for big transient studies, else in this process; "
                        "1 = in this process)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", default=None,
                   help="run the cases on this Dask distributed scheduler instead")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def add_out_json(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", metavar="DIR", help="write CSV tables and PNG figures into DIR (created if missing)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def out_dir(path: str | None) -> Path | None:
    if not path:
        return None
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise AnalysisError(f"--out {path}: exists and is not a directory")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise AnalysisError(f"--out {path}: cannot create ({e.strerror})") from None
    return p


def spec_loader(config: str | None):
    """Build a spec with some values changed (for parameters baked into the model tables)."""
    from furl_twin.io.config import load_config

    return lambda changes: load_config(config, **changes)


def print_json(obj) -> None:
    print(json.dumps(obj, indent=None, allow_nan=False, default=_default))


def _default(o):
    try:
        import numpy as np

        if isinstance(o, np.generic):
            return o.item()
        if isinstance(o, np.ndarray):
            return o.tolist()
    except ImportError:
        pass
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def fmt(x, spec: str = ".2f", none: str = "—") -> str:
    return none if x is None else format(x, spec)
