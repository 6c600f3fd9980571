"""The bag layout's topics in rclpy: QoS profiles (`furl_twin.io.bag.layout` declares them as data)
and the packed publishers of the twin's state and of /wind, one topic per turbine of a fleet."""
from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from furl_twin.io.bag import layout
from furl_twin.model import params as P
from furl_twin.ros import messages as M


def profile(q: layout.Qos, *, reliable: bool | None = None, volatile: bool | None = None) -> QoSProfile:
    """The keep-last rclpy profile of `q` (`reliable` / `volatile` given: they replace q's)."""
    reliable = q.reliable if reliable is None else reliable
    volatile = q.volatile if volatile is None else volatile
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=q.depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE if volatile else DurabilityPolicy.TRANSIENT_LOCAL)


def outlets(node, n: int, cls, msgtype: str, topic: str, qos: layout.Qos, tap=None) -> list:
    """One `messages.Outlet` of a layout topic per turbine (a fleet's quiet: no QoS event handlers)."""
    return [M.Outlet(node, cls, msgtype, layout.fleet_topic(topic, i, n), profile(qos), tap, n > 1) for i in range(n)]


class WindOutlets:
    """/wind of `n` turbines (frame `world`), packed together: the wind node's, and the sim's own wind's."""

    def __init__(self, node, n: int, rate_hz: float, tap=None):
        self.outlets = outlets(node, n, Vector3Stamped, M.VECTOR3_STAMPED, layout.WIND, layout.wind_qos(rate_hz), tap)
        self._pack = M.vector3_packer([layout.WIND_FRAME] * n)
        self._vec = self._pack.view("vector")
        self._vec[...] = 0.0

    def send(self, stamp_ns: int, v3: np.ndarray) -> None:
        """Publish the wind `v3` (n, 3) stamped stamp_ns."""
        self._pack.stamp(stamp_ns)
        self._vec[...] = v3
        for o, row in zip(self.outlets, self._pack.rows):
            o.send(row.tobytes(), stamp_ns)


class StateOutlets:
    """/joint_states and /rotor/thrust of `n` turbines from the twin's output rows (`layout.fill_*`)."""

    def __init__(self, node, n: int, rate_hz: float, params: np.ndarray, tap=None):
        qos = layout.state_qos(rate_hz)
        self.js = outlets(node, n, JointState, M.JOINT_STATE, layout.JOINT_STATES, qos, tap)
        self.th = outlets(node, n, WrenchStamped, M.WRENCH_STAMPED, layout.THRUST, qos, tap)
        frames = [layout.THRUST_FRAME if n == 1 else f"{layout.fleet_namespace(i)[1:]}/{layout.THRUST_FRAME}"
                  for i in range(n)]
        self._pk_js, self._pk_th = M.joint_state_packer(n), M.wrench_packer(frames)
        self._js_views = [self._pk_js.view(name) for name in ("position", "velocity", "effort")]
        self._th_view = self._pk_th.view("wrench")
        self._th_view[...] = 0.0
        self.refresh(params)

    def refresh(self, params: np.ndarray) -> None:
        """Axes of frame `rotor` in N per turbine, from the twin's parameter rows (they move only with the geometry)."""
        self._rotor_frames = M.rotor_frames(params[:, P.RAX:P.RAX + 3])

    def send(self, stamp_ns: int, row: np.ndarray) -> None:
        """Publish the state of output rows `row` (n, NOUT) stamped stamp_ns."""
        self._pk_js.stamp(stamp_ns)
        self._pk_th.stamp(stamp_ns)
        layout.fill_joint_state(row, *self._js_views)
        layout.fill_wrench(row, self._rotor_frames, self._th_view[:, :3], self._th_view[:, 3:])
        for o, r in zip(self.js, self._pk_js.rows):
            o.send(r.tobytes(), stamp_ns)
        for o, r in zip(self.th, self._pk_th.rows):
            o.send(r.tobytes(), stamp_ns)
