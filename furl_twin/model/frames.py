"""Frames and signs: the one place they are defined (tests: test/test_model_frames.py).

World frame (ENU, REP-103): x east, y north, z up.

Nacelle frame N (the same as OpenFAST's nacelle frame): origin on the yaw axis at the yaw bearing,
x_N along the rotor axis pointing downwind, y_N to the left looking downwind, z_N up.

yaw θ
    heading of x_N in the world, counter-clockwise from east (OpenFAST NacYaw). A turbine aligned
    with a wind blowing towards +x has θ = 0.
wind
    horizontal velocity (vx, vy) in ENU m/s. Heading φ_w = atan2(vy, vx) (where it blows to).
    Meteorological direction DIR (where it comes from, clockwise from north, as anemometers
    report): φ_w = 270° − DIR, so DIR = 270° (a westerly) blows towards +x.
yaw error
    misalignment of the rotor from the wind: wrap(θ − φ_w) in (−π, π]. With the rotor centre to
    the left (L5 > 0) thrust drives it negative (clockwise seen from above).
furl ψ
    right-handed rotation of the tail about the furl-axis unit vector k̂ (pointing up), zero at the
    geometry as given (the paper: tail at rest on its lower stop; OpenFAST: TailFurl = 0).

The paper's parametrization (`furl_twin.model.geometry.from_paper`) in N:
    rotor centre (−L4, L5, 0), aerodynamic centre further upwind by ΔL4 and shifted laterally by
    a·R·sin(yaw error) (towards the upwind edge of the yawed disk);
    hinge −L1 ŷ + L2 (cos β x̂ − sin β ẑ); furl axis k̂ = R_y(β) R_x(γ) ẑ;
    tail boom at ψ = 0 along x̂_C = R_y(β) R_x(γ) x̂, tail COM at hinge + L3 x̂_C, vane
    aerodynamic centre at hinge + (L3 + ΔL3) x̂_C; the vane's chord along the boom, span along k̂.
    With L5 > 0, γ > 0 makes the fold that follows the clockwise yaw (ψ > 0) lift the tail, and
    β > 0 leans the axis top downwind (backwards).
"""
from __future__ import annotations

import math

import numpy as np


def wrap_angle(a):
    """Wrap radians to (−π, π]."""
    w = np.mod(np.asarray(a, dtype=float) + math.pi, 2.0 * math.pi) - math.pi
    w = np.where(w == -math.pi, math.pi, w)
    return float(w) if np.ndim(w) == 0 else w


def met_dir_to_heading(dir_deg):
    """Meteorological direction (from, clockwise from north, degrees) -> ENU heading (to, rad)."""
    return np.deg2rad(270.0 - np.asarray(dir_deg, dtype=float))


def heading_to_met_dir(heading_rad):
    """ENU heading (to, rad) -> meteorological direction in [0, 360) degrees."""
    return np.mod(270.0 - np.rad2deg(np.asarray(heading_rad, dtype=float)), 360.0)


def wind_velocity(speed, dir_deg):
    """ENU (vx, vy) of a wind of `speed` m/s from meteorological direction `dir_deg`."""
    h = met_dir_to_heading(dir_deg)
    s = np.asarray(speed, dtype=float)
    return np.stack([s * np.cos(h), s * np.sin(h)], axis=-1)


def yaw_error(yaw, wind_xy):
    """Rotor misalignment wrap(θ − φ_w) for yaw θ (rad) and ENU wind (…, 2)."""
    w = np.asarray(wind_xy, dtype=float)
    return wrap_angle(np.asarray(yaw) - np.arctan2(w[..., 1], w[..., 0]))


def rotor_frame(axis) -> np.ndarray:
    """Axes of frame `rotor` in N as rows (…, 3, 3): x along the shaft downwind, y = ẑ × x
    normalised (left), z = x × y. `rotor_frame(a) @ f_N` gives rotor-frame components."""
    a = np.asarray(axis, dtype=float)
    lat = np.cross(np.array([0.0, 0.0, 1.0]), a)
    lat = lat / np.linalg.norm(lat, axis=-1, keepdims=True)
    return np.stack([a, lat, np.cross(a, lat)], axis=-2)


def rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_axis(k: np.ndarray, a: float) -> np.ndarray:
    """Right-handed rotation by `a` about unit vector `k` (Rodrigues)."""
    k = np.asarray(k, dtype=float)
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(a) * kx + (1.0 - math.cos(a)) * (kx @ kx)
