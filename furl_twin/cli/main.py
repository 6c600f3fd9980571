"""`furl-twin`: one command, subcommands discovered from furl_twin/cli/cmd_*.py.

Each cmd_<name>.py module defines NAME, HELP, add_arguments(parser) and run(args) -> int, and
OUTPUTS (option dest -> 'file', 'dir:GLOBS' or 'rrd') if it writes files: those get `--force` and are
checked before the command runs (never through a symbolic link, never over an existing file
without --force, never over one of the command's INPUTS, the dests of the files it reads). Any FurlTwinError (bad config, wind, bag, parameter, argument) becomes one line
on stderr and exit 2, and so does an OSError writing one of the OUTPUTS given (a full or read-only
disk: `common.writing`).
"""
from __future__ import annotations

import argparse
import importlib
import pkgutil
import re
import sys

from furl_twin import __version__, signals
from furl_twin.cli.common import check_outputs, given_outputs, writing
from furl_twin.errors import FurlTwinError

#: commands that run ROS nodes: SIGINT/SIGTERM stop them cleanly from the first line on (furl_twin.signals)
NODE_COMMANDS = ("sim", "wind", "record", "up")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _commands():
    import furl_twin.cli as pkg

    mods = []
    for info in pkgutil.iter_modules(pkg.__path__):
        if info.name.startswith("cmd_"):
            mods.append(importlib.import_module(f"furl_twin.cli.{info.name}"))
    return sorted(mods, key=lambda m: getattr(m, "ORDER", 50))


def value_options(parser: argparse.ArgumentParser) -> set[str]:
    """The long options of `parser` and its subcommands that take exactly one value."""
    out = set()
    for a in parser._actions:
        if isinstance(a, argparse._SubParsersAction):
            for sp in a.choices.values():
                out |= value_options(sp)
        elif a.nargs is None and a.option_strings:
            out |= {o for o in a.option_strings if o.startswith("--")}
    return out


def attach_negative_values(argv: list[str], options: set[str]) -> list[str]:
    """`--values -2,2` as `--values=-2,2`: argparse takes a value that starts with '-' and is not a
    plain number for an option; for options that take one value, a number (list) is meant. Nothing
    after `--ros-args` or `--` is touched."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        tok = argv[i]
        if tok in ("--ros-args", "--"):
            return out + argv[i:]
        nxt = argv[i + 1] if i + 1 < len(argv) else ""
        if tok in options and re.match(r"-(\d|\.\d|inf|nan)", nxt, re.IGNORECASE):
            out.append(f"{tok}={nxt}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="furl-twin", description="Digital twin of a small wind turbine's furling system.", allow_abbrev=False)
    p.add_argument("--version", action="version", version=f"furl-twin {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for m in _commands():
        examples = getattr(m, "EXAMPLES", ())
        sp = sub.add_parser(m.NAME, help=m.HELP, description=getattr(m, "DESCRIPTION", m.HELP),
                            epilog=("examples:\n" + "\n".join(f"  {e}" for e in examples)) if examples else None,
                            formatter_class=argparse.RawTextHelpFormatter, allow_abbrev=False)
        m.add_arguments(sp)
        outputs = getattr(m, "OUTPUTS", None)
        if outputs:
            sp.add_argument("--force", action="store_true", help="overwrite existing output files")
        sp.set_defaults(_run=m.run, _outputs=outputs or {}, _inputs=getattr(m, "INPUTS", ()))
    return p


def _command(argv: list[str]) -> str | None:
    return next((a for a in argv if not a.startswith("-")), None)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    installed = _command(argv) in NODE_COMMANDS and signals.install()
    try:
        return _main(argv)
    finally:
        if installed:
            signals.restore()


def _main(argv: list[str]) -> int:
    parser = build_parser()
    args = parser.parse_args(attach_negative_values(argv, value_options(parser)))
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    if args.command in NODE_COMMANDS:
        from furl_twin.ros.entry import domain_id_problem

        problem = domain_id_problem()
        if problem:  # before any config or table is loaded, and before rclpy meets it
            print(f"furl-twin {args.command}: error: {problem}", file=sys.stderr)
            return 2
    try:
        check_outputs(args, args._outputs, args._inputs)
        with writing(given_outputs(args, args._outputs)):
            return int(args._run(args) or 0)
    except FurlTwinError as e:
        print(f"furl-twin {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"furl-twin {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        sys.stderr.close()
        return 0
