"""Arguments and set-up shared by the analysis subcommands (sweep, roadmap, energy, dynamic,
calibrate, fit-paper): the steady-state study's options, the executor with its progress bar and
Ctrl-C, the output folder and the JSON result."""
from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, Callable

from furl_twin.analysis.cases import AnalysisError
from furl_twin.cli.common import finite_float, positive_int, print_json


def add_progress(p: argparse.ArgumentParser) -> None:
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def add_parallel(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=positive_int("--workers"), default=None, metavar="N",
                   help="local worker processes (default: one per core for big transient studies, else in this process; "
                        "1 = in this process)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", default=None,
                   help="run the cases on this Dask distributed scheduler instead")
    add_progress(p)


def add_json(p: argparse.ArgumentParser, what: str = "print one JSON object on stdout") -> None:
    p.add_argument("--json", action="store_true", help=what)


def add_out_json(p: argparse.ArgumentParser) -> None:
    p.add_argument("-o", "--out", metavar="DIR", help="write CSV tables and PNG figures into DIR (created if missing)")
    add_json(p)


def add_param(p: argparse.ArgumentParser) -> None:
    """--param NAME --values LIST: the cases of a study, one per value (default: the design point)."""
    p.add_argument("--param", metavar="NAME", help="parameter to vary: MT L1 L2 L3 L4 L5 dL3 dL4 beta_deg gamma_deg "
                                                   "or any numeric config parameter")
    p.add_argument("--values", metavar="LIST", help="its values: a,b,c or start:stop:step (in the config's units)")


def add_threshold(p: argparse.ArgumentParser) -> None:
    p.add_argument("--threshold-deg", type=finite_float("--threshold-deg", 0.0, 180.0, lo_open=True), default=10.0,
                   metavar="DEG", help="furl above rest that counts as furled (default 10)")


def add_steady(p: argparse.ArgumentParser, method: str = "transient", wind_note: str = "") -> None:
    """--wind MIN:MAX:STEP, --method and --threshold-deg of a steady-state study."""
    p.add_argument("--wind", metavar="MIN:MAX:STEP", help=f"wind speeds in m/s, MAX included (default 4:25:0.25{wind_note})")
    p.add_argument("--method", choices=("transient", "continuation"), default=method,
                   help=f"transient (settle at each speed) or continuation (equilibrium branches); default {method}")
    add_threshold(p)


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


def steady_study(args):
    """(spec, wind grid, cases, output folder or None) of --config, --wind, --param/--values and --out."""
    from furl_twin.analysis import cases as C
    from furl_twin.io.config import load_config

    spec = load_config(args.config)
    values = C.parse_range(args.values, "--values") if args.values is not None else None
    cases = C.make_cases(spec, args.param, values, spec_loader(args.config))
    return spec, C.parse_wind(args.wind), cases, out_dir(args.out)


def run_study(args, label: str, work: int, study: Callable[..., Any]) -> Any:
    """`study(executor=, progress=, stop=)` on the executor --workers/--scheduler ask for (sized by
    `work`, the number of settling runs), under a progress bar and with Ctrl-C stopping it cleanly."""
    from furl_twin.analysis.parallel import make_executor
    from furl_twin.analysis.progress import bar, interruptible

    ex = make_executor(args.workers, args.scheduler, work=work)
    try:
        with interruptible() as stop, bar(label, not args.no_progress) as progress:
            return study(executor=ex, progress=progress, stop=stop)
    finally:
        ex.close()


def print_result(d: dict[str, Any], spec, files: list) -> None:
    """A study's JSON result with the config it ran and the files it wrote."""
    d["config"] = spec.source
    d["files"] = [str(f) for f in files]
    print_json(d)


def print_files(files: list) -> None:
    for f in files:
        print(f"  wrote {f}")
