"""The wind as a field (issue 21): .wnd shear columns as InflowWind applies them, TurbSim .bts fields
read strictly and sampled as InflowWind's grid, the generated IEC field, shear for any spec, compare --wind."""
import json
import math
import struct
import subprocess
import sys

import numpy as np
import pytest
from paths import REPO

from furl_twin.errors import WindError
from furl_twin.wind.spec import parse_wind_spec
from furl_twin.wind.windlog import load_wind_log

FF = REPO / "reference" / "swrt" / "openfast_v5_fullfield"


def _wnd(tmp_path, rows, name="w.wnd"):
    p = tmp_path / name
    p.write_text("! t V dir Vz HShr VShr VLin Gust Upflow\n" + "\n".join(" ".join(f"{x:g}" for x in r) for r in rows) + "\n")
    return p


def test_wnd_shear_columns_match_inflowwind_by_hand(tmp_path):
    # V 10, δ 20°, Vz 0.5, H 0.3, α 0.2, L_v 0.1, gust 1, upflow 5°; RefHt 30, RefLength 6
    row = [0.0, 10.0, 20.0, 0.5, 0.3, 0.2, 0.1, 1.0, 5.0]
    p = _wnd(tmp_path, [row, [100.0] + row[1:]])
    src = parse_wind_spec(f"log:{p}?refht=30&reflength=6")
    assert src.spatial
    pts = np.array([[1.0, 2.0, 33.0], [0.0, 0.0, 30.0], [-2.0, 3.0, 25.0]])
    got = src.velocity_at([50.0], pts)[0]
    d, b = math.radians(20.0), math.radians(5.0)
    for (x, y, z), g in zip(pts, got):
        v1 = 10.0 * ((z / 30.0) ** 0.2 + (0.3 * (y * math.cos(d) + x * math.sin(d)) + 0.1 * (z - 30.0)) / 6.0) + 1.0
        v1r = math.cos(b) * v1 - math.sin(b) * 0.5
        w = math.sin(b) * v1 + math.cos(b) * 0.5
        assert g == pytest.approx([v1r * math.cos(d), -v1r * math.sin(d), w], abs=1e-12)
    assert np.array_equal(got[1], src.velocity3([50.0])[0])  # the hub point is the hub wind
    lf = src.linear_field([50.0], (0.0, 0.0, 30.0), 3.0)[0]
    h = 1e-5
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        num = (src.velocity_at([50.0], [[0, 0, 30.0] + e])[0, 0] - src.velocity_at([50.0], [[0, 0, 30.0] - e])[0, 0]) / (2 * h)
        assert lf[3 + 3 * k:6 + 3 * k] == pytest.approx(num, rel=1e-6, abs=1e-9)


def test_wnd_refs_from_the_companion_and_hub_unchanged():
    src = load_wind_log(FF / "SHEAR17.wnd")
    assert (src.ref_height_m, src.ref_length_m) == (34.6189, 5.8)
    t = np.array([50.0])  # horizontal shear +0.3: faster towards +y (north)
    hub = src.velocity_at(t, [[0.0, 0.0, 34.6189]])[0, 0]
    north = src.velocity_at(t, [[0.0, 2.9, 34.6189]])[0, 0]
    assert north[0] == pytest.approx(hub[0] * (1 + 0.3 * 2.9 / 5.8), rel=1e-9)
    nosh = load_wind_log(FF / "HUB16A.wnd")  # power law only: spatial, the hub as before
    assert nosh.spatial


def test_shear_option_for_any_spec():
    s = parse_wind_spec("constant:10,shear=0.2,hub=20")
    assert s.velocity_at([0.0], [[0, 0, 40.0]])[0, 0, 0] == pytest.approx(10 * 2 ** 0.2)
    assert s.linear_field([0.0], (0, 0, 20.0), 1.0)[0, 9] == pytest.approx(10 * 0.2 / 20)
    assert np.array_equal(s.velocity3([1.0]), parse_wind_spec("constant:10").velocity3([1.0]))
    g = parse_wind_spec("constant:10,shear_law=log,z0=0.1,hub=20")
    assert g.velocity_at([0.0], [[0, 0, 40.0]])[0, 0, 0] == pytest.approx(10 * math.log(400) / math.log(200))
    for bad, why in (("constant:10,shear=3", "shear must be"), ("constant:10,shear_law=log,z0=30", "z0 must be"),
                     ("constant:10,shear_law=wind", "shear_law must be")):
        with pytest.raises(WindError, match=why):
            parse_wind_spec(bad)


def test_bts_nodes_equal_the_file_and_hub_equals_openfast():
    from weio.turbsim_file import TurbSimFile

    ts = TurbSimFile(str(FF / "FF16A.bts"))
    f = load_wind_log(FF / "FF16A.bts")
    # a node: y index 3, z index 10, frame 200; the box time of x is t + (4 - x)/U
    y, z = ts["y"][3], ts["z"][10]
    t = 200 * f.dt - f.x0 / f.u_mean
    got = f.velocity_at([t], [[0.0, y, z]])[0, 0]
    assert got == pytest.approx(ts["u"][:, 200, 3, 10], abs=1e-9)
    mid = f.velocity_at([t], [[0.0, 0.5 * (ts["y"][3] + ts["y"][4]), z]])[0, 0]
    assert mid == pytest.approx(0.5 * (ts["u"][:, 200, 3, 10] + ts["u"][:, 200, 4, 10]), abs=1e-9)
    x = 0.8  # Taylor: a point 0.8 m downwind sees the frame 0.8/U s earlier
    down = f.velocity_at([t + x / f.u_mean], [[x, y, z]])[0, 0]
    assert down == pytest.approx(got, abs=1e-9)
    with pytest.raises(WindError, match="the tail fin .* beside the grid"):
        f.velocity_at([t], [[0.0, 4.5, z]], what="the tail fin")
    with pytest.raises(WindError, match="leaves the grid"):
        f.linear_field([t], (0.0, 2.0, 34.6), 2.9)


def test_bts_from_shifts_and_linear_field_is_the_disk_fit():
    f = parse_wind_spec(f"log:{FF / 'FF16A.bts'}?from=25")
    g = load_wind_log(FF / "FF16A.bts")
    assert np.array_equal(f.velocity3([1.0]), g.velocity3([26.0]))
    lf = g.linear_field([30.0], (0.0, 0.0, 34.61888), 2.9)[0]
    from furl_twin.wind.grid import disk_points

    d = disk_points(2.9)
    pts = np.column_stack([np.zeros(len(d)), d[:, 0], 34.61888 + d[:, 1]])
    v = g.velocity_at([30.0], pts)[0]
    assert lf[:3] == pytest.approx(v.mean(axis=0), abs=1e-9)  # the disk average
    slope = np.linalg.lstsq(np.column_stack([np.ones(len(d)), d]), v, rcond=None)[0]
    assert lf[6:9] == pytest.approx(slope[1], abs=1e-9) and lf[9:12] == pytest.approx(slope[2], abs=1e-9)


def _bts(path, nt=4, ny=3, nz=3, ident=7, size_delta=0):
    head = struct.pack("<h4l", ident, nz, ny, 0, nt) + struct.pack("<6f", 1.0, 1.0, 0.1, 10.0, 20.0, 19.0)
    head += struct.pack("<6f", 1000.0, 0.0, 1000.0, 0.0, 1000.0, 0.0) + struct.pack("<l", 2) + b"ok"
    data = np.zeros(3 * nt * ny * nz, dtype=np.int16).tobytes()
    path.write_bytes((head + data)[:len(head + data) + size_delta] if size_delta < 0 else head + data + b"\0" * size_delta)
    return path


@pytest.mark.parametrize("how, why", [("truncated", "truncated"), ("header", "format identifier 3"),
                                      ("huge", "truncated")])
def test_bad_bts_is_one_line_and_exit_2(tmp_path, how, why):
    p = tmp_path / "bad.bts"
    if how == "truncated":
        _bts(p, size_delta=-7)
    elif how == "header":
        _bts(p, ident=3)
    else:
        _bts(p, nt=2**30 // 27)  # the header claims 6 GB: refused before anything is allocated
        p.write_bytes(p.read_bytes()[:200])
    import os

    env = {**os.environ, "PYTHONPATH": str(REPO)}
    r = subprocess.run([sys.executable, "-m", "furl_twin", "run", "--config", str(REPO / "config" / "paper.yaml"),
                        "--wind", f"log:{p}", "--duration", "1", "--json"],
                       capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 2, r.stderr
    err = r.stderr.strip().splitlines()[-1]  # (a first start may say it compiles the kernels before)
    assert why in err and "bad.bts" in err and "Traceback" not in r.stderr


def test_bts_memory_budget(tmp_path, monkeypatch):
    from furl_twin.wind import turbsim

    monkeypatch.setattr(turbsim, "MAX_FIELD_BYTES", 100)
    with pytest.raises(WindError, match="budget"):
        turbsim.read_turbsim(_bts(tmp_path / "ok.bts"))


def test_generated_field_statistics():
    f = parse_wind_spec("fullfield:12,0.15,4,window=120,points=5,size=6,hub=30")
    v = f._vel[:-1]
    hub = v[:, 2, 2]
    assert hub.std(axis=0) == pytest.approx([1.8, 1.44, 0.9], rel=1e-9)  # σ_u, 0.8 σ_u, 0.5 σ_u (hub-scaled)
    assert hub[:, 0].mean() == pytest.approx(12.0, abs=1e-9)
    # u coherence of two points 3 m apart at low frequency is near IEC's, v is uncorrelated
    a, b = v[:, 0, 2] - v[:, 0, 2].mean(axis=0), v[:, 4, 2] - v[:, 4, 2].mean(axis=0)
    corr_u = np.corrcoef(a[:, 0], b[:, 0])[0, 1]
    corr_v = np.corrcoef(a[:, 1], b[:, 1])[0, 1]
    assert corr_u > 0.5 and corr_u > abs(corr_v) + 0.3
    same = parse_wind_spec("fullfield:12,0.15,4,window=120,points=5,size=6,hub=30")
    assert np.array_equal(same._vel, f._vel)  # reproducible by seed
    other = f.variant(1)
    assert not np.array_equal(other._vel, f._vel) and other.variant(0) is other


def test_compare_wind_with_the_bags_own_wind_is_the_default_replay(paper_spec):
    from furl_twin.analysis.compare import compare
    from furl_twin.analysis.trace import MeasuredTrace

    m = MeasuredTrace.from_bag(REPO / "bags" / "paper_field.mcap")
    m_short = m  # the whole bag: 600 s at the paper turbine's speed
    a = compare(m_short, paper_spec)
    b = compare(m_short, paper_spec, wind=parse_wind_spec(f"log:{REPO / 'bags' / 'paper_field.mcap'}"))
    for j in ("yaw", "furl"):
        assert a.summary[j]["rmse_deg"] == pytest.approx(b.summary[j]["rmse_deg"], rel=1e-9, abs=1e-12)
    assert "paper_field.mcap" in b.summary["wind"]
    json.dumps(b.summary)


def test_run_bag_names_its_wind_and_keeps_the_hub_point(tmp_path):
    import os

    import yaml
    from mcap.reader import make_reader

    from furl_twin.io.bag import open_bag

    out = tmp_path / "run.mcap"
    spec = "fullfield:10,0.1,2,window=60,points=3"
    r = subprocess.run([sys.executable, "-m", "furl_twin", "run", "--config", str(REPO / "config" / "paper.yaml"),
                        "--wind", spec, "--duration", "2", "--out", str(out), "--json"],
                       capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(REPO)}, timeout=300)
    assert r.returncode == 0, r.stderr
    with open(out, "rb") as f:
        meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    custom = yaml.safe_load(meta["rosbag2"]["serialized_metadata"])["custom_data"]
    assert custom["furl_twin.wind_spec"] == spec and custom["furl_twin.wind"].startswith("full field IEC Kaimal/Veers")
    with open_bag(out) as bag:
        t, vx, vy, vz = bag.read_wind3("/wind")
    src = parse_wind_spec(spec, duration_s=2.0)
    hub = src.velocity3(np.asarray(t) - t[0])
    assert np.asarray(vx)[1:] == pytest.approx(hub[:-1, 0], abs=1e-9)  # the hub point, held over each interval


def test_bts_tower_points_below_the_grid(tmp_path):
    from weio.turbsim_file import TurbSimFile

    ts = TurbSimFile()
    nt = 5
    ts["u"] = np.ones((3, nt, 3, 3)) * np.array([10.0, 1.0, 0.5])[:, None, None, None]
    ts["uTwr"] = np.ones((3, nt, 2)) * np.array([8.0, 0.8, 0.4])[:, None, None]
    ts["y"], ts["z"], ts["t"] = np.array([-1.0, 0.0, 1.0]), np.array([19.0, 20.0, 21.0]), 0.1 * np.arange(nt)
    ts["ID"] = 7
    ts.write(str(tmp_path / "tw.bts"))
    f = load_wind_log(tmp_path / "tw.bts")
    # tower points at 19 m (the grid bottom) and 18 m; 9 m is halfway from 18 m down to the ground
    got = f.velocity_at([0.1], [[0.0, 0.0, 18.0], [0.0, 0.0, 9.0], [0.0, 0.0, 0.0], [0.0, 0.0, 20.0]])[0]
    assert got[0] == pytest.approx([8.0, 0.8, 0.4], abs=1e-3)
    assert got[1] == pytest.approx([4.0, 0.4, 0.2], abs=1e-3)
    assert np.array_equal(got[2], np.zeros(3)) and got[3] == pytest.approx([10.0, 1.0, 0.5], abs=1e-3)
    with pytest.raises(WindError, match="above the grid"):
        f.velocity_at([0.1], [[0.0, 0.0, 25.0]])


def test_wind_node_gives_the_hub_point_of_a_full_field():
    """The wind node builds `log:FILE.bts?from=25` with the same parser and answers its hub point."""
    rclpy = pytest.importorskip("rclpy")
    from rclpy.context import Context
    from rclpy.parameter import Parameter

    from furl_twin.ros.wind_node import WindNode

    spec = f"log:{FF / 'FF16A.bts'}?from=25"
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        node = WindNode(context=ctx, linked=True, parameter_overrides=[Parameter("spec", value=spec)])
        try:
            src = parse_wind_spec(spec)
            for t in (0.0, 12.3, 100.0):
                np.testing.assert_array_equal(node.velocity3(t)[0], src.velocity3(t))
            assert np.allclose(src.velocity3(0.0), load_wind_log(FF / "FF16A.bts").velocity3(25.0))
        finally:
            node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)
