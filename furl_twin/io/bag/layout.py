"""The project's bag layout, declared once: topics, message types, frames, joint order, and the
twin's outputs as the values of its topics (one mapping for every writer and reader).

The live sim node (one row per turbine, every tick) and the offline `furl-twin run --out` (one row
per sample) both call `fill_joint_state` and `fill_wrench`, so their bags carry the same numbers
with the same meaning:

- /joint_states, joints yaw, furl, rotor: position yaw, furl, rotor angle (rad); velocity their
  rates (rad/s); effort the yaw and furl moments and the rotor's aerodynamic torque (N·m);
- /rotor/thrust, frame `rotor` (furl_twin.model.frames.rotor_frame): force the rotor's
  aerodynamic force (N), torque (Q_aero, 0, 0) (N·m) about the rotor axis;
- /wind, frame `world`: the wind (ENU m/s, z up) the twin was driven by;
- /diagnostics (per turbine), and /clock (sim time, fast mode only).

Each topic's QoS is declared here as data (`Qos`); the ros layer makes the rclpy profiles from it
(`furl_twin.ros.topics`). No ROS here.

A fleet puts each turbine's topics under its namespace (/turbine_NNN/joint_states); `furl-twin
compare` writes the twin's beside the measured ones under TWIN_PREFIX (/twin/joint_states).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

JOINT_STATES = "/joint_states"
WIND = "/wind"
THRUST = "/rotor/thrust"
DIAGNOSTICS = "/diagnostics"
CLOCK = "/clock"
TWIN_PREFIX = "/twin"

JOINT_STATE_TYPE = "sensor_msgs/msg/JointState"
VECTOR3_STAMPED_TYPE = "geometry_msgs/msg/Vector3Stamped"
TWIST_STAMPED_TYPE = "geometry_msgs/msg/TwistStamped"  # wind as readers also accept it (linear part)
WRENCH_STAMPED_TYPE = "geometry_msgs/msg/WrenchStamped"
DIAGNOSTIC_ARRAY_TYPE = "diagnostic_msgs/msg/DiagnosticArray"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"
TOPIC_TYPES = {JOINT_STATES: JOINT_STATE_TYPE, WIND: VECTOR3_STAMPED_TYPE, THRUST: WRENCH_STAMPED_TYPE}

WIND_FRAME = "world"
THRUST_FRAME = "rotor"

JOINTS = ("yaw", "furl", "rotor")
MEASURED_JOINTS = JOINTS[:2]  # the joints a measured bag must carry; rotor is optional


@dataclass(frozen=True)
class Qos:
    """A topic's QoS as data: keep-last `depth`, reliable (else best effort), volatile (else transient local)."""

    depth: int
    reliable: bool = True
    volatile: bool = True


def state_qos(rate_hz: float) -> Qos:
    """/joint_states and /rotor/thrust: two seconds of history, so a subscriber may stall that long and lose nothing."""
    return Qos(max(10, int(2 * rate_hz)))


def wind_qos(rate_hz: float) -> Qos:
    """/wind published at rate_hz (the wind node's and the sim's own): two seconds of history, at least 100."""
    return Qos(max(100, int(2 * rate_hz)))


WIND_IN_QOS = Qos(100)  # the sim's /wind subscriptions
DIAGNOSTICS_QOS = Qos(10)
CLOCK_QOS = Qos(100)  # the sim's /clock publisher
CLOCK_IN_QOS = Qos(1000)  # a /clock subscription (the wind node follows every tick)
PLAYBACK_QOS = Qos(1000)  # a bag's topics played back, and the monitor's subscriptions to the twin's
RECORD_DEPTH = 2000  # messages a recorder's subscription holds while it catches up (2 s at 1 kHz)


def relative(topic: str) -> str:
    """A layout topic as a name relative to a node's namespace ("/rotor/thrust" -> "rotor/thrust")."""
    return topic.lstrip("/")


def fleet_namespace(i: int) -> str:
    """Namespace of fleet member i (0-based): /turbine_001, /turbine_002, ..."""
    return f"/turbine_{i + 1:03d}"


def fleet_topic(topic: str, i: int, n: int) -> str:
    """Turbine i's name of a layout topic, relative to the node's namespace: the topic alone for a
    single turbine, under its fleet namespace in a fleet of n > 1 ("/turbine_002/wind")."""
    return relative(topic) if n == 1 else f"{fleet_namespace(i)}/{relative(topic)}"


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
