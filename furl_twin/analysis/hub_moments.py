"""Fit the skewed-BEM rotor's yaw-moment gains to an OpenFAST run's own hub loads.

A rigid, quasi-steady BEM rotor in skewed inflow makes two in-plane hub moments: the skewed-wake
(Pitt/Peters) redistribution and the advancing/retreating blade asymmetry. A flexible rotor with
unsteady aerodynamics (OpenFAST: ElastoDyn blade modes, UA) transmits only part of each to the
nacelle. AeroDyn writes its hub loads (`RtAeroMyh`, `RtAeroMzh`, rotating with the hub); turned into
the non-rotating shaft frame with the rotor azimuth (integrated `RotSpeed`, phase from blade 1
passing the tower at the `TipClrnc1` minima) and averaged over one revolution, their yaw part is
fitted by least squares as

    cos(tilt) · M_z,shaft(OpenFAST)  ≈  g_wake · W  +  g_asym · A

over the quasi-steady samples (|yaw rate| below a bound), where W and A are the twin's two parts at
OpenFAST's state (yaw, furl, rotor speed, 3-D hub wind), taken from the kernel itself
(`Twin.derivatives` with the gains (1, 0) and (0, 1)). The gains go into the config as
`skew_yaw_gain_wake` and `skew_yaw_gain_asymmetry`. The rotor's in-plane side force (along the
shaft frame's lateral axis, which carries it into yaw over the overhang) is fitted the same way as
one gain, `skew_inplane_force_gain`, from `RtAeroFyh`/`RtAeroFzh`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from furl_twin import schema
from furl_twin.errors import FurlTwinError

RPM = 30.0 / math.pi
GAIN_FIELD = "skew_yaw_gain_wake"  # a fitted gain: the rotor model that has it is the one the fit needs


class HubMomentFitError(FurlTwinError):
    """The OpenFAST output cannot pin the gains (missing channels, too few quasi-steady samples)."""


NEEDED = ("RotSpeed", "TipClrnc1", "RtAeroFyh", "RtAeroFzh", "RtAeroMyh", "RtAeroMzh", "NacYawP", "TailFurlP", "Wind1VelX", "Wind1VelY")


@dataclass(frozen=True)
class HubMomentFit:
    """Fitted gains, the samples they came from and how well they fit (N·m)."""

    gain_wake: float
    gain_asymmetry: float
    gain_force: float
    samples: int
    rms_before: float
    rms_after: float
    sources: tuple[str, ...]


def _azimuth_phase(out, t: np.ndarray, az: np.ndarray) -> float:
    """Phase of blade 1 from the TipClrnc1 minima (blade 1 passing the tower, pointing down)."""
    tc = out.channels[[k for k in out.channels if k.lower() == "tipclrnc1"][0]]
    idx = [i for i in range(1, t.size - 1) if tc[i] < tc[i - 1] and tc[i] <= tc[i + 1] and tc[i] < np.median(tc)]
    if len(idx) < 3:
        raise HubMomentFitError(f"{out.path}: fewer than 3 tower passages of blade 1 in TipClrnc1; cannot place the azimuth")
    return float(np.angle(np.mean(np.exp(1j * (math.pi - az[idx])))))


def _integrated_azimuth(out) -> tuple[np.ndarray, np.ndarray]:
    t = out.t
    om = out.si("RotSpeed", "rate")
    return t, np.concatenate([[0.0], np.cumsum(0.5 * (om[1:] + om[:-1]) * np.diff(t))])


def shaft_frame_moments(out, azimuth_from=None) -> dict[str, np.ndarray]:
    """AeroDyn's hub moments of one OpenFAST output in the non-rotating shaft frame, averaged
    over one revolution: {'t', 'my', 'mz', 'fy', 'yaw_rate'} (s, N·m, N·m, N, rad/s). An output
    without TipClrnc1 takes blade 1's azimuth from `azimuth_from`, a run of the same deck that
    starts at the same time in the same state (its first second of RotSpeed the same)."""
    source = out if azimuth_from is None else azimuth_from
    for name in NEEDED:
        src = source if name == "TipClrnc1" else out
        if not src.has(name):
            raise HubMomentFitError(f"{src.path}: hub-moment fit needs channel {name} (has: "
                                    f"{', '.join(list(src.channels)[:30])})")
    t, az = _integrated_azimuth(out)
    if azimuth_from is None:
        psi = az + _azimuth_phase(out, t, az)
    else:
        t_ref, az_ref = _integrated_azimuth(azimuth_from)
        first = t_ref <= t_ref[0] + 1.0
        rpm_here = np.interp(t_ref[first], t, out.channels["RotSpeed"])
        if abs(t_ref[0] - t[0]) > 1e-9 or not np.allclose(rpm_here, azimuth_from.channels["RotSpeed"][first], atol=1e-3):
            raise HubMomentFitError(f"{out.path}: cannot take the azimuth from {azimuth_from.path}: the runs do not "
                                    "start at the same time in the same state")
        psi = az + _azimuth_phase(azimuth_from, t_ref, az_ref)
    myh, mzh = out.si("RtAeroMyh", "moment"), out.si("RtAeroMzh", "moment")
    my = np.cos(psi) * myh - np.sin(psi) * mzh
    mz = np.sin(psi) * myh + np.cos(psi) * mzh
    fy = np.cos(psi) * out.si("RtAeroFyh", "force") - np.sin(psi) * out.si("RtAeroFzh", "force")
    dt = float(np.median(np.diff(t)))
    om = out.si("RotSpeed", "rate")
    n = max(1, int(round(2.0 * math.pi / max(float(np.median(om)), 1e-6) / dt)))
    kernel = np.ones(n) / n
    yaw = out.si("NacYawP", "angle")
    return {"t": t, "my": np.convolve(my, kernel, mode="same"), "mz": np.convolve(mz, kernel, mode="same"),
            "fy": np.convolve(fy, kernel, mode="same"),
            "yaw_rate": np.gradient(yaw, t), "n": n}


@dataclass(frozen=True)
class YawRateResponse:
    """How the rotor's hub loads change with the yaw rate, OpenFAST's against the twin's at the same
    states: slopes of the in-plane hub yaw moment (N·m·s/rad) and side force (N·s/rad)."""

    openfast_moment: float
    twin_moment: float
    openfast_force: float
    twin_force: float
    static_scale: float  # OpenFAST's hub yaw moment over the twin's at zero yaw rate, fitted with the slope
    samples: int
    max_rate: float  # rad/s


class _TwinAtOpenFast:
    """The twin's rotor at the samples of one OpenFAST output (its yaw, furl, furl rate, rotor
    speed and 3-D hub wind, the yaw rate as given): the in-plane hub yaw moment, the rotor's yaw
    moment less its hub force's (flapping blades tilt the thrust with the moments, so the force part
    changes with them), and the side force."""

    def __init__(self, out, hm: dict, every_s: float):
        from furl_twin.io.openfast import output_series
        from furl_twin.sim.twin import OUT_NAMES

        self.s = output_series(out)
        t = hm["t"]
        self.wz = self.s.wind_z if self.s.wind_z is not None else np.zeros_like(t)
        half = hm["n"] // 2 + 1
        self.samples = range(half, t.size - half, max(1, int(round(every_s / float(np.median(np.diff(t)))))))
        self._iq = OUT_NAMES.index("yaw_moment_rotor") - 6
        self._ifx, self._ify = OUT_NAMES.index("force_x") - 6, OUT_NAMES.index("force_y") - 6

    def state(self, i: int, rate: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        s = self.s
        return (np.array([[s.yaw[i], s.furl[i], rate, s.furl_rate[i], s.rotor_speed[i], 0.0]]),
                np.array([[s.wind_xy[i, 0], s.wind_xy[i, 1], self.wz[i]]]))

    def hub(self, twin, i: int, rate: float = 0.0) -> tuple[float, float]:
        """(in-plane hub yaw moment N·m, side force N) of `twin` at sample i."""
        from furl_twin.model import params as P

        a = twin.derivatives(*self.state(i, rate))[1][0]
        rcx, rcy = twin.params[0, P.RC], twin.params[0, P.RC + 1]
        return float(a[self._iq]) - (rcx * float(a[self._ify]) - rcy * float(a[self._ifx])), float(a[self._ify])


def _shaft_torque_twin(spec):
    """The twin whose in-plane hub moment is the shaft torque's part alone: rigid blades, no gains
    (flapping blades add in-plane moments of their own, from their coning and pitched mode)."""
    from furl_twin.sim.twin import Twin

    return Twin(spec.with_values(skew_yaw_gain_wake=0.0, skew_yaw_gain_asymmetry=0.0, blade_flap="rigid"))


def yaw_rate_response(spec, out, azimuth_from=None, every_s: float = 0.08) -> YawRateResponse:
    """Split OpenFAST's rotor hub yaw moment and side force into a part the twin makes at the same
    state at zero yaw rate and a part proportional to the yaw rate (least squares,
    M_OF ≈ a·M_twin(θ̇ = 0) + D_OF θ̇), beside the twin's own slope M_twin(θ̇) − M_twin(0): the yaw damping
    of the rotor, which sets how the nacelle follows a direction change."""
    from furl_twin.sim.twin import Twin

    if not schema.field_active(spec.values, GAIN_FIELD):
        raise HubMomentFitError("yaw-rate response: the config's rotor_aero must be 'skewed_bem'")
    hm = shaft_frame_moments(out, azimuth_from)
    at = _TwinAtOpenFast(out, hm, every_s)
    tw = Twin(spec)
    base = _shaft_torque_twin(spec)
    tilt = math.radians(spec.values.get("shaft_tilt_deg", 0.0))
    rows = []
    for i in at.samples:
        rate = hm["yaw_rate"][i]
        (m_rate, f_rate), (m_0, f_0) = at.hub(tw, i, rate), at.hub(tw, i)
        # the in-plane hub moment alone: less the shaft torque's part, which AeroDyn's Myh/Mzh leave out
        torque_part = at.hub(base, i)[0]
        rows.append((rate, math.cos(tilt) * hm["mz"][i], hm["fy"][i], m_rate - torque_part, m_0 - torque_part,
                     f_rate, f_0))
    r = np.asarray(rows)
    if r.shape[0] < 8 or np.ptp(r[:, 0]) < math.radians(2.0):
        raise HubMomentFitError(f"{out.path}: yaw-rate response needs a run whose yaw rate varies by 2 deg/s or more")
    fit_m = np.linalg.lstsq(np.c_[r[:, 4], r[:, 0]], r[:, 1], rcond=None)[0]
    fit_f = np.linalg.lstsq(np.c_[r[:, 6], r[:, 0]], r[:, 2], rcond=None)[0]
    own_m = float(np.linalg.lstsq(r[:, :1], r[:, 3] - r[:, 4], rcond=None)[0][0])
    own_f = float(np.linalg.lstsq(r[:, :1], r[:, 5] - r[:, 6], rcond=None)[0][0])
    return YawRateResponse(float(-fit_m[1]), -own_m, float(fit_f[1]), own_f, float(fit_m[0]), int(r.shape[0]),
                           float(np.abs(r[:, 0]).max()))


def quasi_steady_samples(spec, out, max_yaw_rate_deg_s: float = 1.5, every_s: float = 0.25) -> list[dict]:
    """The quasi-steady samples of one OpenFAST output that `fit_yaw_gains` fits (|yaw rate| below
    the bound), each with OpenFAST's state (yaw rad, 3-D hub wind m/s in the world, rotor speed and
    yaw rate rad/s), its in-plane hub yaw moment cos(tilt)·M_z,shaft (N·m, `shaft_frame_moments`), and
    the twin's at the same state (`twin`: with the yaw rate; `twin_rate_part`: what the yaw rate adds):
    to set another rotor model beside both."""
    from furl_twin.sim.twin import Twin

    hm = shaft_frame_moments(out)
    at = _TwinAtOpenFast(out, hm, every_s)
    tw, torque = Twin(spec), _shaft_torque_twin(spec)
    tilt = math.radians(spec.values.get("shaft_tilt_deg", 0.0))
    rows = []
    for i in at.samples:
        rate = float(hm["yaw_rate"][i])
        if abs(math.degrees(rate)) > max_yaw_rate_deg_s:
            continue
        with_rate = at.hub(tw, i, rate)[0] - at.hub(torque, i, rate)[0]
        still = at.hub(tw, i)[0] - at.hub(torque, i)[0]
        x, w = at.state(i, rate)
        rows.append({"t": float(hm["t"][i]), "yaw": float(x[0, 0]), "wind": w[0].copy(), "rotor_speed": float(x[0, 4]),
                     "yaw_rate": rate, "openfast": math.cos(tilt) * float(hm["mz"][i]), "twin": with_rate,
                     "twin_rate_part": with_rate - still})
    return rows


def fit_yaw_gains(spec, outputs, max_yaw_rate_deg_s: float = 1.5, every_s: float = 0.25) -> HubMomentFit:
    """Least-squares gains of the twin's two in-plane yaw moments against OpenFAST's (module docstring)."""
    from furl_twin.sim.twin import Twin

    if not schema.field_active(spec.values, GAIN_FIELD):
        raise HubMomentFitError("hub-moment fit: the config's rotor_aero must be 'skewed_bem'")
    twins = [Twin(spec.with_values(skew_yaw_gain_wake=gw, skew_yaw_gain_asymmetry=ga, skew_inplane_force_gain=1.0))
             for gw, ga in ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0))]
    torque = _shaft_torque_twin(spec)
    tilt = math.radians(spec.values.get("shaft_tilt_deg", 0.0))
    rows, target, side_of, states = [], [], [], []
    for out in outputs:
        hm = shaft_frame_moments(out)
        at = _TwinAtOpenFast(out, hm, every_s)
        for i in at.samples:
            if abs(math.degrees(hm["yaw_rate"][i])) > max_yaw_rate_deg_s:
                continue
            q = [at.hub(tw, i)[0] for tw in twins]
            rows.append((q[1] - q[0], q[2] - q[0]))
            # what the gains do not scale: flapping blades' own in-plane moments (coning, pitched mode)
            target.append(math.cos(tilt) * hm["mz"][i] - (q[0] - at.hub(torque, i)[0]))
            states.append((at, i))
            side_of.append(hm["fy"][i])
    if len(rows) < 4:
        raise HubMomentFitError(f"hub-moment fit: only {len(rows)} quasi-steady samples (|yaw rate| < "
                            f"{max_yaw_rate_deg_s:g} deg/s); need at least 4")
    a, y = np.asarray(rows), np.asarray(target)
    gains, *_ = np.linalg.lstsq(a, y, rcond=None)
    if not np.all(np.isfinite(gains)) or np.any(gains < 0.0) or np.any(gains > 2.0):
        raise HubMomentFitError(f"hub-moment fit: gains {gains[0]:.3g}, {gains[1]:.3g} fall outside [0, 2]; "
                            "the run does not pin them (too little skew or yaw variation)")
    before = float(np.sqrt(np.mean((a.sum(axis=1) - y) ** 2)))
    after = float(np.sqrt(np.mean((a @ gains - y) ** 2)))
    # side force (nacelle-lateral = shaft-lateral: the shaft tilts about it) = the thrust's tilt with
    # the fitted moments + gain × the rigid in-plane force
    gw, ga = float(gains[0]), float(gains[1])
    base, unit = (Twin(spec.with_values(skew_yaw_gain_wake=gw, skew_yaw_gain_asymmetry=ga, skew_inplane_force_gain=g))
                  for g in (0.0, 1.0))
    f0 = np.array([at.hub(base, i)[1] for at, i in states])
    fs = np.array([at.hub(unit, i)[1] for at, i in states]) - f0
    fo = np.asarray(side_of) - f0
    gain_force = float(fs @ fo / (fs @ fs)) if fs @ fs > 0.0 else 1.0
    if not (math.isfinite(gain_force) and 0.0 <= gain_force <= 3.0):
        raise HubMomentFitError(f"hub-moment fit: side-force gain {gain_force:.3g} falls outside [0, 3]")
    return HubMomentFit(float(gains[0]), float(gains[1]), gain_force, len(rows), before, after,
                        tuple(str(o.path.name) for o in outputs))


def import_fitted(fst_path, yaml_path, outputs, command: str = "", blade_flap: str = "auto"):
    """`import-openfast --rotor-aero skewed_bem --fit-hub-moments OUTB…`: import the deck, fit the two
    yaw gains to the outputs' hub loads, write them (with where they came from) into the config.
    Returns (ImportedDeck, HubMomentFit)."""
    from furl_twin.io.config import load_config
    from furl_twin.io.openfast import read_output
    from furl_twin.io.openfast_import import import_openfast, rewrite_imported

    imp = import_openfast(fst_path, yaml_path, command=command, rotor_aero="skewed_bem", blade_flap=blade_flap)
    fit = fit_yaw_gains(load_config(yaml_path), [read_output(p) for p in outputs])
    note = (f"fitted to AeroDyn's hub yaw moment in {', '.join(fit.sources)} ({fit.samples} quasi-steady samples; "
            f"rms {fit.rms_before:.0f} -> {fit.rms_after:.0f} N·m)")
    rewrite_imported(imp, yaml_path, {"skew_yaw_gain_wake": round(fit.gain_wake, 4),
                                      "skew_yaw_gain_asymmetry": round(fit.gain_asymmetry, 4),
                                      "skew_inplane_force_gain": round(fit.gain_force, 4)},
                     {"skew_yaw_gain_wake": "skewed-wake part: " + note,
                      "skew_yaw_gain_asymmetry": "blade-asymmetry part: " + note,
                      "skew_inplane_force_gain": f"side force fitted to AeroDyn's in-plane hub force in {', '.join(fit.sources)}"})
    load_config(yaml_path)
    return imp, fit
