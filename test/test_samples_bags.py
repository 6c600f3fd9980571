"""The sample bags in bags/: small, what bags/README.md says they are, and the documented examples run."""
from __future__ import annotations

import json
import math
import re
import shlex
from pathlib import Path

import numpy as np
import pytest

from furl_twin.cli.main import main
from furl_twin.io.bag import open_bag
from furl_twin.wind.windlog import read_bag_wind, read_csv_wind
from paths import PAPER_CONFIG, SWRT

ROOT = Path(__file__).resolve().parents[1]
BAGS = ROOT / "bags"
SAMPLES = ("field_wind.csv", "field_wind.mcap", "paper_field.mcap", "swrt_edg01.mcap", "swrt_edc01.mcap")


def test_samples_are_small_and_described():
    readme = (BAGS / "README.md").read_text()
    total = 0
    for name in SAMPLES:
        assert f"`{name}`" in readme, name
        total += (BAGS / name).stat().st_size
    assert total < 5e6
    assert "scripts/make_sample_bags.py" in readme


def test_field_wind_log_is_ten_turbulent_minutes_with_direction_changes():
    w = read_csv_wind(BAGS / "field_wind.csv")
    assert w.t[0] == 0.0 and w.t[-1] == pytest.approx(600.0) and np.allclose(np.diff(w.t), 0.1)
    speed = np.hypot(w.vx, w.vy)
    heading = np.unwrap(np.arctan2(w.vy, w.vx))
    minute = speed.size // 10
    mean_dir = np.degrees([heading[i:i + minute].mean() for i in range(0, speed.size - minute + 1, minute)])
    assert mean_dir.max() - mean_dir.min() > 60.0  # veers by more than 60 deg over the log
    assert np.max(np.abs(np.diff(mean_dir))) > 20.0  # ... and changes by > 20 deg within a minute
    # turbulence about a 60 s running mean: TI near 15 %, Kaimal-like -5/3 slope in the inertial range
    k = np.ones(601) / 601
    slow = np.convolve(speed, k, mode="same")
    inner = slice(300, -300)
    u = speed[inner] - slow[inner]
    ti = u.std() / slow[inner].mean()
    assert 0.10 < ti < 0.20
    f = np.fft.rfftfreq(u.size, 0.1)
    p = np.abs(np.fft.rfft(u * np.hanning(u.size))) ** 2
    band = (f > 0.2) & (f < 2.0)
    slope = np.polyfit(np.log(f[band]), np.log(p[band]), 1)[0]
    assert -2.1 < slope < -1.3
    assert speed.min() > 2.0 and speed.max() > 18.0


def test_field_wind_bag_holds_the_same_log():
    csv = read_csv_wind(BAGS / "field_wind.csv")
    bag = read_bag_wind(BAGS / "field_wind.mcap")
    assert np.allclose(bag.t, csv.t, atol=1e-6)
    assert np.allclose(bag.vx, csv.vx, atol=1e-9) and np.allclose(bag.vy, csv.vy, atol=1e-9)
    b = open_bag(BAGS / "field_wind.mcap")
    assert b.topics() == {"/wind": "geometry_msgs/msg/Vector3Stamped"}
    t, _, _ = b.read_wind("/wind")
    b.close()
    assert t[0] == pytest.approx(1710410400.0)  # 2024-03-14 10:00:00 UTC


def test_paper_field_is_what_the_twin_does_in_the_field_wind(capsys, tmp_path):
    """Fails when the model or config/paper.yaml changed: then run scripts/make_sample_bags.py --force."""
    assert main(["compare", str(BAGS / "paper_field.mcap"), "--config", str(PAPER_CONFIG),
                 "--out", str(tmp_path), "--json", "--no-rrd", "--no-bag"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["yaw"]["rmse_deg"] < 1e-3 and s["furl"]["rmse_deg"] < 1e-3, "stale sample: run scripts/make_sample_bags.py --force"
    assert s["events"]["measured"] >= 2 and s["duration_s"] == pytest.approx(600.0)
    csv = read_csv_wind(BAGS / "field_wind.csv")
    bag = read_bag_wind(BAGS / "paper_field.mcap")
    # the run samples the log at the start of each 50 ms interval and stamps it at the interval's end
    assert np.allclose(bag.vx[1:], np.interp(bag.t[:-1], csv.t, csv.vx), atol=1e-9)


@pytest.mark.parametrize("name, case", [("swrt_edg01.mcap", "SWRT_YFree_VS_EDG01"), ("swrt_edc01.mcap", "SWRT_YFree_VS_EDC01")])
def test_swrt_samples_are_the_openfast_results(name, case):
    weio = pytest.importorskip("weio")
    df = weio.read(str(SWRT / case / f"{case}.outb")).toDataFrame()
    b = open_bag(BAGS / name)
    t, pos, _, _ = b.read_joint_states("/joint_states", ("yaw", "furl"))
    tw, vx, vy = b.read_wind("/wind")
    b.close()
    assert np.allclose(t, df["Time_[s]"], atol=1e-6)
    assert np.allclose(np.degrees(pos[:, 0]), df["NacYawP_[deg]"], atol=1e-4)
    assert np.allclose(np.degrees(pos[:, 1]), df["TailFurlP_[deg]"], atol=1e-4)
    assert np.allclose(vx, df["Wind1VelX_[m/s]"], atol=1e-4) and np.allclose(vy, df["Wind1VelY_[m/s]"], atol=1e-4)


def _documented_commands() -> list[str]:
    text = (ROOT / "docs" / "compare.md").read_text()
    block = re.search(r"## README snippet.*?```sh\n(.*?)```", text, re.S)
    assert block, "docs/compare.md lost its README snippet"
    return [ln.strip() for ln in block.group(1).splitlines() if ln.strip().startswith("furl-twin ")]


@pytest.mark.slow
def test_documented_examples_run(tmp_path, monkeypatch, capsys):
    cmds = _documented_commands()
    used = " ".join(cmds)
    for name in SAMPLES:
        assert f"bags/{name}" in used, f"no README example uses bags/{name}"
    monkeypatch.chdir(ROOT)
    for cmd in cmds:
        args = [a.replace("out/", f"{tmp_path}/") for a in shlex.split(cmd)[1:]]
        assert main(args) == 0, cmd
        out = capsys.readouterr().out
        if "--json" in args:
            s = json.loads(out)
            assert math.isfinite(s.get("sim_time_s", s.get("duration_s", math.nan)))
    assert (tmp_path / "paper_field.rrd").exists() and (tmp_path / "swrt_edc01" / "report.md").exists()
    assert (tmp_path / "swrt_calibrated.yaml").exists() and (tmp_path / "field_run.rrd").exists()
