"""The project's bag layout, declared once: topics, message types, frames, joint order, and the
twin's outputs as the values of its topics (one mapping for every writer and reader).

The live sim node (one row per turbine, every tick) and the offline `furl-twin run --out` (one row
per sample) both call `fill_joint_state` and `fill_wrench`, so their bags carry the same numbers
with the same meaning:

- /joint_states, joints yaw, furl, rotor: position yaw, furl, rotor angle (rad); velocity their
  rates (rad/s); effort the yaw and furl moments and the rotor's aerodynamic torque (N·m);
- /rotor/thrust, frame `rotor` (furl_twin.model.frames.rotor_frame): force the rotor's
  aerodynamic force (N), torque (Q_aero, 0, 0) (N·m) about the rotor axis;
- /wind, frame `world`: the wind (ENU m/s, z up) the twin was driven by.

A fleet puts each turbine's topics under its namespace (/turbine_NNN/joint_states); `furl-twin
compare` writes the twin's beside the measured ones under TWIN_PREFIX (/twin/joint_states).
"""
from __future__ import annotations

import functools

import numpy as np

JOINT_STATES = "/joint_states"
WIND = "/wind"
THRUST = "/rotor/thrust"
TWIN_PREFIX = "/twin"

JOINT_STATE_TYPE = "sensor_msgs/msg/JointState"
VECTOR3_STAMPED_TYPE = "geometry_msgs/msg/Vector3Stamped"
TWIST_STAMPED_TYPE = "geometry_msgs/msg/TwistStamped"  # wind as readers also accept it (linear part)
WRENCH_STAMPED_TYPE = "geometry_msgs/msg/WrenchStamped"
TOPIC_TYPES = {JOINT_STATES: JOINT_STATE_TYPE, WIND: VECTOR3_STAMPED_TYPE, THRUST: WRENCH_STAMPED_TYPE}

WIND_FRAME = "world"
THRUST_FRAME = "rotor"

JOINTS = ("yaw", "furl", "rotor")
MEASURED_JOINTS = JOINTS[:2]  # the joints a measured bag must carry; rotor is optional


def relative(topic: str) -> str:
    """A layout topic as a name relative to a node's namespace ("/rotor/thrust" -> "rotor/thrust")."""
    return topic.lstrip("/")


def twin_topic(topic: str) -> str:
    """The twin's copy of a measured topic in a comparison bag ("/joint_states" -> "/twin/joint_states")."""
    return TWIN_PREFIX + topic

POSITION = ("yaw", "furl", "rotor_angle")  # the outputs (OUT_NAMES) in each JointState field, in JOINTS order
VELOCITY = ("yaw_rate", "furl_rate", "rotor_speed")
EFFORT = ("yaw_moment", "furl_moment", "rotor_torque")
FORCE = ("force_x", "force_y", "force_z")  # nacelle frame; turned into frame rotor
TORQUE_X = "rotor_torque"


@functools.cache
def _columns() -> tuple[list[int], list[int], list[int], list[int], int]:
    """Output column numbers of the fields (the sim is imported on first use: readers need none of it)."""
    from furl_twin.sim.twin import OUT_NAMES

    col = {name: i for i, name in enumerate(OUT_NAMES)}
    return ([col[n] for n in POSITION], [col[n] for n in VELOCITY], [col[n] for n in EFFORT],
            [col[n] for n in FORCE], col[TORQUE_X])


def fill_joint_state(data: np.ndarray, position: np.ndarray, velocity: np.ndarray, effort: np.ndarray) -> None:
    """Write the JointState values of output rows `data` (..., NOUT) into (..., 3) arrays."""
    pos, vel, eff, _, _ = _columns()
    position[...] = data[..., pos]
    velocity[...] = data[..., vel]
    effort[...] = data[..., eff]


def fill_wrench(data: np.ndarray, rotor_axes: np.ndarray, force: np.ndarray, torque: np.ndarray) -> None:
    """Write the WrenchStamped values of output rows `data` (..., NOUT) into (..., 3) arrays.

    `rotor_axes` (..., 3, 3) or (3, 3): the axes of frame `rotor` in the nacelle frame, as rows."""
    _, _, _, f, q = _columns()
    np.einsum("...ij,...j->...i", rotor_axes, data[..., f], out=force)
    torque[..., 0] = data[..., q]
    torque[..., 1:] = 0.0


def joint_state_values(data: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(position, velocity, effort), each (..., 3), of output rows `data`."""
    shape = data.shape[:-1] + (3,)
    pos, vel, eff = np.empty(shape), np.empty(shape), np.empty(shape)
    fill_joint_state(data, pos, vel, eff)
    return pos, vel, eff


def wrench_values(data: np.ndarray, rotor_axes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(force, torque), each (..., 3), in frame `rotor`, of output rows `data`."""
    shape = data.shape[:-1] + (3,)
    force, torque = np.empty(shape), np.empty(shape)
    fill_wrench(data, rotor_axes, force, torque)
    return force, torque
