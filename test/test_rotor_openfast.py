"""BEM against OpenFAST (AeroDyn 15 BEMT) on the NREL SWRT: thrust and torque at the same wind
and rotor speed.

The SWRT runs never align the rotor: yaw, the −8° shaft tilt and the 8° upflow leave a skew of
18–39°. The comparison uses the rotor-normal wind V·cos(skew) (AeroDyn's own RtTSR and RtAeroCt
are normalised by it) and only instants of steady wind (before and after the gust, and after the
direction change), where unsteady aerodynamics and rotor acceleration are small. Measured on
the 247 such instants (every 5th sample, both cases): thrust (RtAeroFxh) +2.0 … +4.0 % (mean
+3.0 %), torque (RtAeroMxh) −2.8 … −1.3 % (mean −2.0 %); the residual is AeroDyn's skewed-wake
momentum correction, shear and blade flexibility, which this steady aligned BEM leaves out.
Tolerance: 5 % on every instant, 4 % on the mean.
"""
import math

import numpy as np
import pytest

from furl_twin.io.airfoil import read_openfast_rotor
from furl_twin.model.rotor import bem_solve
from paths import SWRT


def _case(name):
    weio = pytest.importorskip("weio")
    d = SWRT / name
    rot = read_openfast_rotor(d / f"{name}_AeroDyn.dat", d / f"{name}_ElastoDyn.dat")
    rho = float(weio.read(str(d / f"{name}.fst"))["AirDens"])
    df = weio.read(str(d / f"{name}.outb")).toDataFrame()
    t = df["Time_[s]"].to_numpy()
    wind = df[["Wind1VelX_[m/s]", "Wind1VelY_[m/s]", "Wind1VelZ_[m/s]"]].to_numpy()
    speed = np.linalg.norm(wind, axis=1)
    # steady wind: the wind vector has not changed over the last second
    lag = int(round(1.0 / (t[1] - t[0])))
    steady = np.zeros(t.size, bool)
    steady[lag:] = np.linalg.norm(wind[lag:] - wind[:-lag], axis=1) < 1e-3
    skew = np.radians(df["RtSkew_[deg]"].to_numpy())
    return rot, rho, t, speed * np.cos(skew), df["RotSpeed_[rpm]"].to_numpy() * math.pi / 30.0, \
        df["RtAeroFxh_[N]"].to_numpy(), df["RtAeroMxh_[N-m]"].to_numpy(), steady


@pytest.mark.parametrize("name", ["SWRT_YFree_VS_EDG01", "SWRT_YFree_VS_EDC01"])
def test_thrust_and_torque_match_openfast_at_steady_instants(name):
    rot, rho, t, vn, omega, thrust, torque, steady = _case(name)
    assert rho == 1.0  # the SWRT cases run at AirDens = 1 kg/m³
    idx = np.flatnonzero(steady)[::5]
    assert idx.size > 50
    dt, dq = [], []
    for i in idx:
        res = bem_solve(rot.blade, vn[i], omega[i], rot.pitch, rho, rot.options)
        dt.append(res.thrust / thrust[i] - 1.0)
        dq.append(res.torque / torque[i] - 1.0)
    dt, dq = np.array(dt), np.array(dq)
    assert np.all(np.abs(dt) < 0.05), (dt.min(), dt.max())
    assert np.all(np.abs(dq) < 0.05), (dq.min(), dq.max())
    assert abs(dt.mean()) < 0.04 and abs(dq.mean()) < 0.04


def test_openfast_tsr_and_ct_use_the_rotor_normal_wind():
    """Pins the normalisation the comparison relies on: RtTSR = ΩR/(V cos skew), RtAeroCt likewise."""
    weio = pytest.importorskip("weio")
    df = weio.read(str(SWRT / "SWRT_YFree_VS_EDG01" / "SWRT_YFree_VS_EDG01.outb")).toDataFrame()
    rot, rho, t, vn, omega, thrust, torque, steady = _case("SWRT_YFree_VS_EDG01")
    np.testing.assert_allclose(omega * 2.9 / vn, df["RtTSR_[-]"].to_numpy(), rtol=5e-3)
    np.testing.assert_allclose(thrust / (0.5 * rho * math.pi * 2.9 ** 2 * vn ** 2), df["RtAeroCt_[-]"].to_numpy(), rtol=1e-2)
