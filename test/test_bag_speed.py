"""One hour at 50 Hz written and read back exactly; raw messages one at a time (their speed: bench/bench_io.py)."""

from __future__ import annotations

import numpy as np

from furl_twin.io.bag import BagWriter, open_bag, write_run_bag
from furl_twin.io.bag import cdr

N = 3600 * 50


def test_one_hour_at_50_hz(tmp_path):
    rng = np.random.default_rng(0)
    t = np.arange(N) / 50
    cols = rng.normal(size=(8, N))
    path = tmp_path / "hour.mcap"
    write_run_bag(path, t, rng.normal(size=(N, 2)), *cols[:6], rng.normal(size=(N, 3)),
                  rotor_angle=cols[6], rotor_speed=cols[7], start_time_ns=1_700_000_000 * 10**9)
    with open_bag(path) as b:
        tj, pos, vel, eff = b.read_joint_states()
        tw, vx, vy = b.read_wind()
    assert len(tj) == len(tw) == N
    assert np.array_equal(pos, cols[:2].T) and np.array_equal(vel, cols[2:4].T) and np.array_equal(eff, cols[4:6].T)
    assert np.array_equal(tj, tw) and tj[0] == 1_700_000_000 and tj[-1] == 1_700_000_000 + (N - 1) / 50


def test_recorder_path_per_message(tmp_path):
    """The ROS recorder hands raw CDR one message at a time; every one is in the bag."""
    raw = cdr.encode("sensor_msgs/msg/JointState", {"header": cdr.header_of(0), "name": ["yaw", "furl"],
                                                    "position": [1, 2], "velocity": [3, 4], "effort": [5, 6]})
    n = 50_000
    with BagWriter(tmp_path / "rec.mcap") as w:
        w.add_topic("/joint_states", "sensor_msgs/msg/JointState")
        for i in range(n):
            w.write_raw("/joint_states", raw, i * 20_000_000)
    with open_bag(tmp_path / "rec.mcap") as b:
        assert b.message_count("/joint_states") == n
