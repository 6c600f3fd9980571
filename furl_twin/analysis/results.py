"""Results of steady-state studies: branches of steady states, curves, and their JSON/CSV forms.

Angles are radians here; the JSON and CSV forms (the `furl-twin sweep` contract) are degrees.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np


@dataclass
class Branch:
    """Steady states along one direction of the wind sweep (in the order visited).

    yaw is the yaw error (misalignment, rad), furl the furl angle (rad), power the rotor power (W),
    thrust the rotor thrust (N). `ok` marks settled points (transient) or stable equilibria
    (continuation); amp_yaw / amp_furl are half the peak-to-peak swing left when a point did not
    settle (0 if it did); t_settle the simulated time it took (transient, else 0).
    """

    wind: np.ndarray
    yaw: np.ndarray
    furl: np.ndarray
    power: np.ndarray
    thrust: np.ndarray
    ok: np.ndarray
    amp_yaw: np.ndarray
    amp_furl: np.ndarray
    t_settle: np.ndarray

    @classmethod
    def empty(cls) -> "Branch":
        z = np.zeros(0)
        return cls(z, z, z, z, z, np.zeros(0, dtype=bool), z, z, z)

    @classmethod
    def from_rows(cls, rows: list[tuple]) -> "Branch":
        """From rows (wind, yaw, furl, power, thrust, ok, amp_yaw, amp_furl, t_settle)."""
        if not rows:
            return cls.empty()
        a = np.array(rows, dtype=float)
        return cls(a[:, 0], a[:, 1], a[:, 2], a[:, 3], a[:, 4], a[:, 5] > 0.5, a[:, 6], a[:, 7], a[:, 8])

    def __len__(self) -> int:
        return int(self.wind.size)

    def triples_deg(self) -> list[list[float]]:
        return [[float(w), math.degrees(float(y)), math.degrees(float(f))]
                for w, y, f in zip(self.wind, self.yaw, self.furl)]


@dataclass
class Curve:
    """One parameter value of a sweep: up and down branches, thresholds and transition character."""

    param: str | None
    value: float | None
    method: str
    threshold: float  # rad, furl above rest
    rest_furl: float  # rad: furl of the zero-wind equilibrium
    up: Branch
    down: Branch
    tc: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # (wind m/s, T_c s)
    v_enter: float | None = None
    v_exit: float | None = None
    transition: str = ""
    trapped: bool = False
    jump_deg: float = 0.0
    complete: bool = True
    folds: list[dict] = field(default_factory=list)  # continuation: fold points
    unstable: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # continuation: (wind, yaw, furl)

    @property
    def hysteresis(self) -> float | None:
        if self.v_enter is None or self.v_exit is None:
            return None
        return self.v_enter - self.v_exit

    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "param": self.param,
            "value": self.value,
            "v_enter": _num(self.v_enter),
            "v_exit": _num(self.v_exit),
            "hysteresis": _num(self.hysteresis),
            "up": self.up.triples_deg(),
            "down": self.down.triples_deg(),
            "tc": [[float(w), float(t)] for w, t in self.tc if math.isfinite(t)],
            "transition": self.transition,
            "trapped": self.trapped,
            "rest_furl_deg": math.degrees(self.rest_furl),
            "complete": self.complete,
            "unsettled": int(np.count_nonzero(~self.up.ok) + np.count_nonzero(~self.down.ok))
            if self.method == "transient" else 0,
        }
        if self.method == "continuation":
            d["folds"] = self.folds
            d["unstable"] = [[float(w), math.degrees(y), math.degrees(f)] for w, y, f in self.unstable]
        return d


def _num(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else round(float(x), 6)


CSV_HEADER = ("param", "value", "direction", "wind_mps", "yaw_error_deg", "furl_deg", "power_w", "thrust_n",
              "settled_or_stable", "yaw_amplitude_deg", "furl_amplitude_deg", "settle_time_s")


def write_curves_csv(path: str | Path, curves: list[Curve]) -> None:
    """Every steady state of every curve, one row each (degrees, SI)."""
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CSV_HEADER)
        for c in curves:
            for name, b in (("up", c.up), ("down", c.down)):
                for i in range(len(b)):
                    w.writerow([c.param or "", "" if c.value is None else f"{c.value:g}", name, f"{b.wind[i]:g}",
                                f"{math.degrees(b.yaw[i]):.6g}", f"{math.degrees(b.furl[i]):.6g}",
                                f"{b.power[i]:.6g}", f"{b.thrust[i]:.6g}", int(bool(b.ok[i])),
                                f"{math.degrees(b.amp_yaw[i]):.4g}", f"{math.degrees(b.amp_furl[i]):.4g}",
                                f"{b.t_settle[i]:.4g}"])


def write_summary_csv(path: str | Path, curves: list[Curve]) -> None:
    """v_enter, v_exit, hysteresis and transition per curve."""
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(("param", "value", "v_enter_mps", "v_exit_mps", "hysteresis_mps", "transition", "trapped",
                    "largest_jump_deg"))
        for c in curves:
            w.writerow([c.param or "", "" if c.value is None else f"{c.value:g}", _csvnum(c.v_enter),
                        _csvnum(c.v_exit), _csvnum(c.hysteresis), c.transition, int(c.trapped), f"{c.jump_deg:.3g}"])


def write_tc_csv(path: str | Path, curves: list[Curve]) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(("param", "value", "wind_mps", "tc_s"))
        for c in curves:
            for wind, t in c.tc:
                w.writerow([c.param or "", "" if c.value is None else f"{c.value:g}", f"{wind:g}", f"{t:.4g}"])


def _csvnum(x: float | None) -> str:
    return "" if x is None else f"{x:.4f}"
