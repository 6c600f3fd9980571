"""compare's building blocks on synthetic signals: cleaning, lag, events, matching, hysteresis."""
from __future__ import annotations

import math

import numpy as np
import pytest

from furl_twin.analysis import metrics as M
from furl_twin.analysis.trace import clean_series


def test_clean_series_counts_and_repairs_every_defect():
    t = np.array([0.0, 0.1, 0.2, 0.15, 0.3, 0.3, 0.4, 0.5, 1.5, 1.6, 1.7, 1.8, 2.0])
    v = np.column_stack([np.arange(t.size, dtype=float), np.zeros(t.size)])
    v[6, 0] = np.nan
    tt, vv, q = clean_series("/x", t, v, max_gap_s=0.5)
    assert q.messages == 13
    assert q.out_of_order == 1  # 0.15 after 0.2
    assert q.duplicates == 1  # the second 0.3
    assert q.missing_values == 1  # the NaN at 0.4
    assert np.all(np.diff(tt) > 0) and q.used == tt.size == 11
    assert q.gaps == [(0.5, 1.5)]
    assert q.median_dt_s == pytest.approx(0.1)
    # 0.3 -> 0.5 (0.4 dropped) and 1.8 -> 2.0 each miss one sample; the gap is not counted as samples
    assert q.missing_samples == 2
    assert vv[list(tt).index(0.15), 0] == 3.0  # the out-of-order sample kept its value


def test_lag_of_a_delayed_signal_and_its_sign():
    t = np.arange(0.0, 120.0, 0.02)
    meas = np.sin(2 * math.pi * t / 17.0) + 0.4 * np.sin(2 * math.pi * t / 5.3)
    late = np.interp(t - 0.37, t, meas)
    seg = np.zeros(t.size, dtype=int)
    lag, lags, r = M.cross_correlation_lag(t, meas, late, seg, 0.02, 5.0)
    assert lag == pytest.approx(0.37, abs=0.01)
    early = np.interp(t + 0.5, t, meas)
    assert M.cross_correlation_lag(t, meas, early, seg, 0.02, 5.0)[0] == pytest.approx(-0.5, abs=0.01)
    assert r.max() <= 1.0 + 1e-12 and lags.size == r.size


def test_lag_is_none_for_a_flat_signal():
    t = np.arange(0.0, 10.0, 0.1)
    assert M.cross_correlation_lag(t, np.sin(t), np.zeros_like(t), np.zeros(t.size, dtype=int), 0.1)[0] is None


def test_metrics_wrap_the_yaw_error_and_report_the_bias_sign():
    t = np.arange(0.0, 50.0, 0.05)
    meas = np.full(t.size, math.radians(179.0))
    twin = np.full(t.size, math.radians(-179.0))  # 2 deg further counter-clockwise, across the ±180 line
    r = M.joint_metrics(t, meas, twin, np.zeros(t.size, dtype=int), 0.05)
    assert r["bias_deg"] == pytest.approx(2.0)
    assert r["rmse_deg"] == pytest.approx(2.0) and r["max_abs_deg"] == pytest.approx(2.0)
    assert r["corr"] is None and r["lag_s"] is None


def test_furl_events_use_the_hysteresis_band_and_segments():
    t = np.arange(0.0, 30.0, 0.1)
    f = np.zeros(t.size)
    f[(t >= 5) & (t < 10)] = 1.0
    f[(t >= 10) & (t < 11)] = 0.55  # dips into the band: still furled
    f[(t >= 11) & (t < 14)] = 1.0
    f[t >= 25] = 1.0  # furled at the end: no return
    seg = np.zeros(t.size, dtype=int)
    ev = M.furl_events(t, f, seg, on=0.8, off=0.5)
    assert len(ev) == 2
    assert ev[0][0] == pytest.approx(4.98, abs=0.05) and ev[0][1] == pytest.approx(13.95, abs=0.06)
    assert ev[1][1] is None
    seg[t >= 12] = 1  # a new segment starting furled: its event has no onset
    ev2 = M.furl_events(t, f, seg, on=0.8, off=0.5)
    assert ev2[1][0] is None and ev2[1][1] is not None


def test_match_events_pairs_nearest_once_and_counts_missed_and_extra():
    meas = [(10.0, 20.0), (50.0, 60.0), (100.0, None)]
    twin = [(11.0, 19.0), (12.0, 13.0), (101.5, 110.0), (300.0, 310.0)]
    m = M.match_events(meas, twin, window_s=5.0)
    assert (m["measured"], m["twin"], m["matched"], m["missed"], m["extra"]) == (3, 4, 2, 1, 2)
    assert m["onset_error_s"]["mean"] == pytest.approx((1.0 + 1.5) / 2)
    assert m["return_error_s"]["max_abs"] == pytest.approx(1.0)  # only the first pair has both returns
    assert [p["twin_onset_s"] for p in m["pairs"]] == [11.0, 101.5]


def test_smoothed_speed_and_hysteresis_speeds():
    t = np.arange(0.0, 100.0, 0.1)
    v = 8.0 + 0.05 * t
    seg = np.zeros(t.size, dtype=int)
    vs = M.smoothed_speed(t, v, seg, 2.0)
    assert np.allclose(vs[20:-20], v[20:-20], atol=1e-9)  # a linear ramp is its own centred mean
    h = M.hysteresis(t, vs, [(20.0, 60.0), (None, 80.0)])
    assert h["v_enter_mps"] == pytest.approx(9.0) and h["v_exit_mps"] == pytest.approx(0.5 * (11.0 + 12.0))
    assert (h["n_onsets"], h["n_returns"]) == (1, 2)


def test_trace_metrics_by_hand_in_the_quantitys_own_units():
    t = np.arange(4.0)
    seg = np.zeros(4, dtype=int)
    meas = np.array([0.0, 1.0, 2.0, 3.0])
    twin = meas + np.array([1.0, -1.0, 1.0, 3.0])
    r = M.trace_metrics(t, meas, twin, seg, 1.0, angle=False)
    assert r["rmse"] == pytest.approx(math.sqrt(3.0))  # (1 + 1 + 1 + 9) / 4
    assert r["bias"] == pytest.approx(1.0) and r["max_abs"] == pytest.approx(3.0)
    assert r["corr"] == pytest.approx(np.corrcoef(meas, twin)[0, 1])


def test_angle_errors_are_wrapped_and_other_quantities_are_not():
    t = np.arange(3.0)
    seg = np.zeros(3, dtype=int)
    meas = np.radians([179.0, -179.0, 10.0])
    twin = np.radians([-179.0, 179.0, 190.0])  # +2°, −2° across the ±180° line; 180° apart
    a = M.trace_metrics(t, meas, twin, seg, 1.0, angle=True)
    assert np.degrees(a["max_abs"]) == pytest.approx(180.0)
    assert np.degrees(a["bias"]) == pytest.approx((2.0 - 2.0 + 180.0) / 3.0)  # π wraps to +π, not −π
    assert np.degrees(a["rmse"]) == pytest.approx(math.sqrt((4.0 + 4.0 + 180.0 ** 2) / 3.0))
    u = M.trace_metrics(t, meas, twin, seg, 1.0, angle=False)
    assert np.degrees(u["max_abs"]) == pytest.approx(358.0)
    small = np.radians([0.1, -0.2, 0.3])
    w, nw = (M.trace_metrics(t, small, 2 * small, seg, 1.0, angle=k) for k in (True, False))
    assert w == pytest.approx(nw, rel=1e-12)  # within ±180° the wrap changes nothing but rounding


def test_no_samples_give_nan_metrics_and_null_json():
    e = np.zeros(0)
    r = M.trace_metrics(e, e, e, np.zeros(0, dtype=int), 0.1)
    assert all(math.isnan(r[k]) for k in ("rmse", "bias", "max_abs", "corr", "lag_s"))
    assert set(M.joint_metrics(e, e, e, np.zeros(0, dtype=int), 0.1).values()) == {None}
