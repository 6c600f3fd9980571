"""Synthetic measured turbines for the monitor: the twin itself, with a fault injected part-way,
instrumented like a field turbine, written as a bag of the project layout.

The "real" turbine is a Twin driven by a turbulent wind whose mean follows a profile (so the tail
furls only after a calm start); at `fault_s` a fault changes its parameters (`Twin.set_params`)
or, for a stuck sensor, freezes a reading. The bag's /wind is an anemometer (the hub wind with a
calibration gain and noise), /joint_states the encoders (noise), /rotor/thrust the twin's. The
truth (the hub wind speed, the fault-free furl of the same wind) comes back for the checks.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from furl_twin.sim.twin import Twin, TurbineSpec

#: the faults, as the parameter changes of a turbine of values v (a stuck sensor freezes a reading instead);
#: a locked tail is held between its lower stop and an upper one 0.5° above it, the upper one the lower's spring
#: and damper (the SWRT's up-stop spring, 1000 N·m/rad, would let its tail furl to half the healthy furl)
FAULTS = {
    "healthy": lambda v: {},
    "hinge_friction": lambda v: {"furl_coulomb": 20.0 * v["furl_coulomb"], "furl_viscous": 20.0 * v["furl_viscous"]},
    "tail_locked": lambda v: {"furl_upper_deg": v["furl_lower_deg"] + 0.5, "furl_upper_damper_deg": v["furl_lower_deg"] + 0.5,
                              "k_upper": v["k_lower"], "c_upper": v["c_lower"]},
    "fin_damaged": lambda v: {"vane_area": 0.5 * v["vane_area"]},
    "fin_lost": lambda v: {"vane_area": FIN_LOST_AREA},
    "yaw_friction": lambda v: {"yaw_viscous": 10.0 * v["yaw_viscous"], "yaw_coulomb": 10.0 * v["yaw_coulomb"]},
    "furl_sensor_stuck": lambda v: {},
    "rotor_sensor_stuck": lambda v: {},
    "yaw_sensor_offset": lambda v: {},
}
OFFSET_RAD = math.radians(10.0)  # the yaw sensor's offset fault
FIN_LOST_AREA = 0.01  # m²: a lost fin leaves the boom, the smallest vane the schema takes (vane_area)


@dataclass
class Synthetic:
    """What `make_turbine` made: times (s), the measured channels, the truth."""

    t: np.ndarray
    anemometer: np.ndarray  # (k, 3) ENU m/s
    yaw: np.ndarray
    furl: np.ndarray
    yaw_rate: np.ndarray
    furl_rate: np.ndarray
    rotor_speed: np.ndarray
    thrust: np.ndarray  # (k, 3) N, frame rotor
    wind_speed: np.ndarray  # the true hub (rotor-effective) wind speed
    healthy_furl: np.ndarray  # the furl of the same turbine without the fault
    fault: str
    fault_s: float
    horizontal_shear: float = 0.0  # 1/s

    def first_furl_s(self, after_s: float, deg: float = 5.0) -> float:
        """The first time after `after_s` at which the healthy turbine's furl passes `deg`."""
        k = np.flatnonzero((self.t >= after_s) & (self.healthy_furl > math.radians(deg)))
        return float(self.t[k[0]]) if k.size else math.nan


def mean_profile(t: np.ndarray, low: float, high: float, rise_start_s: float, rise_s: float) -> np.ndarray:
    """`low` until rise_start_s, then linear to `high` over rise_s, then held (m/s)."""
    return low + (high - low) * np.clip((t - rise_start_s) / rise_s, 0.0, 1.0)


def make_turbine(spec: TurbineSpec, fault: str = "healthy", *, duration_s: float = 180.0, rate_hz: float = 20.0,
                 seed: int = 1, ti: float = 0.12, low: float = 8.0, high: float = 12.5, rise_start_s: float = 60.0,
                 rise_s: float = 30.0, fault_s: float = 40.0, noise_deg: float = 0.3, rotor_noise: float = 0.005,
                 anemometer_gain: float = 1.03, anemometer_noise: float = 0.3,
                 horizontal_shear: float = 0.0, settle_s: float = 0.0) -> Synthetic:
    """The measured record of a turbine of `spec` with `fault` (FAULTS) from `fault_s` on, in a wind
    with a horizontal shear of `horizontal_shear` (1/s: ∂V/∂l, l the horizontal axis to the left
    looking downwind; the anemometer measures the hub point). The turbine starts at rest in the
    wind's direction `settle_s` before the record (in the `low` mean wind), so that a record of a
    turbine whose equilibrium yaw is far from zero (the SWRT's, −17°) does not open on its swing
    there."""
    from furl_twin.io.bag import layout
    from furl_twin.wind.spec import parse_wind_spec, turbine_defaults
    from furl_twin.model import params as P
    from furl_twin.model.frames import rotor_frame
    from furl_twin.sim.runner import initial_outputs, sample_wind

    if fault not in FAULTS:
        raise ValueError(f"fault {fault!r}: one of {', '.join(FAULTS)}")
    n = int(round(duration_s * rate_hz))
    k0 = int(round(settle_s * rate_hz))  # the settling samples before the record
    t = np.arange(-k0, n + 1) / rate_hz
    base = parse_wind_spec(f"turbulent:10,{ti:g},{seed}", duration_s=duration_s + k0 / rate_hz + 1.0,
                           turbine=turbine_defaults(spec.values))
    w = sample_wind(base, t + k0 / rate_hz)
    w *= (mean_profile(t, low, high, rise_start_s, rise_s) / 10.0)[:, None]
    drive = w
    if horizontal_shear:
        d = w[:, :2] / np.maximum(np.hypot(w[:, 0], w[:, 1]), 1e-9)[:, None]
        drive = np.zeros((t.size, 12))  # a linear field: ∂u_i/∂x_j = d_i s l_j at column 3 + 3j + i, l = (−d_y, d_x)
        drive[:, :3] = w
        drive[:, 3] = -d[:, 0] * d[:, 1] * horizontal_shear
        drive[:, 4] = -d[:, 1] * d[:, 1] * horizontal_shear
        drive[:, 6] = d[:, 0] * d[:, 0] * horizontal_shear
        drive[:, 7] = d[:, 0] * d[:, 1] * horizontal_shear
    twin = Twin(spec, n=2)  # 0: the faulty turbine, 1: the same turbine healthy
    k_fault = k0 + min(int(round(fault_s * rate_hz)), n)
    parts = [initial_outputs(twin, drive[0]).data]
    for a, b in ((0, k_fault), (k_fault, k0 + n)):
        if a == k_fault:
            twin.set_params(FAULTS[fault](twin.values[0]), index=0)
        if b > a:
            parts.append(twin.advance(drive[a:b], 1.0 / rate_hz).data)
    data = np.concatenate(parts)[k0:]
    t, w, k_fault = t[k0:], w[k0:], k_fault - k0
    rng = np.random.default_rng(seed + 1000)
    d = data[:, 0]
    pos, vel, _ = layout.joint_state_values(d)
    force, _ = layout.wrench_values(d, rotor_frame(twin.params[0, P.RAX:P.RAX + 3]))
    noise = math.radians(noise_deg)
    yaw = pos[:, 0] + rng.normal(0.0, noise, n + 1)
    furl = pos[:, 1] + rng.normal(0.0, noise, n + 1)
    rotor = vel[:, 2] * (1.0 + rng.normal(0.0, rotor_noise, n + 1))
    if fault == "furl_sensor_stuck":
        furl[k_fault:] = furl[k_fault]
    if fault == "rotor_sensor_stuck":
        rotor[k_fault:] = rotor[k_fault]
    if fault == "yaw_sensor_offset":
        yaw[k_fault:] += OFFSET_RAD
    anem = w * anemometer_gain
    anem[:, :2] += rng.normal(0.0, anemometer_noise, (n + 1, 2))
    anem[:, 2] = 0.0
    return Synthetic(t=t, anemometer=anem, yaw=yaw, furl=furl, yaw_rate=vel[:, 0], furl_rate=vel[:, 1],
                     rotor_speed=rotor, thrust=force, wind_speed=np.hypot(w[:, 0], w[:, 1]),
                     healthy_furl=data[:, 1, 1], fault=fault, fault_s=fault_s, horizontal_shear=horizontal_shear)


def write_bag(path, s: Synthetic, *, rotor: bool = True, start_time_ns: int = 0, **writer_options: Any):
    """`s` as a bag of the project layout (furl_twin.io.bag.write_run_bag); without the rotor joint
    when `rotor` is False."""
    from furl_twin.io.bag import write_run_bag

    zero = np.zeros_like(s.t)
    return write_run_bag(path, s.t, s.anemometer, s.yaw, s.furl, s.yaw_rate, s.furl_rate, zero, zero,
                         thrust_xyz=s.thrust, rotor_speed=s.rotor_speed if rotor else None,
                         start_time_ns=start_time_ns, **writer_options)
