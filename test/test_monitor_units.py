"""The monitor's parts that need no bag: the tail fit of the learned limits, the thresholds file, the
observer's tuning."""
from __future__ import annotations

import math

import numpy as np
import pytest

from furl_twin.analysis.cases import AnalysisError
from furl_twin.analysis.health import PEAK_MARGIN, Health, Thresholds, hypothesis_overrides, lorden_limit, tail_limit
from furl_twin.analysis.observer import ObserverTuning


def test_tail_limit_recovers_an_exponential_tail():
    """Excursion peaks ~ Exp(β): the limit exceeded r times a day is β ln(λ/r), λ the peaks a day."""
    beta, days, per_day = 5.0, 10.0, 2e-4
    peaks = np.random.default_rng(3).exponential(beta, 2000)
    h = tail_limit(list(peaks), days * 86400.0, per_day)
    want = beta * math.log(2000 / days / per_day)
    assert abs(h - want) < 0.1 * want
    assert h >= PEAK_MARGIN * peaks.max()
    # a rarer target, a higher limit; few peaks: the margin over the largest
    assert tail_limit(list(peaks), days * 86400.0, per_day / 10) > h
    assert tail_limit([3.0, 4.0], 3600.0, 0.2) >= PEAK_MARGIN * 4.0


def test_lorden_limit_floors_a_calm_record():
    """A record with small or no excursions gives the Lorden limit ln(86400 s / rate), no less."""
    assert lorden_limit(0.2) == pytest.approx(math.log(432000.0))
    assert tail_limit([], 3600.0, 0.2) == lorden_limit(0.2)
    assert tail_limit([0.5, 1.0, 2.0], 3600.0, 0.02) == lorden_limit(0.02) > lorden_limit(0.2)


def test_thresholds_round_trip_and_refusals(tmp_path):
    t = Thresholds.default()
    t.cusum_warn = 12.5
    p = tmp_path / "t.yaml"
    t.save(p)
    back = Thresholds.load(p)
    assert back == t
    t.sigma2_wind = [[1e-3, 0.0]] * len(t.sigma2)
    t.save(p)
    assert Thresholds.load(p) == t
    p.write_text(p.read_text().replace("sigma2_wind:", "sigma2_wind_x:").split("sigma2_wind_x:")[0])
    assert Thresholds.load(p).sigma2_wind == []  # a file learned before sigma2_wind
    p.write_text("furl_twin_monitor_thresholds:\n  sigma2: [1, 2]\n")
    with pytest.raises(AnalysisError, match="--thresholds"):
        Thresholds.load(p)
    with pytest.raises(AnalysisError, match="cannot be read"):
        Thresholds.load(tmp_path / "none.yaml")


def test_learned_variance_carries_the_direction_noise():
    """Healthy yaw errors of variance a + b/V² (the twin turning with a direction noise ∝ 1/V) give
    back a and b; a channel without the 1/V² part gets b = 0; an old file without sigma2_wind loads."""
    rng = np.random.default_rng(7)
    a, b, a_furl = math.radians(0.5) ** 2, math.radians(8.0) ** 2, math.radians(0.3) ** 2
    h = Health(Thresholds.default(), ["healthy", "tail_seized"])
    for i, v in enumerate(rng.uniform(4.0, 13.0, 40000)):
        e = np.array([rng.normal(0.0, math.sqrt(a + b / v ** 2)), rng.normal(0.0, math.sqrt(a_furl))])
        h.update(0.05 * (i + 1), 0.05, np.zeros(3), np.stack([e, e]), 0.0, np.zeros(2), v)
    th = h.learned("synthetic", 2000.0, "")
    assert th.sigma2[0][0] == pytest.approx(a, rel=0.15) and th.sigma2_wind[0][0] == pytest.approx(b, rel=0.05)
    assert th.sigma2[0][1] == pytest.approx(a_furl, rel=0.05) and th.sigma2_wind[0][1] < 0.02 * a_furl * 16.0


def test_fault_evidence_needs_a_twin_that_explains():
    """Healthy twin 10° off: a hypothesis 8° off (no twin explains the moment, a gust) gains little;
    one 0.5° off (it explains) gains at the clip."""
    gains = []
    for err in (8.0, 0.5):
        h = Health(Thresholds.default(), ["healthy", "tail_seized"])
        e = np.radians([[10.0, 10.0], [err, err]])
        for i in range(40):
            h.update(0.05 * (i + 1), 0.05, np.zeros(3), e, 0.0, np.zeros(2), 8.0)
        gains.append(float(h.g[0]))
    assert gains[0] < 3.0 and gains[1] > 15.0


def test_observer_tuning_from_mapping():
    assert ObserverTuning.from_mapping({"q_wind": 0.2}).q_wind == 0.2
    with pytest.raises(AnalysisError, match="unknown field"):
        ObserverTuning.from_mapping({"q_gust": 1.0})
    with pytest.raises(AnalysisError, match="positive"):
        ObserverTuning.from_mapping({"sigma_yaw": -1.0})


def test_cause_is_the_leading_cusum():
    """Healthy twin 3° off, the seized twin 0.5° off and the offset twin 0.3° (fitted to the errors, so
    smaller, but with its allowance its CUSUM trails): the cause named is the seized tail's."""
    h = Health(Thresholds.default(), ["healthy", "tail_seized", "sensor_offset"])
    e = np.radians([[3.0, 3.0], [0.5, 0.5], [0.3, 0.3]])
    for i in range(80):
        h.update(0.05 * (i + 1), 0.05, np.zeros(3), e, 0.0, np.zeros(2), 8.0)
    assert h.g[0] > h.g[1] > Thresholds.default().cusum_warn
    assert {a.code for a in h.alarms} == {"TAIL_SEIZED"}


def test_seized_friction_from_the_tuning():
    """The seized-tail signature's dry friction: 20 × the turbine's (at least 20 N·m), or the tuning's."""
    v = {"furl_coulomb": 0.0, "furl_viscous": 10.0, "vane_area": 1.0, "yaw_viscous": 0.0, "yaw_coulomb": 0.0}
    assert hypothesis_overrides(v)["tail_seized"] == {"furl_coulomb": 20.0, "furl_viscous": 200.0}
    tuning = ObserverTuning.from_mapping({"seized_furl_coulomb": 2000.0})
    rows = hypothesis_overrides(v, tuning.seized_furl_coulomb)
    assert rows["tail_seized"] == {"furl_coulomb": 2000.0, "furl_viscous": 200.0} and rows["fin_damaged"] == {"vane_area": 0.6}
    assert ObserverTuning().seized_furl_coulomb is None
