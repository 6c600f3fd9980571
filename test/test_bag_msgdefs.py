"""The bundled message definitions and rosbags' type hashes equal what the installed ROS packages say."""

from __future__ import annotations

import importlib
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from furl_twin.errors import BagError
from furl_twin.io.bag import msgdefs, qos
from furl_twin.io.bag._msgdefs_data import DEFINITIONS
from paths import ROSBAG2

REF = ROSBAG2 / "topics_and_services" / "topics_and_services.mcap"


def _reference_schemas() -> dict[str, str]:
    with REF.open("rb") as f:
        summary = make_reader(f).get_summary()
    return {s.name: s.data.decode() for s in summary.schemas.values()}


def test_bundle_covers_the_layout_types():
    for msgtype in (
        "sensor_msgs/msg/JointState",
        "geometry_msgs/msg/Vector3Stamped",
        "geometry_msgs/msg/WrenchStamped",
        "geometry_msgs/msg/TwistStamped",
        "rosgraph_msgs/msg/Clock",
        "diagnostic_msgs/msg/DiagnosticArray",
        "std_msgs/msg/String",
    ):
        assert msgdefs.is_bundled(msgtype)
    assert set(DEFINITIONS) == set(msgdefs.BUNDLED_TYPES)


@pytest.mark.parametrize("msgtype", msgdefs.BUNDLED_TYPES)
def test_bundle_equals_installed_packages(msgtype):
    assert msgdefs.schema_text(msgtype) == msgdefs.full_text_from_share(msgtype)
    assert msgdefs.type_hash(msgtype) == msgdefs.type_hash_from_share(msgtype)


#: The RIHS01 hashes the project bundled by hand before they came from rosbags' Kilted store.
_BUNDLED_BEFORE = {
    "sensor_msgs/msg/JointState": "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e",
    "geometry_msgs/msg/Vector3Stamped": "RIHS01_d4829622288cbb443886e7ea94ea5671a3b1be6bab4ad04224432a65f7d7887a",
    "geometry_msgs/msg/WrenchStamped": "RIHS01_8dc3deaf06b2ab281f9f9a742a8961c328ca7cec16e3fd6586d3a5c83fa78f77",
    "geometry_msgs/msg/TwistStamped": "RIHS01_5f0fcd4f81d5d06ad9b4c4c63e3ea51b82d6ae4d0558f1d475229b1121db6f64",
    "rosgraph_msgs/msg/Clock": "RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564",
    "diagnostic_msgs/msg/DiagnosticArray": "RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e",
    "std_msgs/msg/String": "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18",
    "rcl_interfaces/msg/Log": "RIHS01_e28ce254ca8abc06abf92773b74602cdbf116ed34fbaf294fb9f81da9f318eac",
}


def test_rosbags_hashes_equal_the_former_bundle():
    assert {t: msgdefs.type_hash(t) for t in msgdefs.BUNDLED_TYPES} == _BUNDLED_BEFORE


def _ros_class(msgtype: str):
    pkg, ns, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.{ns}"), name)


@pytest.mark.ros
def test_hashes_equal_what_a_live_ros_graph_reports():
    """A real rclpy publisher of each type advertises exactly the bundled RIHS01 hash."""
    import rclpy

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        node = rclpy.create_node("furl_twin_hash_probe", context=ctx)
        pubs = {t: node.create_publisher(_ros_class(t), f"/probe{i}", 10) for i, t in enumerate(msgdefs.BUNDLED_TYPES)}
        for i, msgtype in enumerate(pubs):
            infos = []
            deadline = time.monotonic() + 10.0
            while not infos and time.monotonic() < deadline:
                infos = node.get_publishers_info_by_topic(f"/probe{i}")
                time.sleep(0.02)
            assert infos, f"no publisher info for {msgtype}"
            assert str(infos[0].topic_type_hash) == msgdefs.type_hash(msgtype)
            # what rosbag2 records as the offer of a default publisher is the writer's default QoS
            assert qos.from_rclpy(infos[0].qos_profile) == qos.profile()
        node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)


@pytest.mark.parametrize("msgtype", ["rcl_interfaces/msg/Log", "rcl_interfaces/msg/ParameterEvent"])
def test_builder_reproduces_rosbag2_schema_records(msgtype):
    """Built from the installed .msg files, the text is byte-identical to what rosbag2 itself wrote."""
    assert msgdefs.full_text_from_share(msgtype) == _reference_schemas()[msgtype]


def test_log_hash_matches_rosbag2_channel():
    with REF.open("rb") as f:
        summary = make_reader(f).get_summary()
    rosout = next(c for c in summary.channels.values() if c.topic == "/rosout")
    assert rosout.metadata["topic_type_hash"] == msgdefs.type_hash("rcl_interfaces/msg/Log")


@pytest.mark.parametrize("msgtype", msgdefs.BUNDLED_TYPES)
def test_hash_recomputed_by_rosbags_from_the_text(msgtype):
    """rosbags computes RIHS01 itself from the schema text: it must land on the bundled hash."""
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(msgdefs.schema_text(msgtype), msgtype))
    assert store.hash_rihs01(msgtype) == msgdefs.type_hash(msgtype)


def test_qos_from_an_rclpy_profile():
    from rclpy.qos import qos_profile_sensor_data

    p = qos.from_rclpy(qos_profile_sensor_data)
    assert (p["history"], p["depth"], p["reliability"], p["durability"]) == ("keep_last", 5, "best_effort", "volatile")
    assert p["deadline"] == {"sec": 0, "nsec": 0} and p["liveliness"] == "system_default"
    with pytest.raises(BagError, match="not a QoS profile"):
        qos.from_rclpy(object())


def test_unknown_type_is_a_bag_error():
    with pytest.raises(BagError, match="no bundled definition"):
        msgdefs.schema_text("nav_msgs/msg/Odometry")
    with pytest.raises(BagError, match="no bundled definition"):
        msgdefs.type_hash("nav_msgs/msg/Odometry")
    with pytest.raises(BagError):
        msgdefs.full_text_from_share("no_such_pkg/msg/Thing")


def test_writing_a_bag_imports_no_ros(tmp_path):
    code = (
        "import sys, numpy as np\n"
        "from furl_twin.io.bag import write_run_bag, open_bag\n"
        "t = np.arange(10) * 0.1; z = np.zeros(10)\n"
        f"write_run_bag({str(tmp_path / 'a.mcap')!r}, t, np.zeros((10, 2)), z, z, z, z, z, z, np.zeros((10, 3)))\n"
        f"open_bag({str(tmp_path / 'a.mcap')!r}).read_joint_states()\n"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rosidl_runtime_py', 'sensor_msgs',"
        " 'geometry_msgs', 'std_msgs', 'builtin_interfaces', 'rpyutils')]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=Path(__file__).resolve().parents[1], timeout=60)
