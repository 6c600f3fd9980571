"""AeroDyn's unsteady airfoil model in time, over the once-per-revolution cycle of a skewed rotor.

`furl_twin.analysis.ua_steady` takes UnsteadyAero (`UA_Mod = 3`, Beddoes-Leishman with the
Minnema/Pierce changes, `FLookup = True`) at its steady state. In skewed inflow a blade element's
angle of attack and relative speed cycle once per revolution, and the model's states lag them: the
shed-wake indicial terms X₁, X₂, the leading-edge pressure lag D_p, the separation-point lags D_f
and D_fc, the vortex lift. This module runs that model's discrete Kelvin chain (UnsteadyAero.f90,
`ComputeKelvinChain`, `UA_UpdateDiscOtherState`, `UA_CalcOutput`) through the element histories of
the skewed BEM until it is periodic, and returns the lift and drag at every azimuth, so that the
loads of the cycle can be set beside the steady state's and the table's.

What is left out: the pitching moment (it does not enter the hub forces), the model's first-pass
start (the chain starts from its steady state at the first sample), and UA's cut-out above
`UACutout` (the SWRT's blades stay within ±20°). At constant inputs the chain's fixed point is the
closed-form steady state (tested against `ua_steady.steady_coefficients`).
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from furl_twin.analysis.ua_steady import integrate_loads
from furl_twin.errors import ModelError
from furl_twin.model.rotor import skew_bem
from furl_twin.model.rotor.bem import BemOptions, Blade
from furl_twin.model.rotor.unsteady_airfoil import FC_LIMIT, GONZALEZ_FACTOR, UaParameters

_GRID = skew_bem.POLAR_GRID
_H = float(_GRID[1] - _GRID[0])
U_MIN = 0.01  # m/s: UnsteadyAero's floor on the relative speed


class _Airfoils:
    """Per-node tables of the normal and chord force (C_n, C_c with C_d0 removed) on one α grid,
    with the UA constants as arrays, for vectorised lookups."""

    def __init__(self, polars, ua: Sequence[UaParameters]):
        n = len(ua)
        self.cn = np.empty((n, _GRID.size))
        self.cc = np.empty((n, _GRID.size))
        for i, (p, u) in enumerate(zip(polars, ua)):
            cl = np.interp(_GRID, p.alpha, p.cl)
            cd = np.interp(_GRID, p.alpha, p.cd) - u.cd0
            self.cn[i] = cl * np.cos(_GRID) + cd * np.sin(_GRID)
            self.cc[i] = cl * np.sin(_GRID) - cd * np.cos(_GRID)
        for name in ("alpha0", "c_nalpha", "cd0", "t_f0", "t_v0", "t_p", "t_vl", "b1", "b2", "b5",
                     "a1", "a2", "a5", "st_sh", "filt_cutoff", "cn1", "cn2"):
            setattr(self, name, np.array([getattr(u, name) for u in ua], dtype=float))
        self._rows = np.arange(n)

    def _look(self, table, alpha):
        x = (_wrap(alpha) + math.pi) / _H
        i = np.clip(np.floor(x).astype(int), 0, _GRID.size - 2)
        t = x - i
        return table[self._rows, i] * (1.0 - t) + table[self._rows, i + 1] * t

    def f_and_cn_fs(self, alpha, cnc):
        """Separation point f of the table at α (Get_f_from_Lookup, Minnema/Pierce) and the fully
        separated normal force C_n,fs there."""
        ae = _wrap(alpha - self.alpha0)
        cn = self._look(self.cn, alpha)
        den = cnc * ae
        with np.errstate(divide="ignore", invalid="ignore"):
            root = np.where((np.abs(den) > 1e-12) & (cn != 0.0), cn / den, 0.0)
        f = np.minimum((2.0 * np.sqrt(np.maximum(root, 0.0)) - 1.0) ** 2, 1.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            fs = np.where(f < 1.0, (cn - cnc * ae * f) / (1.0 - f), 0.0)
        return f, fs

    def f_c(self, alpha, cnc):
        """Chord-force separation point at α with Gonzalez's offset (Get_f_c_from_Lookup)."""
        a = _wrap(alpha)
        ae = _wrap(a - self.alpha0)
        cc = self._look(self.cc, a)
        den = cnc * ae * np.tan(a)
        with np.errstate(divide="ignore", invalid="ignore"):
            fc = np.minimum(FC_LIMIT, (cc / den + GONZALEZ_FACTOR) ** 2)
        return np.where((np.abs(a) > 1e-12) & (np.abs(ae) > 1e-12) & np.isfinite(fc), fc, FC_LIMIT)


def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _exp_eqn(dt, tau, y_prev, x, x_prev):
    """UnsteadyAero's deficiency function Y = Y₋₁ e^(−Δt/T) + (x − x₋₁) e^(−Δt/2T)."""
    e = -dt / tau
    return y_prev * np.exp(e) + (x - x_prev) * np.exp(0.5 * e)


def periodic_coefficients(alpha, w, chord, polars, ua: Sequence[UaParameters], omega: float,
                          speed_of_sound: float, dt: float = 1e-3, revolutions: int = 3
                          ) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """(c_l, c_d, states) of UnsteadyAero in its periodic state for element histories α, W
    (n_azimuth, nodes) at the azimuths (k + ½)2π/n_azimuth of one revolution at rotor speed Ω
    (rad/s): the chain runs at the step nearest `dt` that puts a whole number of steps between
    azimuth samples (the histories linear between them), `revolutions` revolutions from its
    steady state, and the last one is sampled. `states` holds the sampled f'', f''_c, X₁ + X₂
    and vortex normal force C_n,v. Nodes with W = 0 keep the table."""
    alpha = np.asarray(alpha, dtype=float)
    w = np.asarray(w, dtype=float)
    if alpha.ndim != 2 or w.shape != alpha.shape:
        raise ModelError(f"UA cycle: α and W must be (n_azimuth, nodes) arrays of one shape, got {alpha.shape}, {w.shape}")
    naz, n = alpha.shape
    if len(ua) != n or len(polars) != n or np.size(chord) != n:
        raise ModelError(f"UA cycle: {n} nodes need as many polars, UA sets and chords")
    if not (omega > 0.0 and math.isfinite(omega)):
        raise ModelError(f"UA cycle: rotor speed {omega!r} rad/s must be > 0")
    if not (speed_of_sound > 0.0):
        raise ModelError(f"UA cycle: speed of sound {speed_of_sound!r} must be > 0")
    if int(revolutions) != revolutions or revolutions < 1:
        raise ModelError(f"UA cycle: revolutions {revolutions!r} must be a whole number ≥ 1")
    af = _Airfoils(polars, ua)
    c = np.asarray(chord, dtype=float)
    period = 2.0 * math.pi / omega
    per_sample = max(1, int(math.ceil(period / (naz * dt))))
    steps = naz * per_sample
    h = period / steps
    live = np.all(w > 0.0, axis=0)

    def inputs(k):
        pos = (k % steps) / per_sample
        j0 = int(pos) % naz
        t = pos - int(pos)
        j1 = (j0 + 1) % naz
        da = _wrap(alpha[j1] - alpha[j0])
        return alpha[j0] + t * da, np.maximum(w[j0] + t * (w[j1] - w[j0]), U_MIN)

    a_in, u = inputs(0)
    m = u / speed_of_sound
    bm2 = 1.0 - m * m
    cnc = af.c_nalpha / np.sqrt(bm2)
    f0, _ = af.f_and_cn_fs(a_in, cnc)
    s = {"af": a_in.copy(), "kaf": np.zeros(n), "kqf": np.zeros(n), "qf": np.zeros(n), "q": np.zeros(n),
         "x1": np.zeros(n), "x2": np.zeros(n), "kpa": np.zeros(n), "kpq": np.zeros(n), "dp": np.zeros(n),
         "cnpot": cnc * _wrap(a_in - af.alpha0), "f2": f0, "df": np.zeros(n), "dfc": np.zeros(n),
         "fp": f0, "fpc": af.f_c(a_in, cnc), "cnv": np.zeros(n), "cv": np.zeros(n), "tau": np.zeros(n),
         "sigma1": np.ones(n), "sigma3": np.ones(n)}
    cl_out = np.empty((naz, n))
    cd_out = np.empty((naz, n))
    keep = {"f2": np.empty((naz, n)), "f2c": np.empty((naz, n)), "x12": np.empty((naz, n)), "cnv": np.empty((naz, n))}
    total = steps * int(revolutions)
    for k in range(1, total + 1):
        a_in, u = inputs(k)
        m = u / speed_of_sound
        bm2 = 1.0 - m * m
        bm = np.sqrt(bm2)
        cnc = af.c_nalpha / bm
        ds = 2.0 * u * h / c
        lp = np.exp(-2.0 * math.pi * h * np.maximum(1.0, u) * af.filt_cutoff / math.pi / c)
        a_f = lp * s["af"] + (1.0 - lp) * a_in
        dalpha0 = a_f - af.alpha0
        q = (a_f - s["af"]) / h * c / u
        q_f = lp * s["qf"] + (1.0 - lp) * q
        ka_f = q_f * u / c
        kq_f = lp * s["kqf"] + (1.0 - lp) * (q - s["q"]) / h
        ab = af.a1 * af.b1 + af.a2 * af.b2
        k_alpha = 1.0 / ((1.0 - m) + 0.5 * af.c_nalpha * m * m * bm * ab)
        k_q = 1.0 / ((1.0 - m) + af.c_nalpha * m * m * bm * ab)
        t_i = c / speed_of_sound
        t_alpha, t_q = 0.75 * t_i * k_alpha, 0.75 * t_i * k_q
        t_f = af.t_f0 / s["sigma1"]
        kpa = _exp_eqn(h, t_alpha, s["kpa"], ka_f, s["kaf"])
        kpq = _exp_eqn(h, t_q, s["kpq"], kq_f, s["kqf"])
        cn_nc = 4.0 * t_alpha * (ka_f - kpa) / m - t_q * (kq_f - kpq) / m
        d_af = a_f - s["af"]
        x1 = _exp_eqn(ds * bm2 * af.b1, 1.0, s["x1"], af.a1 * d_af, 0.0)
        x2 = _exp_eqn(ds * bm2 * af.b2, 1.0, s["x2"], af.a2 * d_af, 0.0)
        alpha_e = _wrap(a_f - af.alpha0) - x1 - x2
        cn_circ = cnc * alpha_e
        cc_pot = cn_circ * np.tan(alpha_e + af.alpha0)
        cn_pot = cn_circ + cn_nc
        dp = _exp_eqn(ds, af.t_p, s["dp"], cn_pot, s["cnpot"])
        cn_prime = cn_pot - dp
        alpha_f = cn_prime / cnc + af.alpha0
        fp, _ = af.f_and_cn_fs(alpha_f, cnc)
        df = _exp_eqn(ds, t_f, s["df"], fp, s["fp"])
        f2 = np.clip(fp - df, 0.0, 1.0)
        fpc = af.f_c(alpha_f, cnc)
        dfc = _exp_eqn(ds, af.t_f0, s["dfc"], fpc, s["fpc"])
        f2c = np.maximum(fpc - dfc, 0.0)
        _, cn_fs = af.f_and_cn_fs(alpha_e + af.alpha0, cnc)
        cn_full = cn_nc + cnc * alpha_e * f2 + cn_fs * (1.0 - f2)
        c_v = cn_circ * (1.0 - (0.5 + 0.5 * np.sqrt(f2)) ** 2)
        t_v = af.t_v0 / s["sigma3"]
        decay = (s["tau"] > af.t_vl) & (ka_f * dalpha0 > 0.0)
        cnv = np.maximum(np.where(decay, s["cnv"] * np.exp(-ds / t_v), _exp_eqn(ds, t_v, s["cnv"], c_v, s["cv"])), 0.0)
        tau = s["tau"]
        cn = cn_full + np.where(tau > 0.0, cnv, 0.0)
        cc = cc_pot * (np.sqrt(f2c) - GONZALEZ_FACTOR) + cnv * alpha_e * (1.0 - tau / af.t_vl)
        # other states for the next step (UA_UpdateDiscOtherState, non-Gonzalez branch)
        lesf = (cn_prime > af.cn1) | (cn_prime < af.cn2)
        tesf = f2 < s["f2"]
        vrtx = (tau <= af.t_vl) & (tau > 0.0)
        kaf = ka_f * dalpha0
        sig1 = np.where(kaf < 0.0, 2.0, np.where(~lesf, 1.0, np.where(s["f2"] <= 0.7, 2.0, 1.75)))
        reat = np.where(~lesf, 0.5, 1.0)
        reat = np.where(vrtx, 0.25, reat)
        reat = np.where(kaf > 0.0, 0.75, reat)
        sig1 = np.where(tesf, sig1, reat)
        past = (tau <= 2.0 * af.t_vl) & (tau >= af.t_vl)
        sig3 = np.where(past, np.where(tesf, 3.0, 4.0),
                        np.where(vrtx, np.where(kaf < 0.0, 2.0, 1.0), np.where(kaf < 0.0, 4.0, 1.0)))
        sig3 = np.where(~tesf & (kq_f * dalpha0 < 0.0), 1.0, sig3)
        t_sh = 2.0 * (1.0 - f2) / af.st_sh
        tau = np.where((tau > 0.0) | lesf, tau + ds, tau)
        tau = np.where((tau >= af.t_vl + t_sh) & tesf, 0.0, tau)
        s.update(af=a_f, kaf=ka_f, kqf=kq_f, qf=q_f, q=q, x1=x1, x2=x2, kpa=kpa, kpq=kpq, dp=dp, cnpot=cn_pot,
                 f2=f2, df=df, dfc=dfc, fp=fp, fpc=fpc, cnv=cnv, cv=c_v, tau=tau, sigma1=sig1, sigma3=sig3)
        if k > total - steps and (k - (total - steps)) % per_sample == 0:
            j = ((k - (total - steps)) // per_sample) % naz
            sa, ca = np.sin(a_in), np.cos(a_in)
            cl_out[j] = cn * ca + cc * sa
            cd_out[j] = cn * sa - cc * ca + af.cd0
            keep["f2"][j], keep["f2c"][j], keep["x12"][j], keep["cnv"][j] = f2, f2c, x1 + x2, cnv
    for i in np.flatnonzero(~live):
        cl_out[:, i] = np.interp(alpha[:, i], polars[i].alpha, polars[i].cl)
        cd_out[:, i] = np.interp(alpha[:, i], polars[i].alpha, polars[i].cd)
    return cl_out, cd_out, keep


def rotor_loads(blade: Blade, wind, omega: float, ua: Sequence[UaParameters], speed_of_sound: float,
                pitch: float = 0.0, rho: float = 1.225, options: BemOptions | None = None,
                skew_factor: float = skew_bem.DEFAULT_SKEW_FACTOR, n_azimuth: int = 72,
                dt: float = 1e-3, revolutions: int = 3, fixed_end_nodes: bool = False) -> dict[str, np.ndarray | float]:
    """The skewed BEM's hub loads (as `ua_steady.rotor_loads`) with every element loaded by
    UnsteadyAero through the revolution (`periodic_coefficients`), the induction from the tables
    as in AeroDyn."""
    s = skew_bem.element_states(blade, wind, omega, pitch, options, skew_factor, n_azimuth, fixed_end_nodes)
    cl, cd, _ = periodic_coefficients(s["alpha"], s["w"], s["chord"], blade.polars, ua, omega, speed_of_sound,
                                      dt, revolutions)
    return integrate_loads(blade, s, cl, cd, rho)
