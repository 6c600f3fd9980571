"""Argument helpers shared by the subcommands."""
from __future__ import annotations

import argparse
import contextlib
import errno
import json
import math
import os
from collections.abc import Iterator
from pathlib import Path

from furl_twin.errors import FurlTwinError, OutputError
from furl_twin.numbers import finite_number


class ArgError(FurlTwinError):
    """A command-line argument is unusable."""


def finite_float(name: str, lo: float | None = None, hi: float | None = None, lo_open: bool = False):
    """An argparse type: a finite number in [lo, hi] (lo excluded with `lo_open`)."""
    return lambda text: finite_number(name, text, argparse.ArgumentTypeError, lo=lo, hi=hi, lo_open=lo_open)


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


def check_output(path, option: str, force: bool = False, directory: bool = False, names: tuple = ("*",)) -> Path:
    """An output the command may write: never through a symbolic link; an existing file only with
    --force. For a `directory`, the files in it that match `names` (globs: what the command writes
    there) are the existing outputs; other files are left alone."""
    p = Path(path).expanduser()
    if p.is_symlink():
        raise ArgError(f"{option} {path}: is a symbolic link; refusing to write through it")
    if directory:
        if p.exists() and not p.is_dir():
            raise ArgError(f"{option} {path}: exists and is not a directory")
        mine = sorted({f.name for n in names for f in p.glob(n)}) if p.is_dir() else []
        links = [n for n in mine if (p / n).is_symlink()]
        if links:
            raise ArgError(f"{option} {path}: {links[0]} is a symbolic link; refusing to write through it")
        if mine and not force:
            raise ArgError(f"{option} {path}: holds {mine[0]} of an earlier run; refusing to overwrite it (use --force)")
    elif p.is_dir():
        raise ArgError(f"{option} {path}: is a directory")
    elif p.exists() and not force:
        raise ArgError(f"{option} {path}: exists; refusing to overwrite it (use --force)")
    return p


def overwrites(output, given_input, names: tuple = ("*",)) -> bool:
    """True when writing `output` (a file, or a folder of files matching `names`) would change
    `given_input`: the same file, an output inside the input's folder, or the input among the
    output folder's files (symbolic links resolved)."""
    import fnmatch

    o, i = Path(output).expanduser().resolve(), Path(given_input).expanduser().resolve()
    if o == i or i in o.parents:
        return True
    if o in i.parents:
        first = i.relative_to(o).parts[0]
        return any(fnmatch.fnmatch(first, n) for n in names)
    return False


def check_outputs(args, outputs: dict, inputs: tuple = ()) -> None:
    """`check_output` for every output option of a command that is given (OUTPUTS: dest -> kind,
    kind 'file', 'rrd' for a Rerun target that is a file only when it ends in .rrd, or
    'dir:GLOB,GLOB' for a folder the command writes those files into); none may overwrite one of
    the command's INPUTS (dests), even with --force."""
    for dest, kind in outputs.items():
        value = getattr(args, dest, None)
        if not value or (kind == "rrd" and not str(value).endswith(".rrd")):
            continue
        names = tuple(kind[4:].split(",")) if kind.startswith("dir:") else ("*",)
        option = "--" + dest.replace("_", "-")
        for src in inputs:
            given = getattr(args, src, None)
            if given and overwrites(value, given, names):
                raise ArgError(f"{option} {value}: would overwrite the input {given}; write elsewhere")
        check_output(value, option, getattr(args, "force", False), directory=kind.startswith("dir"), names=names)


# errno values that mean "this output cannot be written", whatever file the failing call names
WRITE_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS})


def _under(name, root: Path) -> bool:
    try:
        p = Path(os.fsdecode(name)).expanduser().resolve()
    except (OSError, RuntimeError, TypeError, ValueError):
        return False
    return p == root or root in p.parents


def write_failure(outputs: dict[str, str], exc: OSError) -> OutputError | None:
    """The one-line error for an OSError raised while writing `outputs` (option -> path), or None if
    it is not about them. The option is the one whose path (a file, or a folder and what is in it)
    the error names; an error naming no file (a write() on a full disk) is the given outputs'."""
    given = {opt: Path(path).expanduser().resolve() for opt, path in outputs.items() if path}
    if not given:
        return None
    names = [n for n in (exc.filename, exc.filename2) if n is not None]
    hit = next((opt for opt, root in given.items() for n in names if _under(n, root)), None)
    if hit is None and (names or exc.errno not in WRITE_ERRNOS):
        return None
    reason = exc.strerror or str(exc)
    if hit is None:
        which = " or ".join(f"{opt} {outputs[opt]}" for opt in given)
        return OutputError(f"{which}: cannot write ({reason})")
    root, shown = given[hit], outputs[hit]
    inner = Path(os.fsdecode(names[0])).expanduser().resolve() if names else root
    part = f" {inner.relative_to(root)}" if inner != root and root in inner.parents else ""
    return OutputError(f"{hit} {shown}: cannot write{part} ({reason})")


@contextlib.contextmanager
def writing(outputs: dict[str, str]) -> Iterator[None]:
    """Run a block that writes these outputs (option -> path): an OSError about them (a full or
    read-only disk, a file-size limit, no permission) becomes one OutputError line naming the
    option, the file and the reason. Files closed before the failure stay as written."""
    try:
        yield
    except OSError as exc:
        err = write_failure(outputs, exc)
        if err is None:
            raise
        raise err from None


def given_outputs(args, outputs: dict) -> dict[str, str]:
    """The output options of a command's OUTPUTS that were given, as option -> path (an 'rrd'
    target only when it is a file)."""
    out = {}
    for dest, kind in outputs.items():
        value = getattr(args, dest, None)
        if value and not (kind == "rrd" and not str(value).endswith(".rrd")):
            out["--" + dest.replace("_", "-")] = str(value)
    return out


def bind_address(text: str) -> str:
    """An IP address for --bind, or ArgError."""
    import ipaddress

    try:
        return str(ipaddress.ip_address(text))
    except ValueError:
        raise ArgError(f"--bind {text!r}: expected an IP address such as 127.0.0.1, 0.0.0.0 or ::") from None


def add_rerun_serve(p: argparse.ArgumentParser) -> None:
    """--bind and --grpc-port of `--rerun serve` (the Rerun gRPC server; loopback by default)."""
    p.add_argument("--bind", default="127.0.0.1", metavar="ADDR",
                   help="address --rerun serve listens on (default 127.0.0.1, this machine only; 0.0.0.0 or :: for "
                        "every interface)")
    p.add_argument("--grpc-port", type=int, default=9876, metavar="PORT", help="gRPC port of --rerun serve (default 9876)")


def rerun_serve_options(args) -> dict:
    """RerunStream's `bind`/`port` from --bind/--grpc-port (checked: an IP address, a port number)."""
    if not 0 < args.grpc_port < 65536:
        raise ArgError(f"--grpc-port {args.grpc_port}: must be in [1, 65535]")
    return {"bind": bind_address(args.bind), "port": args.grpc_port}


START_TIME_HELP = ("stamp of the bag's first sample: an ISO 8601 time (2024-03-14T10:00:00Z; without a zone: "
                   "UTC) or 'now' (default: 0, i.e. 1970-01-01T00:00:00Z, the sim time an `up --fast` run "
                   "stamps; viewers then show a 1970 timeline)")


def start_time_ns(text: str) -> int:
    """argparse type of --start-time: 'now' or an ISO 8601 time, as ns since the Unix epoch."""
    import time
    from datetime import datetime, timezone

    if text.strip().lower() == "now":
        return time.time_ns()
    try:
        t = datetime.fromisoformat(text.strip().replace("Z", "+00:00").replace("z", "+00:00"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--start-time must be an ISO 8601 time (e.g. 2024-03-14T10:00:00Z) "
                                         f"or 'now', got {text!r}") from None
    if t.tzinfo is None:
        t = t.replace(tzinfo=timezone.utc)
    ns = int(round(t.timestamp() * 1e6)) * 1000
    if ns < 0:
        raise argparse.ArgumentTypeError(f"--start-time must not be before 1970-01-01, got {text!r}")
    return ns


def add_start_time(p: argparse.ArgumentParser) -> None:
    p.add_argument("--start-time", type=start_time_ns, default=0, metavar="TIME", help=START_TIME_HELP)


def replace_existing(path) -> None:
    """Remove an existing output file before writing it anew (the command was given --force)."""
    p = Path(path)
    if p.is_file() and not p.is_symlink():
        p.unlink()


def add_config(p: argparse.ArgumentParser, required: bool = False) -> None:
    p.add_argument("--config", metavar="PATH", required=required,
                   help="turbine config YAML (required)" if required else
                   "turbine config YAML (default: the paper turbine, config/paper.yaml)")


def add_wind(p: argparse.ArgumentParser, default: str | None = "sine:12,3,50", lead: str = "") -> None:
    """--wind SPEC with the grammar of every wind kind (from the one table in wind/spec.py); `lead`
    says what the command does with it."""
    from furl_twin.wind.spec import WIND_SPEC_HELP

    p.add_argument("--wind", metavar="SPEC", default=default,
                   help=(f"{lead}; " if lead else "") + WIND_SPEC_HELP + (f" (default {default})" if default else ""))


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


def peak_rss_mb() -> float:
    """This process's peak resident memory (MB): /proc's VmHWM where there is one, because
    getrusage's ru_maxrss keeps the peak of the process that forked it across exec (Linux)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def add_set(p: argparse.ArgumentParser) -> None:
    """--set NAME=VALUE (repeatable): a config value for this run, as `dynamic --set`."""
    p.add_argument("--set", action="append", metavar="NAME=VALUE", default=[],
                   help="change a config value for this run (repeatable), e.g. --set MT=8 --set wake_model=none")


def config_changes(items, option: str = "--set") -> dict:
    """{name: value} of NAME=VALUE items, each value read as its schema field's kind; one ArgError
    line for an unknown name or a value of the wrong kind (the range is the config loader's)."""
    from furl_twin import schema
    from furl_twin.errors import ConfigError

    out = {}
    for item in items:
        name, sep, text = item.partition("=")
        name, text = name.strip(), text.strip()
        if not sep or not name:
            raise ArgError(f"{option} {item!r}: expected NAME=VALUE, e.g. MT=8")
        try:
            f = schema.field(name)
        except ConfigError:
            raise ArgError(f"{option} {name[:60]}: no such config field (furl-twin config-docs lists them)") from None
        try:
            if f.kind == "int":
                out[name] = int(text)
            elif f.kind == "float":
                out[name] = float(text)
            elif f.kind == "bool":
                if text.lower() not in ("true", "false", "1", "0", "yes", "no"):
                    raise ValueError
                out[name] = text.lower() in ("true", "1", "yes")
            else:
                out[name] = text
        except ValueError:
            raise ArgError(f"{option} {name}: {text!r} is not a {f.kind} value") from None
    return out


#: --initial keys -> the config fields they set
INITIAL_KEYS = {"yaw_deg": "yaw0_deg", "furl_deg": "furl0_deg", "rotor_rpm": "rpm0"}
INITIAL_HELP = ("initial state: yaw_deg=DEG,furl_deg=DEG[,rotor_rpm=RPM] (any of them; a yaw not given is "
                "aligned with the first wind sample), 'aligned' (default: the yaw faces the first wind sample, "
                "furl and rotor speed from the config's furl0_deg and rpm0) or 'config' (the config's yaw0_deg too)")


def add_initial(p: argparse.ArgumentParser, help_text: str = INITIAL_HELP) -> None:
    p.add_argument("--initial", metavar="STATE", default="aligned", help=help_text)


def parse_initial(text: str) -> tuple[dict, bool]:
    """(config overrides, whether the yaw is to be aligned with the first wind sample) of --initial."""
    text = (text or "aligned").strip()
    if text in ("aligned", "config"):
        return {}, text == "aligned"
    out = {}
    for item in text.split(","):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in INITIAL_KEYS:
            raise ArgError(f"--initial {text[:80]!r}: expected 'aligned', 'config' or yaw_deg=…,furl_deg=…[,rotor_rpm=…] "
                           f"(keys {', '.join(INITIAL_KEYS)})")
        out[INITIAL_KEYS[key]] = finite_number(f"--initial {key}", value.strip(), ArgError)
    return out, "yaw0_deg" not in out


def aligned_yaw_deg(wind0) -> float | None:
    """The yaw (deg, the rotor axis's heading CCW from east) facing a wind velocity (ENU m/s), None in calm air."""
    vx, vy = float(wind0[0]), float(wind0[1])
    if math.hypot(vx, vy) < 1e-9:
        return None
    return math.degrees(math.atan2(vy, vx))
