"""Rerun's own MCAP reader decodes our bags through the embedded ros2msg schemas."""

from __future__ import annotations

import numpy as np
from rerun.chunk import McapReader

from furl_twin.io.bag import write_run_bag


def test_rerun_reads_the_layout_topics(tmp_path):
    n = 60
    rng = np.random.default_rng(3)
    t = np.arange(n) / 20
    cols = rng.normal(size=(6, n))
    wind = rng.normal(size=(n, 2))
    thrust = rng.normal(size=(n, 3))
    path = tmp_path / "rr.mcap"
    write_run_bag(path, t, wind, *cols, thrust, start_time_ns=10**18)

    info = McapReader(path).info()
    assert info.profile == "ros2" and info.summary_source == "embedded" and info.message_count == 3 * n
    assert {c.topic: c.message_count for c in info.channels} == {"/joint_states": n, "/wind": n, "/rotor/thrust": n}

    got: dict[str, list] = {}
    for chunk in McapReader(path, decoders=["ros2_reflection"]).stream():
        batch = chunk.to_record_batch()
        name = next(c for c in batch.schema.names if c.endswith(":message"))
        times = batch.column("message_log_time").cast("int64").to_pylist()
        msgs = [m[0] for m in batch.column(name).to_pylist()]
        got.setdefault(chunk.entity_path, []).extend(zip(times, msgs))
    stamps = 10**18 + np.rint(t * 1e9).astype(np.int64)
    for topic in ("/joint_states", "/wind", "/rotor/thrust"):
        got[topic].sort(key=lambda x: x[0])
        assert [ts for ts, _ in got[topic]] == stamps.tolist()
    for i, (_, m) in enumerate(got["/joint_states"]):
        assert m["name"] == ["yaw", "furl"]
        assert m["position"] == [cols[0, i], cols[1, i]] and m["effort"] == [cols[4, i], cols[5, i]]
    for i, (_, m) in enumerate(got["/wind"]):
        assert m["header"]["frame_id"] == "world" and [m["vector"]["x"], m["vector"]["y"]] == wind[i].tolist()
    for i, (_, m) in enumerate(got["/rotor/thrust"]):
        assert m["header"]["frame_id"] == "rotor"
        assert [m["wrench"]["force"][a] for a in "xyz"] == thrust[i].tolist()
