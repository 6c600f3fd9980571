"""The constrained fields' length scales: fitted to the hub series' own spectrum (Whittle, IEC's
scale the prior), so that the members' v and w away from the hub, uncorrelated with it, carry the
low-frequency power of the field that made the record (FF16A: TurbSim's L_u 196 m, L_v 65 m)."""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

from furl_twin.analysis import ensemble as E
from furl_twin.analysis.trace import MeasuredTrace
from furl_twin.wind.constrained import IEC_LENGTHS, PointStatistics, integral_time_s, kaimal_length, to_box
from furl_twin.wind.gust import turbulence_scale_m
from furl_twin.wind.turbulent import Turbulent
from paths import SWRT

FF16A = SWRT / "openfast_v5_fullfield"


def test_a_record_that_shows_its_scale_is_fitted_whatever_the_prior():
    """Kaimal u and v of IEC's scales at 18 m (8.1 Λ_1 = 102 m, 2.7 Λ_1 = 34 m) over 30 minutes,
    their knees U / (6 L) above FIT_FROM_HZ: the fit finds them within 10 % from a prior half or
    twice as large."""
    t = np.arange(0.0, 1800.0, 0.05)
    lam = turbulence_scale_m(18.0)
    vel = Turbulent(11.0, 0.18, 1, 250.0, hub_height_m=18.0, window_s=1800.0).velocity3(t)
    box = to_box(vel, math.atan2(vel[:, 1].mean(), vel[:, 0].mean()))
    for k in (0, 1):
        true = IEC_LENGTHS[k] * lam
        for prior in (0.5 * true, 2.0 * true):
            assert kaimal_length(box[:, k], 0.05, 11.0, prior) == pytest.approx(true, rel=0.1)


def test_a_record_without_turbulence_has_no_scale():
    assert kaimal_length(np.full(800, 9.0), 0.05, 9.0, 100.0) is None


def test_ff16a_hub_series_gives_turbsims_scales():
    """FF16A's 125 s hub-point /wind: u's and v's scales within 20 % of TurbSim's (its .sum: the u
    integral scale; v IEC's 2.7/8.1 of it); the autocorrelation up to its first zero, what the record's
    length is checked against, gives a fifth of u's."""
    sums = (FF16A / "FF16A.sum").read_text()
    lu = float(re.search(r"u-component integral scale\s*=\s*([\d.]+)", sums).group(1))
    m = MeasuredTrace.from_bag(FF16A / "SWRT_FF16A.mcap")
    t0, vel = E.hub_series(m, E.FIELD_DT_S)
    trend, resid = E.detrended(vel, E.FIELD_DT_S)
    st = PointStatistics.from_series(resid + trend.mean(axis=0), E.FIELD_DT_S, 34.6189)
    assert st.length_m[0] == pytest.approx(lu, rel=0.2) and st.coherence_scale_m == st.length_m[0]
    assert st.length_m[1] == pytest.approx(lu * IEC_LENGTHS[1] / IEC_LENGTHS[0], rel=0.2)
    assert not st.w_measured and st.length_m[2] == pytest.approx(st.length_m[0] * IEC_LENGTHS[2] / IEC_LENGTHS[0])
    assert integral_time_s(resid[:, 0], E.FIELD_DT_S) * st.u_mean < 0.25 * lu
    assert st.integral_time_s == pytest.approx(integral_time_s(to_box(resid, st.heading_rad)[:, 0], E.FIELD_DT_S))
