"""Arguments and helpers shared by the analysis subcommands (sweep, roadmap, dynamic, energy)."""
from __future__ import annotations

import argparse
from pathlib import Path

from furl_twin.analysis.cases import AnalysisError
from furl_twin.cli.common import positive_int


def add_parallel(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=positive_int("--workers"), default=None, metavar="N",
                   help="local worker processes (default: one per core for big transient studies, else in this process; "
                        "1 = in this process)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", default=None,
                   help="run the cases on this Dask distributed scheduler instead")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def add_out_json(p: argparse.ArgumentParser) -> None:
    p.add_argument("-o", "--out", metavar="DIR", help="write CSV tables and PNG figures into DIR (created if missing)")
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
