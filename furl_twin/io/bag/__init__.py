"""Bags: rosbag2-compatible MCAP writing without ROS, and reading of every rosbag2 storage form.

- :class:`BagWriter` / :func:`write_run_bag` write (see :mod:`furl_twin.io.bag.writer`);
- :func:`open_bag` reads ``.mcap``, ``.db3``, bag directories and split bags into numpy arrays;
- :func:`recover` repairs a bag whose writer was killed;
- :mod:`~furl_twin.io.bag.cdr` encodes/decodes the project's message types (rosbags for single
  messages, a numpy row packer for trajectories),
  :mod:`~furl_twin.io.bag.msgdefs` holds their rosbag2 definitions and type hashes (rosbags),
  :mod:`~furl_twin.io.bag.qos` their offered-QoS text.

Topic layout (declared in :mod:`~furl_twin.io.bag.layout`): ``/joint_states``
(sensor_msgs/msg/JointState, joints ``yaw``, ``furl``, optional ``rotor``), ``/wind``
(geometry_msgs/msg/Vector3Stamped, ENU m/s, frame ``world``; readers also take TwistStamped) and
``/rotor/thrust`` (geometry_msgs/msg/WrenchStamped, frame ``rotor``).
"""

from furl_twin.io.bag.qos import DEFAULT_QOS_YAML
from furl_twin.io.bag.reader import Bag, open_bag
from furl_twin.io.bag.recover import RecoveryReport, is_complete_mcap, recover
from furl_twin.io.bag.layout import JOINT_STATES, THRUST, WIND
from furl_twin.io.bag.writer import BagWriter, write_run_bag

__all__ = [
    "DEFAULT_QOS_YAML",
    "JOINT_STATES",
    "THRUST",
    "WIND",
    "Bag",
    "BagWriter",
    "RecoveryReport",
    "is_complete_mcap",
    "open_bag",
    "recover",
    "write_run_bag",
]
