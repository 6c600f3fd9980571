"""OpenFAST/FAST v7 results: units from the unit row, wind conventions, and the bag conversion."""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from furl_twin.io.bag import open_bag
from furl_twin.io.openfast import OpenFastError, output_series, output_to_bag, read_output
from paths import REPO, SWRT

EDG = SWRT / "SWRT_YFree_VS_EDG01" / "SWRT_YFree_VS_EDG01.outb"
EDC = SWRT / "SWRT_YFree_VS_EDC01" / "SWRT_YFree_VS_EDC01.outb"
T15 = SWRT / "SWRT" / "FAST7_results" / "Test15.out"
T16 = SWRT / "SWRT" / "FAST7_results" / "Test16.out"


def test_outb_channels_converted_by_their_units():
    out = read_output(EDG)
    assert out.units["NacYawP"] == "deg" and out.units["RotSpeed"] == "rpm" and out.units["RotThrust"] == "kN"
    s = output_series(out)
    assert s.t[0] == pytest.approx(5.0) and s.t[-1] == pytest.approx(20.0) and s.t.size == 1876
    assert s.yaw == pytest.approx(np.radians(out.channels["NacYawP"]))
    assert s.furl == pytest.approx(np.radians(out.channels["TailFurlP"]))
    assert s.furl_rate == pytest.approx(np.radians(out.channels["TailFurlV"]))
    assert s.rotor_speed == pytest.approx(out.channels["RotSpeed"] * math.pi / 30.0)
    assert s.thrust == pytest.approx(out.channels["RotThrust"] * 1e3)
    assert s.wind_xy[:, 0] == pytest.approx(out.channels["Wind1VelX"])
    # no NacYawV channel: the yaw rate is the derivative of NacYaw
    assert np.degrees(s.yaw_rate).max() == pytest.approx(np.gradient(out.channels["NacYawP"], s.t).max())


def test_fast7_text_output_gives_the_same_wind_as_openfast():
    """FAST v7's Test16 writes TotWindV/HorWndDir/VerWndDir (HorWndDir counter-clockwise, the way the
    wind blows); Test15 writes uWind/vWind. Both agree with OpenFAST's Wind1VelX/Y."""
    of = output_series(read_output(EDC))
    for path in (T16, T15):
        f7 = output_series(read_output(path))
        ref = of if path == T16 else output_series(read_output(EDG))
        for j in range(2):
            assert np.interp(ref.t, f7.t, f7.wind_xy[:, j]) == pytest.approx(ref.wind_xy[:, j], abs=6e-3)
    f7 = read_output(T16)
    assert f7.units["TFrlBrM"].startswith("kN")  # the non-UTF-8 kN·m unit still reads
    assert output_series(f7).furl_moment[0] == pytest.approx(-84.93, abs=0.01)


def test_text_output_units_and_errors(tmp_path):
    p = tmp_path / "run.out"
    p.write_text("header\n\nTime\tNacYaw\tTailFurl\tWind1VelX\tWind1VelY\tRotSpeed\tRotThrust\n"
                 "(s)\t(rad)\t(deg)\t(m/s)\t(m/s)\t(rad/s)\t(N)\n"
                 "0.0\t0.1\t3.0\t10\t0\t20\t500\n0.1\t0.2\t4.0\t10\t1\t21\t600\n")
    s = output_series(read_output(p))
    assert s.yaw == pytest.approx([0.1, 0.2]) and s.furl == pytest.approx(np.radians([3.0, 4.0]))
    assert s.rotor_speed == pytest.approx([20.0, 21.0]) and s.thrust == pytest.approx([500.0, 600.0])
    p.write_text(p.read_text().replace("(rad)", "(mm)"))
    with pytest.raises(OpenFastError, match=r"channel NacYaw has unit 'mm', not a unit of angle"):
        output_series(read_output(p))
    q = tmp_path / "nowind.out"
    q.write_text("Time\tNacYaw\n(s)\t(deg)\n0\t1\n1\t2\n")
    with pytest.raises(OpenFastError, match="no hub wind channels"):
        output_series(read_output(q))
    with pytest.raises(OpenFastError, match="no such file"):
        read_output(tmp_path / "missing.outb")
    r = tmp_path / "junk.outb"
    r.write_bytes(b"\x00\x01not an outb")
    with pytest.raises(OpenFastError, match="cannot read it"):
        read_output(r)
    with pytest.raises(OpenFastError, match="cannot read it .*header"):
        (tmp_path / "empty.out").write_text("nothing here\n")
        read_output(tmp_path / "empty.out")


def test_bag_has_the_project_layout(tmp_path):
    bag = output_to_bag(EDC, tmp_path / "edc01.mcap")
    s = output_series(read_output(EDC))
    b = open_bag(bag)
    assert set(b.topics()) >= {"/joint_states", "/wind", "/rotor/thrust"}
    t, pos, vel, eff = b.read_joint_states(joints=("yaw", "furl", "rotor"))
    assert t == pytest.approx(s.t, abs=1e-9)
    assert pos[:, 0] == pytest.approx(s.yaw) and pos[:, 1] == pytest.approx(s.furl)
    assert vel[:, 1] == pytest.approx(s.furl_rate) and vel[:, 2] == pytest.approx(s.rotor_speed)
    assert np.isnan(eff).all()
    tw, vx, vy = b.read_wind()
    assert vx == pytest.approx(s.wind_xy[:, 0]) and vy == pytest.approx(s.wind_xy[:, 1])
    assert vy.max() > 9.0  # the direction change turns the wind towards +y (north, OpenFAST's left)
    _, force, _ = b.read_thrust()
    assert force[:, 0] == pytest.approx(s.thrust) and force[0, 0] > 1000.0
    with pytest.raises(OpenFastError, match="already exists"):
        output_to_bag(EDC, bag)


def test_cli(tmp_path):
    cmd = [sys.executable, "-m", "furl_twin", "import-openfast-output"]
    ok = subprocess.run(cmd + [str(T15), "-o", str(tmp_path / "t15.mcap")], capture_output=True, text=True, cwd=REPO)
    assert ok.returncode == 0, ok.stderr
    assert open_bag(tmp_path / "t15.mcap").message_count("/joint_states") == read_output(T15).t.size
    bad = subprocess.run(cmd + [str(tmp_path / "none.outb"), "-o", str(tmp_path / "x.mcap")], capture_output=True,
                         text=True, cwd=REPO)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and "none.outb" in bad.stderr
