"""The bag layout is declared once (furl_twin.io.bag.layout) and the readers, writers and nodes take it from there."""
from __future__ import annotations

import inspect
import subprocess
import sys

import numpy as np

from furl_twin.io.bag import layout as L
from furl_twin.io.bag.reader import Bag


def test_the_declared_layout_is_the_documented_one():
    assert L.TOPIC_TYPES == {"/joint_states": "sensor_msgs/msg/JointState",
                             "/wind": "geometry_msgs/msg/Vector3Stamped",
                             "/rotor/thrust": "geometry_msgs/msg/WrenchStamped"}
    assert L.JOINTS == ("yaw", "furl", "rotor") and L.MEASURED_JOINTS == ("yaw", "furl")
    assert (L.WIND_FRAME, L.THRUST_FRAME) == ("world", "rotor")
    assert L.relative(L.THRUST) == "rotor/thrust"
    assert L.twin_topic(L.JOINT_STATES) == "/twin/joint_states"


def test_reader_defaults_and_node_names_come_from_the_layout():
    from furl_twin.ros import messages as M
    from furl_twin.ros.recorder import TWIN_TOPICS

    sig = inspect.signature(Bag.read_joint_states).parameters
    assert sig["topic"].default == L.JOINT_STATES and tuple(sig["joints"].default) == L.MEASURED_JOINTS
    assert inspect.signature(Bag.read_wind3).parameters["topic"].default == L.WIND
    assert inspect.signature(Bag.read_thrust).parameters["topic"].default == L.THRUST
    assert M.JOINT_NAMES == L.JOINTS and M.JOINT_STATE == L.JOINT_STATE_TYPE
    for topic in L.TOPIC_TYPES:
        assert TWIN_TOPICS.match(topic) and TWIN_TOPICS.match("/turbine_007" + topic)
        assert not TWIN_TOPICS.match(L.twin_topic(topic))


def test_output_rows_fill_the_fields_named_in_the_layout():
    from furl_twin.sim.twin import OUT_NAMES

    data = np.arange(2.0 * len(OUT_NAMES)).reshape(2, len(OUT_NAMES))
    pos, vel, eff = L.joint_state_values(data)
    assert pos[1].tolist() == [data[1, OUT_NAMES.index(n)] for n in L.POSITION]
    assert vel[0].tolist() == [data[0, OUT_NAMES.index(n)] for n in L.VELOCITY]
    assert eff[0].tolist() == [data[0, OUT_NAMES.index(n)] for n in L.EFFORT]
    force, torque = L.wrench_values(data, np.eye(3))
    assert force[0].tolist() == [data[0, OUT_NAMES.index(n)] for n in L.FORCE]
    assert torque[1].tolist() == [data[1, OUT_NAMES.index(L.TORQUE_X)], 0.0, 0.0]


def test_reading_bags_does_not_load_the_simulator():
    code = "import sys, furl_twin.io.bag; print(any(m.startswith('furl_twin.sim') for m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
