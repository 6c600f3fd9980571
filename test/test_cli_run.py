"""`furl-twin run`: the JSON contract, the bag (read back by rosbags) and the CSV."""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

ROOT = Path(__file__).resolve().parents[1]


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "furl_twin", "run", *args], capture_output=True, text=True, cwd=ROOT)


@pytest.mark.slow
def test_json_bag_and_csv(tmp_path):
    bag, csv = tmp_path / "r.mcap", tmp_path / "r.csv"
    r = _run("--wind", "constant:14,250", "--duration", "60", "--out", str(bag), "--csv", str(csv), "--json")
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    for k in ("sim_time_s", "wall_time_s", "realtime_factor", "max_furl_deg", "max_abs_yaw_error_deg"):
        assert isinstance(s[k], float)
    assert set(s["final"]) >= {"yaw_deg", "furl_deg", "yaw_error_deg"}
    assert s["sim_time_s"] == 60.0 and s["max_furl_deg"] > 20.0  # 14 m/s furls the paper turbine
    heading = math.degrees(math.atan2(math.sin(math.radians(270 - 250)), math.cos(math.radians(270 - 250))))
    assert abs(s["final"]["yaw_deg"] - s["final"]["yaw_error_deg"] - heading) < 1e-6
    with AnyReader([bag]) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        assert topics == {"/joint_states": "sensor_msgs/msg/JointState", "/wind": "geometry_msgs/msg/Vector3Stamped",
                          "/rotor/thrust": "geometry_msgs/msg/WrenchStamped"}
        joints = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()
                  if c.topic == "/joint_states"]
    assert len(joints) == 6001 and list(joints[0].name) == ["yaw", "furl", "rotor"]
    data = np.genfromtxt(csv, delimiter=",", names=True)
    assert data.size == 6001
    np.testing.assert_allclose(np.degrees(joints[-1].position[1]), data["furl_deg"][-1], atol=1e-6)
    assert abs(data["furl_deg"][-1] - s["final"]["furl_deg"]) < 1e-6
    again = _run("--duration", "1", "--out", str(bag))
    assert again.returncode == 2 and "refusing to overwrite" in again.stderr and again.stderr.count("\n") == 1
    assert bag.stat().st_size > 0


def test_force_start_time_and_symlinks(tmp_path):
    bag = tmp_path / "r.mcap"
    assert _run("--duration", "1", "--out", str(bag)).returncode == 0
    r = _run("--duration", "2", "--out", str(bag), "--force", "--start-time", "2024-03-14T10:00:00Z", "--json")
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert isinstance(s["compile_time_s"], float) and s["compile_time_s"] >= 0.0
    with AnyReader([bag]) as reader:
        stamps = [m.header.stamp.sec for m in (reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()
                                                if c.topic == "/joint_states")]
    assert len(stamps) == 201 and stamps[0] == 1710410400  # 2024-03-14 10:00:00 UTC, replaced by --force
    link = tmp_path / "link.mcap"
    link.symlink_to(tmp_path / "elsewhere.mcap")
    r = _run("--duration", "1", "--out", str(link), "--force")
    assert r.returncode == 2 and "symbolic link" in r.stderr and not (tmp_path / "elsewhere.mcap").exists()
    r = _run("--duration", "1", "--out", str(tmp_path / "x.mcap"), "--start-time", "yesterday")
    assert r.returncode == 2 and "ISO 8601" in r.stderr and "Traceback" not in r.stderr


def test_bench_gives_wall_and_cpu_factors_for_every_case():
    r = subprocess.run([sys.executable, "-m", "furl_twin", "bench", "--duration", "20", "--batch", "4", "--repeat", "1",
                        "--json"], capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)
    assert [s["config"] for s in res["single"]] == ["paper.yaml", "swrt.yaml", "swrt.yaml rotor_aero=cos2", "swrt.yaml"]
    assert "linear field" in res["single"][3]["wind"]  # the SWRT in a wind that varies across its rotor
    for s in res["single"]:
        assert s["sim_time_s"] == 20.0 and 0.0 < s["cpu_time_s"]
        assert s["realtime_factor"] == pytest.approx(20.0 / s["wall_time_s"])
        assert s["cpu_realtime_factor"] == pytest.approx(20.0 / s["cpu_time_s"])
    assert res["batch"] == res["batches"][0]
    assert [b["config"] for b in res["batches"]] == ["paper.yaml", "swrt.yaml"]
    for b, target in zip(res["batches"], (50_000.0, 25_000.0)):
        assert b["turbines"] == 4 and b["twin_seconds_per_wall_second"] == pytest.approx(4 * 60.0 / b["wall_time_s"])
        assert b["twin_seconds_per_cpu_second"] == pytest.approx(4 * 60.0 / b["cpu_time_s"])
        # the batch against its single twin of the same config and wind, from the same run
        assert b["ratio_to_single"] == pytest.approx(b["twin_seconds_per_wall_second"] / b["single_realtime_factor"])
        assert b["target_twin_seconds_per_wall_second"] == target
        assert b["met"] == (b["twin_seconds_per_wall_second"] >= target)
