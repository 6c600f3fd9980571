"""`furl-twin compare` on bags: the JSON contract, every storage form, wind types, defects, errors."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from furl_twin.analysis import compare as C
from furl_twin.analysis.trace import MeasuredTrace
from furl_twin.cli.main import main
from furl_twin.io.bag import BagWriter, cdr, open_bag
from paths import PAPER_CONFIG, ROSBAG2

PAPER = str(PAPER_CONFIG)
REF = ROSBAG2
JOINT_KEYS = {"rmse_deg", "bias_deg", "max_abs_deg", "corr", "lag_s"}
START_NS = 1_700_000_000_000_000_000
EXACT_DEG = 1e-3  # epoch stamps read as float seconds carry ~0.2 µs: a replay is exact to ~1e-4 deg


@pytest.fixture(scope="module")
def run_bag(tmp_path_factory):
    """A twin run of the paper turbine through furl-twin run (furls and returns several times)."""
    d = tmp_path_factory.mktemp("run")
    bag = d / "run.mcap"
    assert main(["run", "--config", PAPER, "--wind", "sine:13,6,40,250", "--duration", "120", "--rate", "20",
                 "--out", str(bag)]) == 0
    return bag


def _arrays(bag: Path) -> dict:
    b = open_bag(bag)
    t, pos, vel, eff = b.read_joint_states("/joint_states", ("yaw", "furl", "rotor"))
    tw, vx, vy = b.read_wind("/wind")
    tt, force, _ = b.read_thrust("/rotor/thrust")
    b.close()
    return dict(t=t, pos=pos, vel=vel, eff=eff, wind=np.column_stack([vx, vy]), force=force)


def _write(path: Path, a: dict, *, keep=None, order=None, wind_keep=None, twist=False, split_s=None, nan_yaw=(),
           repeat=(), zero_stamps=False) -> Path:
    """Rewrite a run bag's arrays with defects: dropped samples, permuted stamps, NaNs, repeats."""
    n = a["t"].size
    idx = np.arange(n) if keep is None else np.flatnonzero(keep)
    if order is not None:
        idx = idx[order]
    idx = np.concatenate([idx, np.asarray(repeat, dtype=int)]) if len(repeat) else idx
    stamps = START_NS + np.rint(a["t"] * 1e9).astype(np.int64)
    log_stamps = stamps.copy()
    if zero_stamps:
        stamps = np.zeros_like(stamps)
    pos = a["pos"].copy()
    pos[list(nan_yaw), 0] = np.nan
    js = cdr.joint_state_rows(stamps[idx], ["yaw", "furl", "rotor"], pos[idx], a["vel"][idx], a["eff"][idx])
    widx = np.arange(n) if wind_keep is None else np.flatnonzero(wind_keep)
    w3 = np.column_stack([a["wind"][widx], np.zeros(widx.size)])
    if twist:
        wr = cdr.twist_stamped_rows(stamps[widx], w3, None, "world")
        wtype = "geometry_msgs/msg/TwistStamped"
    else:
        wr = cdr.vector3_stamped_rows(stamps[widx], w3, "world")
        wtype = "geometry_msgs/msg/Vector3Stamped"
    log = START_NS + np.arange(idx.size, dtype=np.int64) * 50_000_000  # log order = arrival order
    if zero_stamps:
        log = log_stamps[idx]
    opts = {"split_duration_s": split_s} if split_s else {}
    with BagWriter(path, **opts) as w:
        w.add_topic("/joint_states", "sensor_msgs/msg/JointState")
        w.add_topic("/wind", wtype)
        w.write_rows(["/joint_states"], log, [js])
        w.write_rows(["/wind"], log_stamps[widx], [wr])
    return path


def _compare(bag, paper_spec, **kw):
    m = MeasuredTrace.from_bag(bag, **kw)
    return m, C.compare(m, paper_spec)


def test_cli_json_keys_and_an_exact_replay_of_a_twin_bag(run_bag, tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", str(run_bag), "--config", PAPER, "--out", str(out), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert {"yaw", "furl", "n_samples", "duration_s", "events"} <= set(s)
    for j in ("yaw", "furl"):
        assert set(s[j]) == JOINT_KEYS
        assert s[j]["rmse_deg"] < 1e-6 and abs(s[j]["bias_deg"]) < 1e-6 and s[j]["max_abs_deg"] < 1e-5
        assert s[j]["corr"] > 0.999999 and abs(s[j]["lag_s"]) < 1e-6
    assert s["n_samples"] == 2401 and s["duration_s"] == pytest.approx(120.0)
    e = s["events"]
    assert e["measured"] >= 3 and e["matched"] == e["measured"] == e["twin"] and e["missed"] == e["extra"] == 0
    assert e["onset_error_s"]["max_abs"] < 1e-6
    h = s["hysteresis"]
    assert h["measured"]["v_enter_mps"] > h["measured"]["v_exit_mps"]  # furls higher than it returns
    for f in ("report.md", "compare_traces.png", "compare_hysteresis.png", "compare_xcorr.png", "compare.mcap",
              "compare.rrd", "compare.json"):
        assert (out / f).stat().st_size > 0, f
    md = (out / "report.md").read_text()
    assert "![Traces](compare_traces.png)" in md and "| yaw |" in md
    side = open_bag(out / "compare.mcap")
    assert set(side.topics()) >= {"/joint_states", "/twin/joint_states", "/wind", "/twin/rotor/thrust", "/rotor/thrust"}
    t1, p1, _, _ = side.read_joint_states("/joint_states", ("yaw", "furl"))
    t2, p2, _, _ = side.read_joint_states("/twin/joint_states", ("yaw", "furl"))
    assert np.array_equal(t1, t2) and np.allclose(p1, p2, atol=1e-9)


def test_text_output_and_default_folder_next_to_the_bag(run_bag, capsys):
    assert main(["compare", str(run_bag), "--config", PAPER, "--no-rrd", "--no-bag"]) == 0
    text = capsys.readouterr().out
    assert "yaw : RMSE" in text and "report:" in text
    assert (run_bag.parent / "run_compare" / "report.md").exists()


@pytest.mark.parametrize("form", ["topics_and_services/topics_and_services.mcap",
                                  "topics_and_services/topics_and_services.db3", "talker"])
@pytest.mark.parametrize("command", ["compare", "view", "calibrate"])
def test_reference_rosbag2_forms_open_and_the_missing_topic_is_named(form, command, tmp_path, capsys):
    path = REF / form
    extra = {"compare": ["--config", PAPER, "--out", str(tmp_path)], "view": ["-o", str(tmp_path / "v.rrd")],
             "calibrate": ["--config", PAPER, "--params", "a", "-o", str(tmp_path / "c.yaml")]}[command]
    assert main([command, str(path), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    assert "has no topic /joint_states" in err and "/rosout [rcl_interfaces/msg/Log]" in err
    if form == "talker":
        assert "/topic [std_msgs/msg/String]" in err


def test_bag_directory_split_bag_and_sqlite3_give_the_same_comparison(run_bag, paper_spec, tmp_path):
    a = _arrays(run_bag)
    base = _compare(_write(tmp_path / "bare.mcap", a), paper_spec)[1].summary
    folder = _write(tmp_path / "folder", a)
    split = _write(tmp_path / "split", a, split_s=30.0)
    assert (folder / "metadata.yaml").exists() and len(list(split.glob("*.mcap"))) >= 4
    db3 = tmp_path / "sqlite"
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    src = open_bag(tmp_path / "bare.mcap")
    with Writer(db3, version=8, storage_plugin=StoragePlugin.SQLITE3) as w:
        for topic, msgtype in src.topics().items():
            conn = w.add_connection(topic, msgtype, typestore=ts)
            for log, data in src.raw(topic):
                w.write(conn, log, data)
    src.close()
    assert list(db3.glob("*.db3"))
    for bag in (folder, split, db3, next(db3.glob("*.db3"))):
        s = _compare(bag, paper_spec)[1].summary
        assert s["n_samples"] == base["n_samples"], bag
        for j in ("yaw", "furl"):
            assert s[j]["rmse_deg"] == pytest.approx(base[j]["rmse_deg"], abs=1e-9), bag


def test_twist_stamped_wind_reads_like_vector3_stamped(run_bag, paper_spec, tmp_path):
    a = _arrays(run_bag)
    m, c = _compare(_write(tmp_path / "twist.mcap", a, twist=True), paper_spec)
    assert c.summary["yaw"]["rmse_deg"] < EXACT_DEG and np.allclose(m.wind_xy, a["wind"])


def test_defects_are_counted_and_gaps_split_the_record(run_bag, paper_spec, tmp_path):
    a = _arrays(run_bag)
    t = a["t"]
    n = t.size
    keep = ~((t > 40.0) & (t < 45.0))  # a 5 s hole in the joint states
    wind_keep = ~((t > 80.0) & (t < 83.0))  # a 3 s hole in the wind
    kept = np.flatnonzero(keep)
    order = np.arange(kept.size)
    for i in (100, 500, 1500):  # three pairs arrive swapped: their stamps run backwards
        order[i], order[i + 1] = order[i + 1], order[i]
    bag = _write(tmp_path / "defects.mcap", a, keep=keep, order=order, wind_keep=wind_keep, nan_yaw=(300, 301, 1200),
                 repeat=(2000,))
    m, c = _compare(bag, paper_spec)
    q = c.summary["data"]["joints"]
    assert q["messages"] == kept.size + 1
    assert q["out_of_order"] == 3 + 1  # the three swaps and the repeated message sent at the end
    assert q["duplicates"] == 1 and q["missing_values"] == 3
    assert q["missing_samples"] == 3  # samples 300-301: a hole of two, 1200: a hole of one (bridged, not gaps)
    assert [tuple(round(x, 2) for x in g) for g in q["gaps"]] == [(40.0, 45.0)]
    assert [tuple(round(x, 2) for x in g) for g in c.summary["data"]["wind"]["gaps"]] == [(80.0, 83.0)]
    segs = c.summary["segments"]
    assert len(segs) == 3 and segs[0][1] == pytest.approx(40.0) and segs[1][0] == pytest.approx(45.0)
    assert segs[1][1] <= 80.0 and segs[2][0] >= 83.0
    compared = m.t[c.run.idx]
    assert not np.any((compared > 40.0) & (compared < 45.0)) and not np.any((compared > 80.0) & (compared < 83.0))
    # the twin restarts from the measured state after each gap: still an exact replay
    assert c.summary["yaw"]["rmse_deg"] < EXACT_DEG and c.summary["furl"]["rmse_deg"] < EXACT_DEG
    assert c.summary["n_samples"] < n


def test_unset_header_stamps_fall_back_to_log_times(run_bag, paper_spec, tmp_path):
    a = _arrays(run_bag)
    m, c = _compare(_write(tmp_path / "nostamp.mcap", a, zero_stamps=True), paper_spec)
    assert c.summary["data"]["joints"]["time_source"] == "log" and c.summary["data"]["wind"]["time_source"] == "log"
    assert c.summary["yaw"]["rmse_deg"] < EXACT_DEG and c.summary["n_samples"] == a["t"].size


def test_missing_joint_is_named_with_the_joints_present(run_bag, tmp_path, capsys):
    assert main(["compare", str(run_bag), "--config", PAPER, "--yaw-joint", "nacelle_yaw", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "no joint nacelle_yaw" in err and "yaw, furl, rotor" in err


def test_wind_topic_option_and_its_missing_topic_message(run_bag, tmp_path, capsys):
    assert main(["compare", str(run_bag), "--config", PAPER, "--wind-topic", "/anemometer", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "has no topic /anemometer" in err and "/wind [geometry_msgs/msg/Vector3Stamped]" in err


def test_a_bag_without_overlap_is_refused(run_bag, tmp_path, capsys):
    a = _arrays(run_bag)
    keep = a["t"] < 30.0
    bag = _write(tmp_path / "apart.mcap", a, keep=keep, wind_keep=~keep)
    assert main(["compare", str(bag), "--config", PAPER, "--out", str(tmp_path / "o")]) == 2
    assert "no stretch of at least" in capsys.readouterr().err


def test_furl_thresholds_options(run_bag, tmp_path, capsys):
    assert main(["compare", str(run_bag), "--config", PAPER, "--out", str(tmp_path), "--json", "--no-rrd", "--no-bag",
                 "--furl-on-deg", "50", "--furl-off-deg", "40"]) == 0
    e = json.loads(capsys.readouterr().out)["events"]
    assert e["threshold_on_deg"] == 50 and e["threshold_off_deg"] == 40
    assert main(["compare", str(run_bag), "--config", PAPER, "--out", str(tmp_path), "--force", "--furl-on-deg", "30",
                 "--furl-off-deg", "35"]) == 2
    assert "must be below the onset threshold" in capsys.readouterr().err
    assert math.isfinite(e["threshold_on_deg"])


@pytest.mark.parametrize("what, expected", [
    ("wind", "wind 1e+06 m/s at t = "),
    ("yaw", "yaw 1e+300 rad at t = "),
])
def test_a_bag_of_impossible_values_is_refused_not_scored_null(run_bag, tmp_path, capsys, what, expected):
    """A 1e6 m/s wind or a 1e300 rad position used to give exit 0 with every metric null."""
    a = _arrays(run_bag)
    if what == "wind":
        a["wind"] = a["wind"].copy()
        a["wind"][10:, 0] = 1e6
    else:
        a["pos"] = a["pos"].copy()
        a["pos"][10:, 0] = 1e300
    bag = _write(tmp_path / "absurd.mcap", a)
    assert main(["compare", str(bag), "--config", PAPER, "--out", str(tmp_path / "o"), "--json"]) == 2
    err = capsys.readouterr().err.strip()
    assert expected in err and "a record may hold" in err and "\n" not in err and "Traceback" not in err


def test_compare_never_writes_over_its_own_input(run_bag, tmp_path, capsys):
    """`compare D/compare.mcap --out D --force` used to overwrite the bag it was reading."""
    d = tmp_path / "D"
    assert main(["compare", str(run_bag), "--config", PAPER, "--out", str(d), "--no-rrd"]) == 0
    capsys.readouterr()
    before = (d / "compare.mcap").read_bytes()
    assert main(["compare", str(d / "compare.mcap"), "--config", PAPER, "--out", str(d), "--force"]) == 2
    err = capsys.readouterr().err
    assert "would overwrite the input" in err and "\n" not in err.strip()
    assert (d / "compare.mcap").read_bytes() == before


def test_compare_scores_thrust_and_rotor_speed_and_names_the_channel(run_bag, tmp_path, capsys):
    assert main(["compare", str(run_bag), "--config", PAPER, "--out", str(tmp_path / "o"), "--json", "--no-rrd",
                 "--no-bag"]) == 0
    s = json.loads(capsys.readouterr().out)
    th, rs = s["thrust"], s["rotor_speed"]
    assert th["channel"] == "/rotor/thrust force x" and th["measured_mean_n"] > 50.0
    assert th["rmse_n"] < 1e-3 * th["measured_mean_n"] and th["corr"] > 0.999  # the twin against its own run
    assert rs["measured_mean_rpm"] > 100.0 and rs["rmse_rpm"] < 1e-3 * rs["measured_mean_rpm"]
    report = (tmp_path / "o" / "report.md").read_text()
    assert "| thrust [N] |" in report and "| rotor speed [rpm] |" in report
    assert "Measured thrust: /rotor/thrust force x" in report


def test_an_openfast_output_is_scored_on_its_aerodynamic_thrust():
    """RotThrust includes the rotor's weight along the tilted shaft; RtAeroFxh is AeroDyn's own force."""
    from furl_twin.io.openfast import read_output
    from paths import SWRT

    outb = SWRT / "SWRT_YFree_VS_EDC01" / "SWRT_YFree_VS_EDC01.outb"
    m = MeasuredTrace.from_openfast(outb)
    raw = read_output(outb)
    assert m.thrust_channel == "RtAeroFxh" and m.thrust[:, 0] == pytest.approx(raw.si("RtAeroFxh", "force"))
    assert abs(np.mean(raw.si("RotThrust", "force")) - np.mean(m.thrust[:, 0])) > 50.0
