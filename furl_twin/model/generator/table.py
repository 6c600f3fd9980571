"""Generator torque from a torque–speed table (OpenFAST's spd_trq.dat, Kirk Pierce's UserVSCont).

Torque is linear in speed between table points, zero below the first point (and at negative
speed), and held at the last value above the last point (OpenFAST clamps the speed to the
table). The SWRT table (ServoDyn VSContrl = 3 with GBRatio = 1, which that routine requires)
is in generator = rotor rpm and N·m. OpenFAST's routine also low-pass filters the speed
(0.7/0.3 recursive filter every 5 steps) and lags the torque by 0.05 s; this steady lookup
leaves both out. Power is the shaft power T·ω: no config names an electrical efficiency, and the
twin's outputs carry the rotor's aerodynamic power.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from furl_twin.errors import ConfigError, ModelError
from furl_twin.fields import make
from furl_twin.model import params as P
from furl_twin.model.component import Component
from furl_twin.model.tables import GEN_Q, GEN_W

NAME = "table"
CODE = 1
FIELDS = (
    make("generator_table", "generator", "-", "Generator torque-speed table (OpenFAST spd_trq.dat format) relative to the config.", None, kind="path", live=False, tables=True),
    make("gear_ratio", "rotor", "-", "Generator speed / rotor speed.", 1.0, lo=0.01, hi=200.0),
)
GEAR = P.GEN_ARGS  # gear_ratio (the table itself is a row of the kernel's tables)


def _check(v: dict) -> None:
    if not v.get("generator_table"):
        raise ConfigError("generator.generator_table: missing (required when generator_model is 'table')")


def _torque_slope(v: dict, tables) -> float:
    """The table's steepest torque slope on the rotor shaft, max|ΔQ/Δω| × gear ratio² (N·m·s/rad)."""
    if tables.gen_speed.size <= 1:
        return 0.0
    return float(np.abs(np.diff(tables.gen_torque) / np.diff(tables.gen_speed)).max()) * v["gear_ratio"] ** 2


def _kernel_tables(v: dict, tables) -> tuple[dict[int, np.ndarray], dict[int, float]]:
    """The torque–speed table (the spec's gen_speed, gen_torque) as two rows of the kernel's tables."""
    return {GEN_W: tables.gen_speed, GEN_Q: tables.gen_torque}, {}


COMPONENT = Component("generator_model", NAME, CODE, 'torque vs speed table file', FIELDS,
                      lambda v: (v["gear_ratio"],), check=_check, torque_slope=_torque_slope,
                      table_sets=("generator_table",), kernel_tables=_kernel_tables)


@dataclass(frozen=True)
class TableGeneratorParams:
    """speed (rad/s, generator shaft, strictly increasing, >= 0), torque (N·m, resisting the
    rotation when > 0)."""

    speed: np.ndarray
    torque: np.ndarray

    def __post_init__(self) -> None:
        s = np.ascontiguousarray(self.speed, dtype=np.float64)
        t = np.ascontiguousarray(self.torque, dtype=np.float64)
        if s.ndim != 1 or s.size < 2 or t.shape != s.shape:
            raise ModelError(f"generator table: speed and torque must be 1-D arrays of the same length >= 2 (got {s.size}, {t.size})")
        if not (np.all(np.isfinite(s)) and np.all(np.isfinite(t))):
            raise ModelError("generator table: speed and torque must be finite")
        if s[0] < 0.0 or np.any(np.diff(s) <= 0.0):
            raise ModelError("generator table: speeds must start at >= 0 and increase strictly")
        object.__setattr__(self, "speed", s)
        object.__setattr__(self, "torque", t)

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(speed, torque) as the kernel passes them to `outputs`."""
        return self.speed, self.torque


@njit(cache=True)
def outputs(omega_gen, speed, torque):
    """(generator torque N·m, shaft power W) at generator speed omega_gen (rad/s)."""
    n = speed.shape[0]
    if omega_gen < speed[0]:
        return 0.0, 0.0
    if omega_gen >= speed[n - 1]:
        q = torque[n - 1]
    else:
        lo, hi = 0, n - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if speed[mid] <= omega_gen:
                lo = mid
            else:
                hi = mid
        f = (omega_gen - speed[lo]) / (speed[hi] - speed[lo])
        q = torque[lo] + f * (torque[hi] - torque[lo])
    return q, q * omega_gen


@njit(cache=True, fastmath=True, error_model="numpy")
def generator_torque(p, T, omega):
    """The generator contract (furl_twin.model.dispatch): torque on the rotor shaft (N·m) at rotor
    speed omega (rad/s), through the gear ratio, from the table rows of the kernel's tables."""
    gear = p[GEAR]
    return gear * outputs(gear * omega, T[GEN_W], T[GEN_Q])[0]
