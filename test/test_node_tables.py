"""Each node's parameters and the command-line arguments that set them are one table
(`furl_twin.ros.params.Table`): `furl-twin sim`, `wind`, `record` and `up` make their node
parameters from it, with the names and values the commands always gave."""
from __future__ import annotations

import pytest

pytest.importorskip("rclpy")

from furl_twin.cli.main import build_parser  # noqa: E402
from furl_twin.ros import recorder, sim_node, wind_node  # noqa: E402

PAPER = "config/paper.yaml"


def given(table, argv, **kw):
    return {p.name: p.value for p in table.overrides(build_parser().parse_args(argv), **kw)}


def test_every_flag_is_an_argument_of_its_commands():
    parser = build_parser()
    for table, cmd in ((sim_node.NODE_PARAMS, "sim"), (wind_node.NODE_PARAMS, "wind"), (recorder.NODE_PARAMS, "record")):
        dests = set(vars(parser.parse_args([cmd])))
        assert set(f.dest for f in table.flags.values()) <= dests, cmd
        assert set(table.flags) <= set(table) | {"use_sim_time"}, cmd


def test_sim_flags():
    got = given(sim_node.NODE_PARAMS, ["sim", "--config", PAPER, "--wind", "constant:9", "--rate", "250", "--fast",
                                       "--duration", "5", "--fleet", "3", "--fleet-offset", "0.5"])
    assert got.pop("config").endswith("/config/paper.yaml")
    assert got == {"wind_spec": "constant:9", "rate_hz": 250.0, "mode": "fast", "duration_s": 5.0, "fleet": 3,
                   "fleet_offset_s": 0.5}
    assert given(sim_node.NODE_PARAMS, ["sim"]) == {}
    assert "wind_spec" not in given(sim_node.NODE_PARAMS, ["up", "--wind", "constant:9"], skip=("wind_spec",))


def test_wind_flags():
    got = given(wind_node.NODE_PARAMS, ["wind", "--wind", "constant:9", "--from", "600", "--to", "900", "--rate", "20",
                                        "--loop", "--time-offset", "0", "--sim-time", "--fleet", "2"])
    assert got == {"spec": "constant:9", "from": "600", "to": "900", "rate_hz": 20.0, "loop": True,
                   "time_offset_s": 0.0, "use_sim_time": True, "fleet": 2}
    assert given(wind_node.NODE_PARAMS, ["wind"]) == {"spec": "sine:12,3,50"}


def test_record_flags(tmp_path):
    got = given(recorder.NODE_PARAMS, ["record", "-o", str(tmp_path / "a.mcap"), "--topics", "/wind", "/clock",
                                       "--split-size", "5", "--sim-time"])
    assert got == {"path": str(tmp_path / "a.mcap"), "topics": ["/wind", "/clock"], "split_size_mb": 5.0,
                   "use_sim_time": True}
