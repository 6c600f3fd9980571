"""`compare --ensemble N`: constrained fields through a hub series, the bands, their outputs, bad input."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from furl_twin.analysis import ensemble as E
from furl_twin.analysis.trace import MeasuredTrace
from furl_twin.cli.main import main
from furl_twin.io.bag import BagWriter, cdr
from furl_twin.io.config import load_config
from furl_twin.wind.constrained import ConstrainedGenerator, PointStatistics
from furl_twin.wind.turbulent import Turbulent
from paths import PAPER_CONFIG
from test_view_rerun import read_rrd, scalars

PAPER = str(PAPER_CONFIG)


@pytest.fixture(scope="module")
def turbulent_bag(tmp_path_factory):
    """The paper turbine's own 60 s run in point turbulence (furls and returns), through furl-twin run."""
    bag = tmp_path_factory.mktemp("ens") / "turb.mcap"
    assert main(["run", "--config", PAPER, "--wind", "turbulent:11,0.18,3", "--duration", "60", "--rate", "20",
                 "--out", str(bag)]) == 0
    return bag


@pytest.fixture(scope="module")
def ensemble_out(turbulent_bag, tmp_path_factory):
    out = tmp_path_factory.mktemp("ens_out")
    return out, main(["compare", str(turbulent_bag), "--config", PAPER, "--out", str(out), "--ensemble", "6", "--json"])


def test_a_constrained_field_passes_through_the_point_series_and_varies_elsewhere():
    t = np.arange(0.0, 60.0, 0.05)
    vel = Turbulent(12.0, 0.15, 3, 250.0).velocity3(t)
    vel[:, 2] = 0.4 * np.sin(0.7 * t)
    gen = ConstrainedGenerator(vel, 0.05, hub_height_m=30.0, radius_m=2.0, points=5, seed=1)
    a, b = gen.field(0), gen.field(1)
    for f in (a, b):
        assert np.allclose(f.velocity3(t), vel, atol=1e-9)  # the hub node carries the measured series
    edge = np.array([[0.0, 2.0, 30.0]])
    ua, ub = a.velocity_at(t, edge)[:, 0], b.velocity_at(t, edge)[:, 0]
    assert np.std(ua[:, 0] - ub[:, 0]) > 0.1  # the members differ away from the hub
    assert np.corrcoef(ua[:, 0], vel[:, 0])[0, 1] > 0.5  # ... and stay coherent with it in u
    st = gen.stats
    assert st.w_measured and st.sigma[0] == pytest.approx(np.std(vel @ [math.cos(st.heading_rad), math.sin(st.heading_rad), 0]), rel=0.05)


@pytest.mark.parametrize("n", [19, 50, 120])
def test_the_band_is_a_90_percent_prediction_interval_for_any_member_count(n):
    """One more draw of the members' distribution falls inside the 5-95 % band 90 % of the time from
    19 members up (numpy's default quantiles would give 0.80 at 19 and 0.866 at 50)."""
    rng = np.random.default_rng(3)
    x = rng.standard_normal((n + 1, 100_000))
    b = E.Band.of(x[:n])
    inside = float(((x[n] >= b.lo) & (x[n] <= b.hi)).mean())
    assert abs(inside - 0.90) < 0.006, inside
    assert np.allclose(b.median, np.median(x[:n], axis=0))


def test_a_uniform_series_gives_identical_members():
    t = np.arange(0.0, 40.0, 0.05)
    vel = np.column_stack([np.full(t.size, 9.0), np.full(t.size, 2.0), np.zeros(t.size)])
    gen = ConstrainedGenerator(vel, 0.05, hub_height_m=18.0, radius_m=1.1, points=5,
                               stats=PointStatistics.from_series(vel, 0.05, 18.0))
    lf = [gen.field(i).linear_field(t, (0.0, 0.0, 18.0), 1.1) for i in range(3)]
    assert np.allclose(lf[0], lf[1]) and np.allclose(lf[0], lf[2])


def test_compare_ensemble_json_figure_report_and_rrd_bands(ensemble_out):
    out, rc = ensemble_out
    assert rc == 0
    s = json.loads((out / "compare.json").read_text())
    e = s["ensemble"]
    assert e["members"] == 6
    for q, u in (("furl", "deg"), ("yaw", "deg"), ("rotor_speed", "rpm")):
        assert 0.0 <= e[q]["coverage_90"] <= 1.0 and e[q][f"mean_band_width_{u}"] > 0.0
    assert e["furl"]["events"]["count"] is not None and "per_measured_event" in e["furl"]["events"]
    assert (out / "compare_ensemble.png").stat().st_size > 10_000
    assert "## Ensemble" in (out / "report.md").read_text() and "compare_ensemble.png" in (out / "report.md").read_text()
    rec = read_rrd(out / "compare.rrd")
    lo, med, hi = (scalars(rec[f"/plots/furl/ensemble_{k}"]) for k in ("p05", "median", "p95"))
    assert lo.size == med.size == hi.size == s["n_samples"] and np.all(lo <= med + 1e-9) and np.all(med <= hi + 1e-9)
    width = float(np.mean(hi - lo))
    assert width == pytest.approx(e["furl"]["mean_band_width_deg"], rel=1e-6)
    assert "/plots/yaw/ensemble_p95" in rec and "/plots/rotor_speed/ensemble_median" in rec


def test_the_replay_numbers_do_not_change_with_an_ensemble(turbulent_bag, ensemble_out, tmp_path):
    out, _ = ensemble_out
    assert main(["compare", str(turbulent_bag), "--config", PAPER, "--out", str(tmp_path / "plain"), "--no-rrd", "--no-bag"]) == 0
    a = json.loads((tmp_path / "plain" / "compare.json").read_text())
    b = json.loads((out / "compare.json").read_text())
    assert "ensemble" not in a
    for k in ("yaw", "furl", "rotor_speed", "events"):
        assert a[k] == b[k]


def test_the_band_collapses_in_a_uniform_wind(tmp_path):
    bag = tmp_path / "ramp.mcap"
    assert main(["run", "--config", PAPER, "--wind", "ramp:8,14,40", "--duration", "40", "--rate", "20",
                 "--out", str(bag)]) == 0
    e = E.ensemble(MeasuredTrace.from_bag(bag), load_config(PAPER), 4)
    assert e.summary["furl"]["mean_band_width_deg"] <= 0.5
    assert e.summary["field"]["sigma_mps"][0] < 1e-3


def test_members_run_alike_in_process_and_in_local_processes(turbulent_bag):
    from furl_twin.analysis.parallel import LocalProcesses

    m, spec = MeasuredTrace.from_bag(turbulent_bag), load_config(PAPER)
    a = E.ensemble(m, spec, 4)
    ex = LocalProcesses(2)
    try:
        b = E.ensemble(m, spec, 4, executor=ex)
    finally:
        ex.close()
    assert np.allclose(a.members["furl"], b.members["furl"], atol=1e-12)


def _short_bag(path, duration: float, gap=None):
    t = np.arange(0.0, duration, 0.05)
    keep = np.ones(t.size, bool) if gap is None else ~((t > gap[0]) & (t < gap[1]))
    stamps = 1_700_000_000_000_000_000 + np.rint(t * 1e9).astype(np.int64)
    pos = np.column_stack([np.zeros(t.size), np.full(t.size, 0.05)])
    js = cdr.joint_state_rows(stamps, ["yaw", "furl"], pos, np.zeros_like(pos), np.zeros_like(pos))
    w = np.column_stack([9.0 + np.sin(t), np.zeros(t.size), np.zeros(t.size)])[keep]
    with BagWriter(path) as bw:
        bw.add_topic("/joint_states", "sensor_msgs/msg/JointState")
        bw.add_topic("/wind", "geometry_msgs/msg/Vector3Stamped")
        bw.write_rows(["/joint_states"], stamps, [js])
        bw.write_rows(["/wind"], stamps[keep], [cdr.vector3_stamped_rows(stamps[keep], w, "world")])
    return path


@pytest.mark.parametrize("args, why", [
    (("--ensemble", "1"), "must be an integer in [2, 10000]"),
    (("--ensemble", "0"), "must be an integer in [2, 10000]"),
    (("--ensemble", "100000"), "must be an integer in [2, 10000]"),
    (("--ensemble", "10000"), "GiB"),
    (("--ensemble", "3", "--seed", "-1"), "--seed"),
    (("--ensemble", "3", "--wind", "constant:10"), "cannot be given with --wind"),
])
def test_bad_member_counts_are_one_line_and_exit_2(turbulent_bag, tmp_path, capsys, args, why):
    assert main(["compare", str(turbulent_bag), "--config", PAPER, "--out", str(tmp_path / "o"), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert why in err and len(err.splitlines()) == 1 and "Traceback" not in err


@pytest.mark.parametrize("duration, gap, why", [(20.0, None, "shorter than the 30 s"),
                                                (60.0, (20.0, 25.0), "longer than the 2 s")])
def test_short_bags_and_long_wind_gaps_are_refused(tmp_path, capsys, duration, gap, why):
    bag = _short_bag(tmp_path / "b.mcap", duration, gap)
    assert main(["compare", str(bag), "--config", PAPER, "--out", str(tmp_path / "o"), "--ensemble", "3"]) == 2
    err = capsys.readouterr().err.strip()
    assert why in err and len(err.splitlines()) == 1


def test_compare_ensemble_on_a_dask_scheduler_gives_the_same_band(turbulent_bag, ensemble_out, tmp_path, capsys):
    distributed = pytest.importorskip("distributed")
    out, _ = ensemble_out
    here = json.loads((out / "compare.json").read_text())["ensemble"]
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp://", host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        assert main(["compare", str(turbulent_bag), "--config", PAPER, "--out", str(tmp_path / "d"), "--ensemble", "6",
                     "--no-rrd", "--no-bag", "--scheduler", cluster.scheduler_address, "--json"]) == 0
    on_dask = json.loads(capsys.readouterr().out)["ensemble"]
    assert on_dask["executor"] == "dask" and here["executor"] == "in-process"
    for q, u in (("furl", "deg"), ("yaw", "deg"), ("rotor_speed", "rpm")):
        assert on_dask[q]["coverage_90"] == here[q]["coverage_90"]
        assert on_dask[q][f"mean_band_width_{u}"] == pytest.approx(here[q][f"mean_band_width_{u}"], rel=1e-9)
