"""The turbine's geometry as points and unit vectors in the nacelle frame N (see frames.py).

Two parametrizations build it: the paper's lengths and angles (`from_paper`) and points and axes
as in OpenFAST's furl file (`from_points`). Everything downstream uses only `Geometry`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from furl_twin.errors import ConfigError
from furl_twin.model.frames import rot_axis, rot_x, rot_y, rot_z


@dataclass(frozen=True)
class Geometry:
    """Points (m) and unit vectors in N, all at zero furl."""

    rotor_center: np.ndarray  # rotor centre (apex / centre of mass)
    rotor_axis: np.ndarray  # unit, downwind along the shaft
    ac_offset: float  # rotor aerodynamic centre: this far upwind of rotor_center along the axis (ΔL4)
    hinge: np.ndarray  # a point on the furl axis
    furl_axis: np.ndarray  # unit k̂, pointing up
    tail_cm: np.ndarray  # tail centre of mass
    vane_ac: np.ndarray  # vane aerodynamic centre
    vane_chord: np.ndarray  # unit, along the vane chord (leading to trailing edge)
    vane_span: np.ndarray  # unit, along the vane span

    def tail_radius(self) -> float:
        """Distance of the tail centre of mass from the furl axis (the paper's L3)."""
        d = self.tail_cm - self.hinge
        return float(np.linalg.norm(d - (d @ self.furl_axis) * self.furl_axis))

    def tail_at(self, psi: float) -> tuple[np.ndarray, np.ndarray]:
        """Tail centre of mass and vane aerodynamic centre at furl angle psi."""
        r = rot_axis(self.furl_axis, psi)
        return self.hinge + r @ (self.tail_cm - self.hinge), self.hinge + r @ (self.vane_ac - self.hinge)

    def axis_tilt_from_vertical(self) -> float:
        return math.acos(min(1.0, abs(float(self.furl_axis[2]))))

    def check(self) -> None:
        """Refuse geometries the model cannot use, naming the reason."""
        if self.furl_axis[2] < math.cos(math.radians(80.0)):
            raise ConfigError("geometry: furl axis is more than 80 deg from vertical (gravity could not bring the tail back)")
        if self.tail_radius() < 0.02:
            raise ConfigError(f"geometry: tail centre of mass is {self.tail_radius():.3f} m from the furl axis (must be >= 0.02 m)")
        d = self.vane_ac - self.hinge
        if np.linalg.norm(d - (d @ self.furl_axis) * self.furl_axis) < 0.05:
            raise ConfigError("geometry: vane aerodynamic centre lies on the furl axis (must be >= 0.05 m from it)")
        if abs(float(self.vane_chord @ self.vane_span)) > 1e-6:
            raise ConfigError("geometry: vane chord and span are not perpendicular")


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def from_paper(L1, L2, L3, L4, L5, dL3, dL4, beta, gamma) -> Geometry:
    """The paper's parametrization (lengths m, angles rad), frames.py says how it sits in N."""
    rc = rot_y(beta) @ rot_x(gamma)
    k = rc @ np.array([0.0, 0.0, 1.0])
    boom = rc @ np.array([1.0, 0.0, 0.0])
    hinge = np.array([L2 * math.cos(beta), -L1, -L2 * math.sin(beta)])
    g = Geometry(
        rotor_center=np.array([-L4, L5, 0.0]),
        rotor_axis=np.array([1.0, 0.0, 0.0]),
        ac_offset=float(dL4),
        hinge=hinge,
        furl_axis=_unit(k),
        tail_cm=hinge + L3 * boom,
        vane_ac=hinge + (L3 + dL3) * boom,
        vane_chord=_unit(boom),
        vane_span=_unit(k),
    )
    g.check()
    return g


def from_points(rotor_x, rotor_y, rotor_z, shaft_tilt, dL4, hinge_x, hinge_y, hinge_z, furl_skew, furl_tilt,
                tail_cm, vane_ac, vane_skew, vane_tilt, vane_bank) -> Geometry:
    """OpenFAST-style points and axes (m, rad) in N at zero furl.

    The furl axis points along (cos tilt cos skew, cos tilt sin skew, sin tilt) as OpenFAST's
    TFrlSkew/TFrlTilt; the vane chord is x_N turned by skew about z then tilted by tilt, and its
    span is z_N turned the same way and banked by `vane_bank` about the chord.
    """
    k = np.array([math.cos(furl_tilt) * math.cos(furl_skew), math.cos(furl_tilt) * math.sin(furl_skew), math.sin(furl_tilt)])
    rv = rot_z(vane_skew) @ rot_y(-vane_tilt)
    chord = rv @ np.array([1.0, 0.0, 0.0])
    span = rot_axis(chord, vane_bank) @ (rv @ np.array([0.0, 0.0, 1.0]))
    g = Geometry(
        rotor_center=np.array([rotor_x, rotor_y, rotor_z], dtype=float),
        rotor_axis=_unit(rot_y(-shaft_tilt) @ np.array([1.0, 0.0, 0.0])),
        ac_offset=float(dL4),
        hinge=np.array([hinge_x, hinge_y, hinge_z], dtype=float),
        furl_axis=_unit(k),
        tail_cm=np.asarray(tail_cm, dtype=float),
        vane_ac=np.asarray(vane_ac, dtype=float),
        vane_chord=_unit(chord),
        vane_span=_unit(span),
    )
    g.check()
    return g


def from_values(v: dict) -> Geometry:
    """Build the geometry from validated config values (see furl_twin.schema)."""
    if v["parametrization"] == "paper":
        return from_paper(v["L1"], v["L2"], v["L3"], v["L4"], v["L5"], v["dL3"], v["dL4"],
                          math.radians(v["beta_deg"]), math.radians(v["gamma_deg"]))
    return from_points(
        v["rotor_x"], v["rotor_y"], v["rotor_z"], math.radians(v["shaft_tilt_deg"]), v["dL4"],
        v["hinge_x"], v["hinge_y"], v["hinge_z"], math.radians(v["furl_skew_deg"]), math.radians(v["furl_tilt_deg"]),
        (v["tail_cm_x"], v["tail_cm_y"], v["tail_cm_z"]), (v["vane_x"], v["vane_y"], v["vane_z"]),
        math.radians(v["vane_skew_deg"]), math.radians(v["vane_tilt_deg"]), math.radians(v["vane_bank_deg"]))


def field_offsets(g: Geometry, yaw: float, psi: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where the kernel reads a linear wind field at yaw θ and furl ψ (rad), as world (ENU) vectors
    from the hub point: the rotor centre, R_z(θ)(x, y) at the hub's height; the rotor axis â,
    R_z(θ) â_N; the vane's aerodynamic centre, R_z(θ)(x, y) at its height less the rotor centre's
    (furl_twin.model.dynamics.lagrange places them so). Returns (rotor centre, â, vane)."""
    rz = rot_z(yaw)
    vane = g.tail_at(psi)[1]
    rc = rz @ np.array([g.rotor_center[0], g.rotor_center[1], 0.0])
    df = rz @ np.array([vane[0], vane[1], 0.0])
    df[2] = vane[2] - g.rotor_center[2]
    return rc, rz @ g.rotor_axis, df
