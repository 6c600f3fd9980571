"""Argument helpers shared by the subcommands."""
from __future__ import annotations

import argparse
import json
import math

from furl_twin.errors import FurlTwinError


class ArgError(FurlTwinError):
    """A command-line argument is unusable."""


def positive_float(name: str):
    def conv(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(v) or v <= 0:
            raise argparse.ArgumentTypeError(f"{name} must be a positive finite number, got {text!r}")
        return v
    return conv


def add_config(p: argparse.ArgumentParser, required: bool = False) -> None:
    p.add_argument("--config", metavar="PATH", required=required,
                   help="turbine config YAML (default: the paper turbine, config/paper.yaml)")


def add_wind(p: argparse.ArgumentParser, default: str | None = "sine:12,3,50") -> None:
    from furl_twin.io.wind_spec import WIND_SPEC_HELP

    p.add_argument("--wind", metavar="SPEC", default=default,
                   help=WIND_SPEC_HELP + (f" (default {default})" if default else ""))


def print_json(obj) -> None:
    print(json.dumps(obj, indent=None, allow_nan=False, default=float))
