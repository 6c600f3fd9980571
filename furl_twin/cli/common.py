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
    p.add_argument("--wind", metavar="SPEC", default=default,
                   help="wind spec: constant:V[,DIR_DEG] | sine:V0,DV,PERIOD_S | ramp:V0,V1,T | updown:VLO,VHI,T | "
                        "gust:V_HUB | turbulent:V_MEAN,TI[,SEED] | log:PATH" + (f" (default {default})" if default else ""))


def print_json(obj) -> None:
    print(json.dumps(obj, indent=None, allow_nan=False, default=float))
