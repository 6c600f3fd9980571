"""Rerun: `furl-twin view`, `run --rerun`, RerunStream, read back with rerun.chunk.RrdReader; MCAP in Rerun."""
from __future__ import annotations

import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from furl_twin.cli.main import main
from furl_twin.io.bag import open_bag
from paths import PAPER_CONFIG, SWRT_CONFIG

ROOT = Path(__file__).resolve().parents[1]
PAPER = str(PAPER_CONFIG)
SAMPLE = ROOT / "bags" / "paper_field.mcap"
RERUN = str(Path(sys.executable).parent / "rerun") if (Path(sys.executable).parent / "rerun").exists() else shutil.which("rerun")


def read_rrd(path: Path) -> dict[str, dict[str, list]]:
    """{entity: {column: [value per row]}} of the recording's timed rows (time-sorted); static rows under "_static"."""
    from rerun.chunk import RrdReader

    r = RrdReader(str(path))
    assert r.blueprints(), "the recording carries no blueprint"
    out: dict[str, dict[str, list]] = {}
    for chunk in r.stream():
        d = chunk.to_record_batch().to_pydict()
        e = out.setdefault(chunk.entity_path, {"_static": {}})
        if chunk.is_static:
            e["_static"].update(d)
            continue
        n = chunk.num_rows
        have = len(e.get("time", []))
        for k in set(d) | (set(e) - {"_static"}):
            e.setdefault(k, [None] * have).extend(d.get(k, [None] * n))
    for e in out.values():
        if e.get("time"):
            order = np.argsort([x.value if hasattr(x, "value") else x for x in e["time"]], kind="stable")
            for k in list(e):
                if k != "_static":
                    e[k] = [e[k][i] for i in order]
    return out


def column(e: dict, name: str) -> list:
    """The rows of `name` that have a value."""
    return [v for v in e[name] if v is not None]


def seconds(col) -> np.ndarray:
    return np.array([x.value if hasattr(x, "value") else x for x in col], dtype=np.int64) * 1e-9


def scalars(e: dict) -> np.ndarray:
    return np.array([v[0] for v in column(e, "Scalars:scalars")])


@pytest.fixture(scope="module")
def sample_view(tmp_path_factory):
    out = tmp_path_factory.mktemp("view") / "paper_field.rrd"
    assert main(["view", str(SAMPLE), "--config", PAPER, "-o", str(out)]) == 0
    return out


def test_view_entities_timelines_and_values_match_the_bag(sample_view):
    rec = read_rrd(sample_view)
    b = open_bag(SAMPLE)
    t, pos, vel, _ = b.read_joint_states("/joint_states", ("yaw", "furl", "rotor"))
    tw, vx, vy = b.read_wind("/wind")
    tt, force, _ = b.read_thrust("/rotor/thrust")
    b.close()
    t0 = min(t.min(), tw.min())
    for ent in ("/world/tower", "/world/measured", "/world/measured/tail", "/world/measured/tail/vane",
                "/world/measured/rotor", "/world/measured/thrust", "/world/wind", "/world/measured/wake",
                "/plots/wind/speed", "/plots/wind/direction", "/plots/yaw_error/measured", "/plots/furl/measured",
                "/plots/thrust/measured", "/plots/rotor_speed/measured"):
        assert ent in rec, ent
    furl = rec["/plots/furl/measured"]
    assert np.allclose(seconds(furl["time"]), t - t0, atol=1e-6)
    assert np.allclose(scalars(furl), np.degrees(pos[:, 1]))
    speed = rec["/plots/wind/speed"]
    assert np.allclose(scalars(speed), np.hypot(vx, vy)) and len(speed["time"]) == tw.size
    direction = scalars(rec["/plots/wind/direction"])
    assert np.allclose(direction, np.mod(270.0 - np.degrees(np.arctan2(vy, vx)), 360.0))
    assert np.allclose(scalars(rec["/plots/thrust/measured"]), force[:, 0])
    assert np.allclose(scalars(rec["/plots/rotor_speed/measured"]), vel[:, 2] * 30.0 / math.pi)
    err = scalars(rec["/plots/yaw_error/measured"])
    want = np.degrees(np.mod(pos[:, 0] - np.arctan2(np.interp(t, tw, vy), np.interp(t, tw, vx)) + math.pi, 2 * math.pi) - math.pi)
    assert np.allclose(err, want, atol=1e-6)
    # the nacelle turns on the yaw: quaternion about z by the yaw angle
    q = np.array(column(rec["/world/measured"], "Transform3D:quaternion"))[:, 0, :]
    assert len(q) == t.size
    assert np.allclose(2 * np.arctan2(q[:, 2], q[:, 3]), np.mod(pos[:, 0] + math.pi, 2 * math.pi) - math.pi, atol=1e-5)
    # the tail turns about the furl axis by the furl angle
    qt = np.array(column(rec["/world/measured/tail"], "Transform3D:quaternion"))[:, 0, :]
    assert np.allclose(2 * np.arctan2(np.linalg.norm(qt[:, :3], axis=1), qt[:, 3]), np.abs(pos[:, 1]), atol=1e-5)


def test_wake_region_shows_exactly_while_the_model_has_the_vane_in_it(sample_view, paper_spec):
    from furl_twin.wind.spec import parse_wind_spec
    from furl_twin.sim.runner import run
    from furl_twin.sim.twin import Twin

    rec = read_rrd(sample_view)
    region = rec["/world/measured/wake/region"]
    shown = np.array([len(s) > 0 for s in column(region, "LineStrips3D:strips")])
    when = seconds(region["time"])
    assert shown.any() and (~shown).any()
    assert np.all(shown[1:] != shown[:-1])  # logged only when it changes
    # the physics of the same run: the wake deficit at the vane
    o = run(Twin(paper_spec), parse_wind_spec(f"log:{ROOT / 'bags' / 'field_wind.csv'}"), 600.0, rate_hz=20.0).out
    inside = o.wake_deficit[:, 0] > 0.0
    k = np.searchsorted(when, o.t + 1e-6, side="right") - 1
    drawn = np.where(k >= 0, shown[np.maximum(k, 0)], False)
    assert inside.sum() > 1000 and (~inside).sum() > 100
    assert np.mean(drawn == inside) > 0.995


def test_view_of_a_compare_bag_shows_measured_and_twin(tmp_path):
    bag = ROOT / "bags" / "swrt_edc01.mcap"
    swrt = str(SWRT_CONFIG)
    assert main(["compare", str(bag), "--config", swrt, "--out", str(tmp_path / "c"), "--no-rrd"]) == 0
    assert main(["view", str(tmp_path / "c" / "compare.mcap"), "--config", swrt]) == 0
    rec = read_rrd(tmp_path / "c" / "compare.rrd")
    for name in ("measured", "twin"):
        assert f"/world/{name}/tail" in rec and f"/plots/furl/{name}" in rec and f"/plots/thrust/{name}" in rec
    side = open_bag(tmp_path / "c" / "compare.mcap")
    _, p, _, _ = side.read_joint_states("/twin/joint_states", ("yaw", "furl"))
    side.close()
    assert np.allclose(scalars(rec["/plots/furl/twin"]), np.degrees(p[:, 1]))


def test_view_default_output_next_to_the_bag(tmp_path, capsys):
    bag = tmp_path / "s.mcap"
    shutil.copy(ROOT / "bags" / "swrt_edg01.mcap", bag)
    assert main(["view", str(bag), "--config", str(SWRT_CONFIG)]) == 0
    assert (tmp_path / "s.rrd").stat().st_size > 0 and "wrote" in capsys.readouterr().out
    assert main(["view", str(bag), "-o", str(tmp_path / "x.png")]) == 2


def test_rerun_stream_writes_as_it_goes(tmp_path, paper_spec):
    from furl_twin.io.rerun_export import RerunStream

    values = paper_spec.values
    path = tmp_path / "live.rrd"
    t = np.arange(95) * 0.05
    with RerunStream(values, str(path), batch=10) as rs:
        for k, tk in enumerate(t):
            rs.log(tk, 0.01 * k, 0.02 * k, (8.0, 1.0), thrust=100.0 + k, rotor_speed=30.0)
            if k == 49:
                assert path.stat().st_size > 0  # batches already on disk
    rec = read_rrd(path)
    furl = rec["/plots/furl/twin"]
    assert np.allclose(seconds(furl["time"]), t) and np.allclose(scalars(furl), np.degrees(0.02 * np.arange(95)))
    assert np.allclose(scalars(rec["/plots/thrust/twin"]), 100.0 + np.arange(95))
    assert np.allclose(scalars(rec["/plots/rotor_speed/twin"]), 30.0 * 30.0 / math.pi)
    with pytest.raises(Exception, match="expected 'spawn', 'serve'"):
        RerunStream(values, "nowhere")


def test_run_rerun_writes_a_recording_of_the_run(tmp_path, capsys):
    import json

    out = tmp_path / "run.rrd"
    assert main(["run", "--config", PAPER, "--wind", "constant:9", "--duration", "20", "--rate", "50", "--json",
                 "--rerun", str(out)]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["rerun"] == str(out.resolve())
    rec = read_rrd(out)
    yaw = rec["/plots/yaw/twin"]
    assert len(yaw["time"]) == 1001 and scalars(yaw)[-1] == pytest.approx(s["final"]["yaw_deg"], abs=1e-6)


@pytest.mark.skipif(RERUN is None, reason="rerun CLI not installed")
def test_recorder_mcap_opens_in_rerun_and_decodes_joint_state(tmp_path):
    out = tmp_path / "conv.rrd"
    env = {"XDG_CONFIG_HOME": str(tmp_path), "XDG_DATA_HOME": str(tmp_path), "RERUN_ANALYTICS": "0", "PATH": "/usr/bin:/bin"}
    r = subprocess.run([RERUN, "mcap", "convert", str(SAMPLE), "-o", str(out)], capture_output=True, text=True, env=env,
                       timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    from rerun.chunk import RrdReader

    rows, names = [], None
    for chunk in RrdReader(str(out)).stream():
        if chunk.entity_path == "/joint_states/position":
            d = chunk.to_record_batch().to_pydict()
            rows += [v for v in d.get("Scalars:scalars", []) if v is not None]
            for n in d.get("SeriesLines:names", []):
                names = n or names
    b = open_bag(SAMPLE)
    _, pos, _, _ = b.read_joint_states("/joint_states", ("yaw", "furl", "rotor"))
    b.close()
    assert names == ["yaw", "furl", "rotor"]
    assert len(rows) == pos.shape[0]
    got = np.array(rows)
    assert np.allclose(np.sort(got[:, 1]), np.sort(pos[:, 1]))  # every furl position decoded


def test_view_screenshot_from_a_headless_viewer(tmp_path, capsys):
    png = tmp_path / "shot.png"
    rc = main(["view", str(ROOT / "bags" / "swrt_edc01.mcap"), "--config", str(SWRT_CONFIG),
               "-o", str(tmp_path / "v.rrd"), "--screenshot", str(png), "--at", "8"])
    err = capsys.readouterr().err
    if rc != 0 and "headless viewer failed" in err:
        pytest.skip(f"no graphics adapter for a headless Rerun viewer here: {err.strip()}")
    assert rc == 0, err
    import matplotlib.image as mpimg

    img = mpimg.imread(png)
    assert img.shape[0] >= 600 and img.shape[1] >= 800
    assert float(img[..., :3].std()) > 0.02  # a rendered view, not a blank window
    assert main(["view", str(ROOT / "bags" / "swrt_edc01.mcap"), "--screenshot", str(tmp_path / "x.jpg")]) == 2
