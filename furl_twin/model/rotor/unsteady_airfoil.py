"""The steady state of AeroDyn's unsteady airfoil model (UnsteadyAero, `UA_Mod = 3`, `FLookup`).

AeroDyn's BEMT solves each element's induction with the airfoil table and then, with `UA_Mod > 0`,
takes the element's lift and drag from UnsteadyAero (BEMT.f90, `BEMT_CalcOutput`). With
`UA_Mod = 3` (Beddoes-Leishman, Minnema/Pierce) and `FLookup = True` the steady state of that model
at angle of attack α, relative Mach number M (W / SpdSound) and the table's own constants α₀,
C_nα, C_d0 (UnsteadyAero.f90, `ComputeKelvinChain`, `UA_CalcOutput`) is

    C_nα,c = C_nα / √(1 − M²),   α_e = α − α₀
    C_n = the table's C_n = c_l cos α + (c_d − C_d0) sin α    (its f lookup reproduces it while f < 1;
                                                             C_nα,c α_e where f is held at 1)
    C_c = C_nα,c α_e tan α (√f_c − 0.2),   f_c = min(1.44, (C_c,table / (C_nα,c α_e tan α) + 0.2)²)
    c_l = C_n cos α + C_c sin α,   c_d = C_n sin α − C_c cos α + C_d0

so it returns the table as long as the chord force C_c,table = c_l sin α − (c_d − C_d0) cos α stays
within the potential-flow value C_nα,c α_e tan α; where the table's chord force is more negative
(its drag higher than the attached-flow chord force allows) the model holds C_c at that value and
its drag is lower than the table's. Its states are taken settled: through a skewed rotor's
once-per-revolution cycle they stay within a few per cent of it (furl_twin.analysis.ua_dynamic).

`station_coefficients` tabulates it per blade station for the skewed-BEM tables
(`rotor_aero: skewed_bem`, `skew_airfoil_loads: ua_steady`), each station at the Mach number of
its rotational speed Ωr.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numba import njit, prange

from furl_twin.errors import ModelError
from furl_twin.model.polar import wrap_scalar

# AeroDyn's defaults of the dynamic Beddoes-Leishman constants (AirfoilInfo.f90), for "default" entries
UA_DEFAULTS = {"t_f0": 3.0, "t_v0": 6.0, "t_p": 1.7, "t_vl": 11.0, "b1": 0.14, "b2": 0.53, "b5": 5.0,
               "a1": 0.3, "a2": 0.7, "a5": 1.0, "st_sh": 0.19, "filtcutoff": 0.5}


@dataclass(frozen=True)
class UaParameters:
    """The unsteady-aerodynamics constants of an airfoil file's first table: zero-lift angle alpha0
    (rad), normal-force slope C_nalpha (1/rad) and zero-lift drag Cd0 fix UnsteadyAero's steady
    state (furl_twin.analysis.ua_steady); the rest its dynamics (furl_twin.analysis.ua_dynamic):
    time constants in semichords, indicial-response constants, the critical normal forces of
    leading-edge separation Cn1 > 0 > Cn2 and the filter's reduced cut-off frequency."""

    alpha0: float
    c_nalpha: float
    cd0: float
    t_f0: float = UA_DEFAULTS["t_f0"]
    t_v0: float = UA_DEFAULTS["t_v0"]
    t_p: float = UA_DEFAULTS["t_p"]
    t_vl: float = UA_DEFAULTS["t_vl"]
    b1: float = UA_DEFAULTS["b1"]
    b2: float = UA_DEFAULTS["b2"]
    b5: float = UA_DEFAULTS["b5"]
    a1: float = UA_DEFAULTS["a1"]
    a2: float = UA_DEFAULTS["a2"]
    a5: float = UA_DEFAULTS["a5"]
    st_sh: float = UA_DEFAULTS["st_sh"]
    filt_cutoff: float = UA_DEFAULTS["filtcutoff"]
    cn1: float = math.inf
    cn2: float = -math.inf


GONZALEZ_FACTOR = 0.2  # UnsteadyAero's offset on √f_c (its Eqn 1.40 with FLookup)
FC_LIMIT = (1.0 + GONZALEZ_FACTOR) ** 2


def steady_coefficients(alpha, cl, cd, ua: UaParameters, mach=0.0) -> tuple[np.ndarray, np.ndarray]:
    """(c_l, c_d) of UnsteadyAero's steady state (UA_Mod 3, FLookup) at angles α (rad) where the
    table gives cl, cd, at relative Mach number `mach` (0 ≤ M < 1); broadcasts."""
    a, l, d, m = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (alpha, cl, cd, mach)))
    if np.any(~np.isfinite(m)) or np.any(m < 0.0) or np.any(m >= 1.0):
        raise ModelError(f"UA steady state: Mach number must be in [0, 1), got {np.max(m):g}")
    cnc = ua.c_nalpha / np.sqrt(1.0 - m * m)
    ae = (a - ua.alpha0 + math.pi) % (2.0 * math.pi) - math.pi
    sa, ca = np.sin(a), np.cos(a)
    cn_tab = l * ca + (d - ua.cd0) * sa
    lin = cnc * ae
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(np.abs(lin) > 1e-12, cn_tab / lin, 0.0)
    f = np.minimum((2.0 * np.sqrt(np.maximum(ratio, 0.0)) - 1.0) ** 2, 1.0)
    cn = np.where(f < 1.0, cn_tab, lin)
    cc_tab = l * sa - (d - ua.cd0) * ca
    pot = lin * np.tan(a)
    with np.errstate(divide="ignore", invalid="ignore"):
        fc = np.where((np.abs(a) > 1e-12) & (np.abs(pot) > 1e-15),
                      np.minimum(FC_LIMIT, (cc_tab / pot + GONZALEZ_FACTOR) ** 2), FC_LIMIT)
    cc = pot * (np.sqrt(fc) - GONZALEZ_FACTOR)
    return cn * ca + cc * sa, cn * sa - cc * ca + ua.cd0




def station_coefficients(polars, ua: Sequence[UaParameters], r, tip_radius: float, tip_mach: float,
                         grid) -> tuple[np.ndarray, np.ndarray]:
    """(c_l, c_d), each (stations, grid.size): the steady state of each station's polar on the α
    grid (rad) at the Mach number tip_mach·r/R of its rotational speed."""
    r = np.asarray(r, dtype=float)
    if len(ua) != r.size or len(polars) != r.size:
        raise ModelError(f"UA steady state: {len(ua)} UA constant sets and {len(polars)} polars for {r.size} stations")
    if not (math.isfinite(tip_mach) and 0.0 <= tip_mach < 1.0) or not tip_radius > 0.0:
        raise ModelError(f"UA steady state: tip Mach number {tip_mach!r} must be in [0, 1)")
    grid = np.asarray(grid, dtype=float)
    cl = np.empty((r.size, grid.size))
    cd = np.empty((r.size, grid.size))
    for i, (p, u) in enumerate(zip(polars, ua)):
        mach = min(tip_mach * r[i] / tip_radius, 0.99)
        cl[i], cd[i] = steady_coefficients(grid, np.interp(grid, p.alpha, p.cl), np.interp(grid, p.alpha, p.cd), u, mach)
    return cl, cd


# ---- UnsteadyAero in time (its discrete Kelvin chain) -------------------------------------------
# A skewed rotor's elements cycle once per revolution, and UnsteadyAero's states lag them: the
# shed-wake terms X₁, X₂, the filter on α, the pressure lag D_p, the separation lags D_f, D_fc,
# the vortex force. `cycle` runs the chain of `UA_Mod = 3` (UnsteadyAero.f90: ComputeKelvinChain,
# UA_UpdateDiscOtherState's non-Gonzalez σ₁/σ₃/τ_V logic, UA_CalcOutput; no pitching moment, no
# cut-out above UACutout) through each node's periodic α, W at AeroDyn's time step until periodic.
# At constant inputs its fixed point is `steady_coefficients`.
(C_ALPHA0, C_CNA, C_CD0, C_TF0, C_TV0, C_TP, C_TVL, C_B1, C_B2, C_A1, C_A2, C_STSH, C_FILT, C_CN1,
 C_CN2) = range(15)
U_MIN = 0.01  # m/s: UnsteadyAero's floor on the relative speed
MACH_LIMIT = 0.9  # the chain is not run above it (AeroDyn stops at Mach 1)


def constants(ua: Sequence[UaParameters]) -> np.ndarray:
    """The chain's constants, one row per UaParameters (C_* columns)."""
    return np.array([[u.alpha0, u.c_nalpha, u.cd0, u.t_f0, u.t_v0, u.t_p, u.t_vl, u.b1, u.b2, u.a1, u.a2,
                      u.st_sh, u.filt_cutoff, u.cn1, u.cn2] for u in ua], dtype=float).reshape(len(ua), 15)


def force_tables(polars, ua: Sequence[UaParameters], grid) -> tuple[np.ndarray, np.ndarray]:
    """Normal and chord force of each polar with its C_d0 removed (UnsteadyAero's lookups), on the
    uniform α grid (rad): (C_n, C_c), each (len(polars), grid.size)."""
    grid = np.asarray(grid, dtype=float)
    cn = np.empty((len(polars), grid.size))
    cc = np.empty((len(polars), grid.size))
    for i, (p, u) in enumerate(zip(polars, ua)):
        cl = np.interp(grid, p.alpha, p.cl)
        cd = np.interp(grid, p.alpha, p.cd) - u.cd0
        cn[i] = cl * np.cos(grid) + cd * np.sin(grid)
        cc[i] = cl * np.sin(grid) - cd * np.cos(grid)
    return cn, cc


_wrap = njit(cache=True)(wrap_scalar)


@njit(cache=True)
def _look(tab, row, a, g0, dg, ng):
    x = (_wrap(a) - g0) / dg
    i = int(math.floor(x))
    if i < 0:
        i = 0
    elif i > ng - 2:
        i = ng - 2
    t = x - i
    return tab[row, i] * (1.0 - t) + tab[row, i + 1] * t


@njit(cache=True)
def _f_st(cn_t, row, a, alpha0, cnc, g0, dg, ng):
    """(f, C_n,fs) of the table at α: Get_f_from_Lookup (Minnema/Pierce)."""
    ae = _wrap(a - alpha0)
    cn = _look(cn_t, row, a, g0, dg, ng)
    den = cnc * ae
    root = cn / den if abs(den) > 1e-12 and cn != 0.0 else 0.0
    if root < 0.0:
        root = 0.0
    f = (2.0 * math.sqrt(root) - 1.0) ** 2
    if f > 1.0:
        f = 1.0
    fs = (cn - cnc * ae * f) / (1.0 - f) if f < 1.0 else 0.0
    return f, fs


@njit(cache=True)
def _f_c(cc_t, row, a, alpha0, cnc, g0, dg, ng):
    """Chord-force separation point with Gonzalez's offset: Get_f_c_from_Lookup."""
    a = _wrap(a)
    ae = _wrap(a - alpha0)
    if abs(a) <= 1e-12 or abs(ae) <= 1e-12:
        return FC_LIMIT
    den = cnc * ae * math.tan(a)
    if den == 0.0:
        return FC_LIMIT
    fc = (_look(cc_t, row, a, g0, dg, ng) / den + GONZALEZ_FACTOR) ** 2
    return fc if fc < FC_LIMIT else FC_LIMIT


@njit(cache=True)
def _exp_eqn(dt, tau, y_prev, x, x_prev):
    e = -dt / tau
    return y_prev * math.exp(e) + (x - x_prev) * math.exp(0.5 * e)


# the chain's inputs at each step of a revolution, which repeat every revolution (`_inputs`): α, W,
# Mach number, C_nα,c, Δs, the filter's pole, T_α, T_q and the decays exp(−Δt/τ), exp(−Δt/2τ) of the
# lags whose τ does not depend on the state (I_E + 2k, I_E + 2k + 1: K′_α, K′_q, X₁, X₂, D_p, D_fc)
I_A, I_U, I_M, I_CNC, I_DS, I_LP, I_TA, I_TQ, I_E = range(9)
N_IN = I_E + 12


@njit(cache=True)
def _decay(buf, n, s, dt, tau):
    """exp(−dt/τ), exp(−dt/2τ) into buf[I_E + 2n], buf[I_E + 2n + 1] at step s (`_exp_eqn`'s factors)."""
    e = -dt / tau
    buf[I_E + 2 * n, s] = math.exp(e)
    buf[I_E + 2 * n + 1, s] = math.exp(0.5 * e)


@njit(cache=True)
def _inputs(alpha, w, c, k, h, a_s, per_sample, buf):
    """The chain's inputs (N_IN, naz·per_sample) at each step of a revolution into buf (I_* rows)."""
    naz = alpha.shape[0]
    steps = naz * per_sample
    cna = k[C_CNA]
    ab = k[C_A1] * k[C_B1] + k[C_A2] * k[C_B2]
    for s in range(steps):
        pos = s / per_sample
        j0 = int(pos)  # < naz: s < naz·per_sample
        t = pos - j0
        j1 = j0 + 1 if j0 + 1 < naz else 0
        a_in = alpha[j0] + t * _wrap(alpha[j1] - alpha[j0])
        u = w[j0] + t * (w[j1] - w[j0])
        if u < U_MIN:
            u = U_MIN
        m = u / a_s
        bm2 = 1.0 - m * m
        bm = math.sqrt(bm2)
        ds = 2.0 * u * h / c
        k_alpha = 1.0 / ((1.0 - m) + 0.5 * cna * m * m * bm * ab)
        k_q = 1.0 / ((1.0 - m) + cna * m * m * bm * ab)
        t_i = c / a_s
        t_alpha, t_q = 0.75 * t_i * k_alpha, 0.75 * t_i * k_q
        buf[I_A, s], buf[I_U, s], buf[I_M, s], buf[I_CNC, s], buf[I_DS, s] = a_in, u, m, cna / bm, ds
        buf[I_LP, s] = math.exp(-2.0 * math.pi * h * max(1.0, u) * k[C_FILT] / math.pi / c)
        buf[I_TA, s], buf[I_TQ, s] = t_alpha, t_q
        _decay(buf, 0, s, h, t_alpha)
        _decay(buf, 1, s, h, t_q)
        _decay(buf, 2, s, ds * bm2 * k[C_B1], 1.0)
        _decay(buf, 3, s, ds * bm2 * k[C_B2], 1.0)
        _decay(buf, 4, s, ds, k[C_TP])
        _decay(buf, 5, s, ds, k[C_TF0])


@njit(cache=True)
def _lag(buf, n, s, y_prev, x, x_prev):
    """`_exp_eqn` with the decays of lag n at step s from `_inputs`."""
    return y_prev * buf[I_E + 2 * n, s] + (x - x_prev) * buf[I_E + 2 * n + 1, s]


@njit(cache=True)
def _chain(alpha, w, c, cn_t, cc_t, row, k, h, a_s, per_sample, revolutions, g0, dg, ng, out_cl, out_cd):
    """One node: α, W (n_azimuth,) over a revolution, linear between samples; `revolutions`
    revolutions at step h (per_sample steps between samples) from the steady state; the last one's
    (c_l, c_d) at the samples into out_cl, out_cd."""
    naz = alpha.shape[0]
    steps = naz * per_sample
    buf = np.empty((N_IN, steps))
    _inputs(alpha, w, c, k, h, a_s, per_sample, buf)
    alpha0, cd0 = k[C_ALPHA0], k[C_CD0]
    a_in = alpha[0]
    u = max(w[0], U_MIN)
    m = u / a_s
    cnc = k[C_CNA] / math.sqrt(1.0 - m * m)
    f0, _ = _f_st(cn_t, row, a_in, alpha0, cnc, g0, dg, ng)
    s_af, s_kaf, s_kqf, s_qf, s_q = a_in, 0.0, 0.0, 0.0, 0.0
    s_x1, s_x2, s_kpa, s_kpq, s_dp = 0.0, 0.0, 0.0, 0.0, 0.0
    s_cnpot = cnc * _wrap(a_in - alpha0)
    s_f2, s_df, s_dfc, s_fp = f0, 0.0, 0.0, f0
    s_fpc = _f_c(cc_t, row, a_in, alpha0, cnc, g0, dg, ng)
    s_cnv, s_cv, s_tau, s_sig1, s_sig3 = 0.0, 0.0, 0.0, 1.0, 1.0
    ended = (s_af, s_kaf, s_kqf, s_qf, s_q, s_x1, s_x2, s_kpa, s_kpq, s_dp, s_cnpot, s_f2, s_df, s_dfc, s_fp, s_fpc,
             s_cnv, s_cv, s_tau, s_sig1, s_sig3)
    for _ in range(revolutions):
        sub = 0
        for n in range(1, steps + 1):
            s = n if n < steps else 0  # a revolution's steps 1 … steps − 1, then 0 (its start)
            a_in, u, m, cnc, ds = buf[I_A, s], buf[I_U, s], buf[I_M, s], buf[I_CNC, s], buf[I_DS, s]
            lp = buf[I_LP, s]
            a_f = lp * s_af + (1.0 - lp) * a_in
            dalpha0 = a_f - alpha0
            q = (a_f - s_af) / h * c / u
            q_f = lp * s_qf + (1.0 - lp) * q
            ka_f = q_f * u / c
            kq_f = lp * s_kqf + (1.0 - lp) * (q - s_q) / h
            t_alpha, t_q = buf[I_TA, s], buf[I_TQ, s]
            t_f = k[C_TF0] / s_sig1
            kpa = _lag(buf, 0, s, s_kpa, ka_f, s_kaf)
            kpq = _lag(buf, 1, s, s_kpq, kq_f, s_kqf)
            cn_nc = 4.0 * t_alpha * (ka_f - kpa) / m - t_q * (kq_f - kpq) / m
            d_af = a_f - s_af
            x1 = _lag(buf, 2, s, s_x1, k[C_A1] * d_af, 0.0)
            x2 = _lag(buf, 3, s, s_x2, k[C_A2] * d_af, 0.0)
            alpha_e = _wrap(a_f - alpha0) - x1 - x2
            cn_circ = cnc * alpha_e
            cc_pot = cn_circ * math.tan(alpha_e + alpha0)
            cn_pot = cn_circ + cn_nc
            dp = _lag(buf, 4, s, s_dp, cn_pot, s_cnpot)
            cn_prime = cn_pot - dp
            alpha_f = cn_prime / cnc + alpha0
            fp, _ = _f_st(cn_t, row, alpha_f, alpha0, cnc, g0, dg, ng)
            df = _exp_eqn(ds, t_f, s_df, fp, s_fp)
            f2 = min(max(fp - df, 0.0), 1.0)
            fpc = _f_c(cc_t, row, alpha_f, alpha0, cnc, g0, dg, ng)
            dfc = _lag(buf, 5, s, s_dfc, fpc, s_fpc)
            f2c = max(fpc - dfc, 0.0)
            _, cn_fs = _f_st(cn_t, row, alpha_e + alpha0, alpha0, cnc, g0, dg, ng)
            cn_full = cn_nc + cnc * alpha_e * f2 + cn_fs * (1.0 - f2)
            c_v = cn_circ * (1.0 - (0.5 + 0.5 * math.sqrt(f2)) ** 2)
            t_v = k[C_TV0] / s_sig3
            if s_tau > k[C_TVL] and ka_f * dalpha0 > 0.0:
                cnv = s_cnv * math.exp(-ds / t_v)
            else:
                cnv = _exp_eqn(ds, t_v, s_cnv, c_v, s_cv)
            cnv = max(cnv, 0.0)
            tau = s_tau
            cn = cn_full + (cnv if tau > 0.0 else 0.0)
            cc = cc_pot * (math.sqrt(f2c) - GONZALEZ_FACTOR) + cnv * alpha_e * (1.0 - tau / k[C_TVL])
            # the other states for the next step (UA_UpdateDiscOtherState, non-Gonzalez branch)
            lesf = cn_prime > k[C_CN1] or cn_prime < k[C_CN2]
            tesf = f2 < s_f2
            vrtx = tau <= k[C_TVL] and tau > 0.0
            kaf = ka_f * dalpha0
            if tesf:
                if kaf < 0.0:
                    sig1 = 2.0
                elif not lesf:
                    sig1 = 1.0
                elif s_f2 <= 0.7:
                    sig1 = 2.0
                else:
                    sig1 = 1.75
            else:
                sig1 = 0.5 if not lesf else 1.0
                if vrtx:
                    sig1 = 0.25
                if kaf > 0.0:
                    sig1 = 0.75
            sig3 = 1.0
            if k[C_TVL] <= tau <= 2.0 * k[C_TVL]:
                sig3 = 3.0 if tesf else 4.0
            elif vrtx:
                sig3 = 2.0 if kaf < 0.0 else 1.0
            elif kaf < 0.0:
                sig3 = 4.0
            if not tesf and kq_f * dalpha0 < 0.0:
                sig3 = 1.0
            t_sh = 2.0 * (1.0 - f2) / k[C_STSH]
            if tau > 0.0 or lesf:
                tau = tau + ds
            if tau >= k[C_TVL] + t_sh and tesf:
                tau = 0.0
            s_af, s_kaf, s_kqf, s_qf, s_q = a_f, ka_f, kq_f, q_f, q
            s_x1, s_x2, s_kpa, s_kpq, s_dp, s_cnpot = x1, x2, kpa, kpq, dp, cn_pot
            s_f2, s_df, s_dfc, s_fp, s_fpc = f2, df, dfc, fp, fpc
            s_cnv, s_cv, s_tau, s_sig1, s_sig3 = cnv, c_v, tau, sig1, sig3
            sub += 1
            if sub == per_sample:  # this revolution's samples (the last one's are kept)
                sub = 0
                j = s // per_sample
                sa, ca = math.sin(a_in), math.cos(a_in)
                out_cl[j] = cn * ca + cc * sa
                out_cd[j] = cn * sa - cc * ca + cd0
        # a revolution that ends in the state the one before ended in repeats bit for bit, and so
        # does every later one: its samples are the last revolution's
        now = (s_af, s_kaf, s_kqf, s_qf, s_q, s_x1, s_x2, s_kpa, s_kpq, s_dp, s_cnpot, s_f2, s_df, s_dfc, s_fp,
               s_fpc, s_cnv, s_cv, s_tau, s_sig1, s_sig3)
        if now == ended:
            break
        ended = now


@njit(cache=True, parallel=True)
def cycle(alpha, w, scale, rows, chords, cn_t, cc_t, consts, h, a_s, per_sample, revolutions, g0, dg, ng,
          out_cl, out_cd):
    """UnsteadyAero's periodic (c_l, c_d) for α, W (points, n_azimuth, nodes): W·scale[point] in
    m/s, node i on table row rows[i] (cn_t, cc_t, consts) with chord chords[i]; step h s,
    per_sample steps between samples. A node whose W vanishes, or passes MACH_LIMIT (a wind
    beyond 100 m/s on a table's edge), keeps its table's coefficients."""
    npt, naz, ns = alpha.shape
    for idx in prange(npt * ns):
        p = idx // ns
        i = idx % ns
        r = rows[i]
        live = scale[p] > 0.0
        for j in range(naz):
            if w[p, j, i] <= 0.0 or w[p, j, i] * scale[p] >= MACH_LIMIT * a_s:
                live = False
        if live:
            _chain(alpha[p, :, i], w[p, :, i] * scale[p], chords[i], cn_t, cc_t, r, consts[r], h, a_s, per_sample,
                   revolutions, g0, dg, ng, out_cl[p, :, i], out_cd[p, :, i])
        else:
            for j in range(naz):
                a = alpha[p, j, i]
                cn = _look(cn_t, r, a, g0, dg, ng)
                cc = _look(cc_t, r, a, g0, dg, ng)
                sa, ca = math.sin(a), math.cos(a)
                out_cl[p, j, i] = cn * ca + cc * sa
                out_cd[p, j, i] = cn * sa - cc * ca + consts[r, C_CD0]


def periodic_coefficients(alpha, w, chord, polars, ua: Sequence[UaParameters], omega: float,
                          speed_of_sound: float, grid: np.ndarray, dt: float = 1e-3, revolutions: int = 3
                          ) -> tuple[np.ndarray, np.ndarray]:
    """(c_l, c_d) of the model in its periodic state for element histories α, W (n_azimuth, nodes)
    at the azimuths (k + ½)2π/n_azimuth of one revolution at rotor speed Ω (rad/s), the polars on the
    uniform angle grid `grid`: the chain runs at the step nearest `dt` that puts a whole number of
    steps between azimuth samples (the histories linear between them), `revolutions` revolutions from
    its steady state, and the last one is sampled. Nodes with W = 0 keep the table. Histories of
    several states at the same Ω, (states, n_azimuth, nodes), are run together (in parallel)."""
    alpha = np.asarray(alpha, dtype=float)
    w = np.asarray(w, dtype=float)
    if alpha.ndim not in (2, 3) or w.shape != alpha.shape:
        raise ModelError(f"UA cycle: α and W must be (n_azimuth, nodes) arrays of one shape, got {alpha.shape}, {w.shape}")
    many = alpha.ndim == 3
    alpha, w = (np.ascontiguousarray(x if many else x[None]) for x in (alpha, w))
    npt, naz, n = alpha.shape
    if len(ua) != n or len(polars) != n or np.size(chord) != n:
        raise ModelError(f"UA cycle: {n} nodes need as many polars, UA sets and chords")
    if not (omega > 0.0 and math.isfinite(omega)):
        raise ModelError(f"UA cycle: rotor speed {omega!r} rad/s must be > 0")
    if not (speed_of_sound > 0.0):
        raise ModelError(f"UA cycle: speed of sound {speed_of_sound!r} must be > 0")
    if int(revolutions) != revolutions or revolutions < 1:
        raise ModelError(f"UA cycle: revolutions {revolutions!r} must be a whole number ≥ 1")
    period = 2.0 * math.pi / omega
    per_sample = max(1, int(math.ceil(period / (naz * dt))))
    cn_t, cc_t = force_tables(polars, ua, grid)
    cl = np.empty((npt, naz, n))
    cd = np.empty((npt, naz, n))
    cycle(alpha, w, np.ones(npt), np.arange(n), np.asarray(chord, dtype=float), cn_t, cc_t, constants(ua),
          period / (naz * per_sample), float(speed_of_sound), per_sample, int(revolutions), float(grid[0]),
          float(grid[1] - grid[0]), grid.size, cl, cd)
    return (cl, cd) if many else (cl[0], cd[0])
