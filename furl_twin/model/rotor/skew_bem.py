"""Blade-element momentum in skewed inflow, resolved over azimuth: the whole hub load of a rotor
whose axis is not aligned with the wind (yaw, shaft tilt, upflow).

Frames. x̂ is the shaft axis pointing downwind, the rotor turns positively about x̂ (OpenFAST's
convention; clockwise seen from upwind). The wind relative to the hub, V = V_n x̂ + V_ip ê₁ with
V_ip ≥ 0, has skew χ₀ = angle(V, x̂); ê₁ is the direction of its in-plane part and ê₂ = x̂ × ê₁.
A blade at angle β from ê₁ (towards ê₂) points along ẑ_b = cos β ê₁ + sin β ê₂ and moves along
t̂ = x̂ × ẑ_b. At radius r its element sees V_x = V_n normal to the disk and
V_y = Ωr − V·t̂ = Ωr + V_ip sin β in the plane (AeroDyn's BEM_Mod = 1: the radial part is
dropped). Each element is solved by the aligned rotor's element solver (bem.solve_element: Ning's
guaranteed-convergence residual, Prandtl losses, Buhl) at its own V_x, V_y, then AeroDyn's
skewed-wake correction (Skew_Mod = 1, Pitt/Peters redistribution, SkewRedistr_Mod = 1) moves the
axial induction towards the downwind side of the disk:

    χ = (0.6 a + 1) χ₀,   a ← a [1 + K tan(χ/2) (r/R) cos β],   K = 15π/32 by default,

(cos β = ẑ_b·ê₁ is sin ψ of AeroDyn's skew azimuth, AeroDyn `ApplySkewedWakeCorrection`), and the
inflow angle, angle of attack and loads are recomputed with the corrected induction (AeroDyn does
not iterate again). With BEM_Mod = 1 AeroDyn's momentum balance itself has no skew term, so
`SkewMomCorr` changes nothing there and is not modelled. Loads per element: normal
f_n = q c (c_l cos φ + c_d sin φ) along x̂, tangential f_t = q c (c_l sin φ − c_d cos φ) along t̂,
q = ½ρW². The hub load is B times the azimuth mean, integrated over r (trapezoidal, as bem.py):

    F = B ∫⟨f_n x̂ + f_t t̂⟩ dr,    M_apex = B ∫⟨r ẑ_b × (f_n x̂ + f_t t̂)⟩ dr = B ∫⟨r f_t x̂ − r f_n t̂⟩ dr

(the 3P ripple averages out; quasi-steady). End nodes: with `fixed_end_nodes` a station where
Prandtl's loss constant B(R − r)/2r vanishes (the tip station with tip loss, the root with hub
loss) is solved as AeroDyn's BEMT solves it (`FixedInductions`): a = 1, a′ = 0, so φ = 0 and the
element carries the lift and drag of α = −θ at W = V_y, with no skewed-wake correction; otherwise
such a station carries no load. Non-dimensional with the total speed |V|:
C_F = F/(½ρπR²|V|²), C_M = M/(½ρπR³|V|²), λ = ΩR/|V|, in the frame (x̂, ê₁, ê₂): thrust C_Fx,
in-plane forces C_F1, C_F2, torque C_Mx, in-plane moments C_M1, C_M2; and the disk-mean induction.
At χ₀ = 0 they reduce to the aligned tables (C_Fx = C_T, C_Mx = C_Q, the rest zero). For flexible
blades the same solve gives the mean flap moment (MN) and the 1P tangential moment (T1, T2), and
`coning_moments` the in-plane moments of blades coned downwind (a coned element's normal takes the
in-plane wind along the blade). Pure numpy and numba, no I/O.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from furl_twin.errors import ModelError
from furl_twin.model.polar import interp_uniform, wrap_scalar
from furl_twin.model.rotor.bem import (BemOptions, Blade, _check_inputs, element_options, element_state,
                                       solve_element, unloaded)

DEFAULT_SKEW_FACTOR = 15.0 * math.pi / 32.0
RATIO_MAX = 1.5  # the flap damping ratio's cap (flap_damping_ratios)
N_COEF = 7
FX, F1, F2, MX, M1, M2, AMEAN = range(N_COEF)
# the in-plane moments of the same solve without the redistribution (the blade-asymmetry part alone)
M1_ASYM, M2_ASYM = N_COEF, N_COEF + 1
# what a flexible blade's flap mode takes besides: the mean flap moment B⟨∫f_n r dr⟩ (its coning under
# thrust) and the 1P tangential moment B⟨∫f_t r dr t̂⟩ along ê₁, ê₂ (a mode pitched into the rotor
# plane is loaded by it), both as moments C_M
MN, T1, T2 = N_COEF + 2, N_COEF + 3, N_COEF + 4
N_ALL = N_COEF + 5


_interp_u = njit(cache=True)(interp_uniform)
_wrap = njit(cache=True)(wrap_scalar)


@njit(cache=True)
def _interp(alpha, al, y):
    """y at α on the uniform grid al (POLAR_GRID)."""
    return _interp_u(alpha, al[0], al[1] - al[0], y)


@njit(cache=True)
def _loads(ux, uy, chord, theta, al, cl_t, cd_t):
    """(f_n, f_t) per unit span for ½ρ = 1 of an element whose inflow is u_x (normal), u_y."""
    phi = math.atan2(ux, uy)
    q = (ux * ux + uy * uy) * chord
    alpha = _wrap(phi - theta)
    cl = _interp(alpha, al, cl_t)
    cd = _interp(alpha, al, cd_t)
    s, c = math.sin(phi), math.cos(phi)
    return q * (cl * c + cd * s), q * (cl * s - cd * c)


@njit(cache=True)
def _inflow(vx, vy, r, sigma, theta, al, cl_t, cd_t, opts, nb, tip, hub, skew_k, chi0, cos_b, fixed):
    """(u_x, u_y, u_x⁰, u_y⁰, F·a) of one element with local V_x > 0, V_y (see module): its inflow
    with and without the skewed-wake redistribution, solved with the polar cl_t, cd_t; zero where it
    carries no load. fixed: an end node of AeroDyn's BEMT, its induction held at a = 1, a′ = 0."""
    if fixed:
        return 0.0, vy, 0.0, vy, 0.0
    if unloaded(opts, r, tip, hub):
        return 0.0, 0.0, 0.0, 0.0, 0.0
    a = 0.0
    ap = 0.0
    fl = 0.0
    if vy >= 0.0:
        lam = vy / vx
        phi = solve_element(lam, r, sigma, theta, al, cl_t, cd_t, opts, nb, tip, hub)
        if phi == phi:
            _, a, ap, fl, _, _, _, _ = element_state(phi, lam, r, sigma, theta, al, cl_t, cd_t, opts, nb, tip, hub)
    ux0, uy0 = vx * (1.0 - a), vy * (1.0 + ap)
    if skew_k == 0.0 or chi0 <= 0.0 or a == 0.0:
        return ux0, uy0, ux0, uy0, fl * a
    chi = (0.6 * a + 1.0) * chi0
    tc = math.tan(0.5 * chi) if chi < 0.5 * math.pi else 1.0
    a = a * (1.0 + skew_k * tc * (r / tip) * cos_b)
    return vx * (1.0 - a), vy * (1.0 + ap), ux0, uy0, fl * a


@njit(cache=True)
def _element(vx, vy, r, chord, sigma, theta, al, cl_t, cd_t, opts, nb, tip, hub, skew_k, chi0, cos_b, cl_l, cd_l,
             fixed=False):
    """(f_n, f_t, F·a, f_n⁰, f_t⁰) per unit span for ½ρ = 1 of one element (`_inflow`); f⁰: the same
    solve without the skewed-wake redistribution. The loads are taken with cl_l, cd_l (the polar
    unless asked)."""
    ux, uy, ux0, uy0, fa = _inflow(vx, vy, r, sigma, theta, al, cl_t, cd_t, opts, nb, tip, hub, skew_k, chi0, cos_b, fixed)
    fn, ft = _loads(ux, uy, chord, theta, al, cl_l, cd_l)
    if ux0 == ux and uy0 == uy:
        return fn, ft, fa, fn, ft
    fn0, ft0 = _loads(ux0, uy0, chord, theta, al, cl_l, cd_l)
    return fn, ft, fa, fn0, ft0


@njit(cache=True)
def _add_azimuth(acc, fx_r, ft_r, f0_r, a_r, rs, cb, sb):
    """Add one azimuth's blade (per-station f_n, f_t, f_n⁰, F·a) to the hub-load sums, trapezoidal in r."""
    fxi = 0.0
    fti = 0.0
    mti = 0.0
    mni = 0.0
    mn0 = 0.0
    ai = 0.0
    for i in range(rs.shape[0] - 1):
        h = 0.5 * (rs[i + 1] - rs[i])
        fxi += h * (fx_r[i] + fx_r[i + 1])
        fti += h * (ft_r[i] + ft_r[i + 1])
        mti += h * (ft_r[i] * rs[i] + ft_r[i + 1] * rs[i + 1])
        mni += h * (fx_r[i] * rs[i] + fx_r[i + 1] * rs[i + 1])
        mn0 += h * (f0_r[i] * rs[i] + f0_r[i + 1] * rs[i + 1])
        ai += h * (a_r[i] * rs[i] + a_r[i + 1] * rs[i + 1])
    # t̂ = cos β ê₂ − sin β ê₁ ; moment −r f_n t̂
    acc[FX] += fxi
    acc[F1] += -fti * sb
    acc[F2] += fti * cb
    acc[MX] += mti
    acc[M1] += mni * sb
    acc[M2] += -mni * cb
    acc[AMEAN] += ai
    acc[M1_ASYM] += mn0 * sb
    acc[M2_ASYM] += -mn0 * cb
    acc[MN] += mni
    acc[T1] += -mti * sb
    acc[T2] += mti * cb


@njit(cache=True)
def _finish(acc, out, nb, naz, tip, rs):
    """The N_ALL coefficients of the hub-load sums over naz azimuths."""
    qa = math.pi * tip * tip  # ½ρπR²|V|² for ½ρ = 1 and |V| = 1
    scale = nb / naz / qa
    out[FX] = acc[FX] * scale
    out[F1] = acc[F1] * scale
    out[F2] = acc[F2] * scale
    out[MX] = acc[MX] * scale / tip
    out[M1] = acc[M1] * scale / tip
    out[M2] = acc[M2] * scale / tip
    out[AMEAN] = acc[AMEAN] / naz * 2.0 / (rs[rs.shape[0] - 1] ** 2 - rs[0] ** 2)
    out[M1_ASYM] = acc[M1_ASYM] * scale / tip
    out[M2_ASYM] = acc[M2_ASYM] * scale / tip
    out[MN] = acc[MN] * scale / tip
    out[T1] = acc[T1] * scale / tip
    out[T2] = acc[T2] * scale / tip


@njit(cache=True)
def _fixed(opts, i, ns):
    """Whether station i of ns is an end node whose induction AeroDyn holds (opts[5]: that convention
    chosen): the tip station with tip loss, the root station with hub loss."""
    return opts[5] and ((opts[0] and i == ns - 1) or (opts[1] and i == 0))


@njit(cache=True, parallel=True)
def _deflected(vn, vip, omega, chi0, betas, dvn, dvt, rs, chords, sigmas, thetas, al, cl, cd, opts, nb, tip, hub,
               skew_k, cl_l, cd_l, out):
    """`deflected_loads`' element loop for states k of wind vn[k], vip[k], skew chi0[k]: out (states, 5,
    azimuths, stations) f_n, f_t, φ, W, α (the states' azimuths in parallel)."""
    npt, naz, ns = dvn.shape
    for idx in prange(npt * naz):
        k, ia = idx // naz, idx % naz
        cb, sb = math.cos(betas[ia]), math.sin(betas[ia])
        for i in range(ns):
            vx = vn[k] + dvn[k, ia, i]
            if vx <= 0.0:
                continue
            vy = omega * rs[i] + vip[k] * sb + dvt[k, ia, i]
            ux, uy, _, _, _ = _inflow(vx, vy, rs[i], sigmas[i], thetas[i], al, cl[i], cd[i], opts, nb, tip, hub,
                                      skew_k, chi0[k], cb, _fixed(opts, i, ns))
            if ux == 0.0 and uy == 0.0:
                continue
            out[k, 0, ia, i], out[k, 1, ia, i] = _loads(ux, uy, chords[i], thetas[i], al, cl_l[i], cd_l[i])
            out[k, 2, ia, i] = math.atan2(ux, uy)
            out[k, 3, ia, i] = math.hypot(ux, uy)
            out[k, 4, ia, i] = _wrap(out[k, 2, ia, i] - thetas[i])


@njit(cache=True)
def _point_inflow(lam, chi0, rs, sigmas, thetas, al, cl, cd, opts, nb, tip, hub, skew_k, out, cone=0.0, shear1=0.0,
                  shear2=0.0):
    """The solved inflow of every element at tip-speed ratio λ and skew χ₀ for |V| = 1, out (4, n_azimuth,
    stations): u_x, u_y, u_x without the redistribution (u_y is the same), F·a (`_inflow`). cone (rad):
    the blades coned downwind, so each element's normal also takes −V_ip cos β sin(cone) of the in-plane
    wind along the blade. shear1, shear2: a normal wind linear across the disk, V_x + (r/R)(s₁ cos β +
    s₂ sin β), i.e. R ∂V_n/∂ê₁ and R ∂V_n/∂ê₂ over |V| (`shear_tables`)."""
    vn, vip = math.cos(chi0), math.sin(chi0)
    naz, ns = out.shape[1], rs.shape[0]
    for ia in range(naz):
        beta = 2.0 * math.pi * (ia + 0.5) / naz
        cb, sb = math.cos(beta), math.sin(beta)
        vc = vn - vip * cb * math.sin(cone)
        sh = (shear1 * cb + shear2 * sb) / tip
        for i in range(ns):
            r = rs[i]
            vy = lam * r / tip + vip * sb
            ux, uy, ux0, _, fa = _inflow(vc + sh * r, vy, r, sigmas[i], thetas[i], al, cl[i], cd[i], opts, nb, tip,
                                         hub, skew_k, chi0, cb, _fixed(opts, i, ns))
            out[0, ia, i] = ux
            out[1, ia, i] = uy
            out[2, ia, i] = ux0
            out[3, ia, i] = fa


@njit(cache=True)
def _sum_loads(fn, ft, fn0, fa, rs, nb, tip, out):
    """Hub-load coefficients (FX … T2) into out of one grid point's element loads over the revolution,
    each (n_azimuth, stations): f_n, f_t, f_n without the redistribution, F·a."""
    naz = fn.shape[0]
    acc = np.zeros(N_ALL)
    for ia in range(naz):
        beta = 2.0 * math.pi * (ia + 0.5) / naz
        _add_azimuth(acc, fn[ia], ft[ia], fn0[ia], fa[ia], rs, math.cos(beta), math.sin(beta))
    _finish(acc, out, nb, naz, tip, rs)


@njit(cache=True)
def _point_coefficients(st, rs, chords, thetas, al, cl_l, cd_l, nb, tip, out):
    """Hub-load coefficients (`_sum_loads`) into out of one grid point's solved inflow st (`_point_inflow`),
    its elements loaded with the per-station tables cl_l, cd_l on the polar grid."""
    naz, ns = st.shape[1], rs.shape[0]
    fn = np.empty((naz, ns))
    ft = np.empty((naz, ns))
    fn0 = np.empty((naz, ns))
    for ia in range(naz):
        for i in range(ns):
            ux, uy, ux0 = st[0, ia, i], st[1, ia, i], st[2, ia, i]
            fn[ia, i], ft[ia, i] = _loads(ux, uy, chords[i], thetas[i], al, cl_l[i], cd_l[i])
            fn0[ia, i] = fn[ia, i] if ux0 == ux else _loads(ux0, uy, chords[i], thetas[i], al, cl_l[i], cd_l[i])[0]
    _sum_loads(fn, ft, fn0, st[3], rs, nb, tip, out)


@njit(cache=True, parallel=True)
def _table_inflow(tsr, chi, rs, sigmas, thetas, al, cl, cd, opts, nb, tip, hub, skew_k, naz, cone, shear1, shear2):
    """`_point_inflow` over the grid: (points, 4, n_azimuth, stations), point j·n_tsr + i at skew j, λ i."""
    out = np.empty((chi.shape[0] * tsr.shape[0], 4, naz, rs.shape[0]))
    for k in prange(out.shape[0]):
        _point_inflow(tsr[k % tsr.shape[0]], chi[k // tsr.shape[0]], rs, sigmas, thetas, al, cl, cd, opts, nb, tip,
                      hub, skew_k, out[k], cone, shear1, shear2)
    return out


@njit(cache=True, parallel=True)
def _table_coefficients(st, nchi, ntsr, rs, chords, thetas, al, cl_l, cd_l, nb, tip):
    """(N_ALL, skew, tsr) coefficients of `_table_inflow`'s grid (`_point_coefficients`)."""
    out = np.empty((N_ALL, nchi, ntsr))
    for k in prange(st.shape[0]):
        buf = np.empty(N_ALL)
        _point_coefficients(st[k], rs, chords, thetas, al, cl_l, cd_l, nb, tip, buf)
        out[:, k // ntsr, k % ntsr] = buf
    return out


# the grid inflows kept while `reusing_inflow` runs, by a digest of their inputs; None: none kept
_KEPT: dict[str, np.ndarray] | None = None


def reusing_inflow(build, *args, **kwargs):
    """build(*args, **kwargs) with every grid's solved inflow kept while it runs. The induction is solved
    with the polars whatever loads the elements, so the tip-Mach slabs of a table build (UnsteadyAero's
    loads at each tip Mach number) share it: solved once, then only loaded per slab, with the same
    numbers as solving it each time. Holds some 200 MB for config/swrt.yaml's build."""
    global _KEPT
    outer = _KEPT is not None
    if not outer:
        _KEPT = {}
    try:
        return build(*args, **kwargs)
    finally:
        if not outer:
            _KEPT = None


def _kept(solve, *inputs):
    """solve(), or its kept result for the same inputs (arrays and scalars) while `reusing_inflow` runs."""
    if _KEPT is None:
        return solve()
    import hashlib

    h = hashlib.sha256()
    for x in inputs:
        a = np.asarray(x)
        h.update(f"{a.dtype}{a.shape}".encode())
        h.update(np.ascontiguousarray(a).tobytes())
    key = h.hexdigest()
    if key not in _KEPT:
        _KEPT[key] = solve()
    return _KEPT[key]


@njit(cache=True, parallel=True)
def _grid_inflow(tsr, chi, rs, chords, sigmas, thetas, al, cl, cd, opts, nb, tip, hub, skew_k, naz, flap_du=0.0,
                 shear1=0.0, shear2=0.0):
    """(α, φ, W) with and without the redistribution, and F·a, each (skew·tsr, n_azimuth, stations),
    over the tables' grid at |V| = 1 (index j·n_tsr + i for skew j, tip-speed ratio i); with
    flap_du the blades flap downwind at the rate β̇ = (flap_du/R) cos β, so each element sees
    V_x − r β̇; with shear1, shear2 the normal wind is sheared across the disk (`_point_inflow`)."""
    ns = rs.shape[0]
    npt = chi.shape[0] * tsr.shape[0]
    out = np.zeros((7, npt, naz, ns))
    for k in prange(npt):
        lam = tsr[k % tsr.shape[0]]
        chi0 = chi[k // tsr.shape[0]]
        vn, vip = math.cos(chi0), math.sin(chi0)
        for ia in range(naz):
            beta = 2.0 * math.pi * (ia + 0.5) / naz
            cb, sb = math.cos(beta), math.sin(beta)
            for i in range(ns):
                vy = lam * rs[i] / tip + vip * sb
                vx = vn - flap_du * rs[i] / tip * cb + (shear1 * cb + shear2 * sb) * rs[i] / tip
                ux, uy, ux0, uy0, fa = _inflow(vx, vy, rs[i], sigmas[i], thetas[i], al,
                                               cl[i], cd[i], opts, nb, tip, hub, skew_k, chi0, cb, _fixed(opts, i, ns))
                ph, ph0 = math.atan2(ux, uy), math.atan2(ux0, uy0)
                out[0, k, ia, i] = _wrap(ph - thetas[i])
                out[1, k, ia, i] = ph
                out[2, k, ia, i] = math.sqrt(ux * ux + uy * uy)
                out[3, k, ia, i] = _wrap(ph0 - thetas[i])
                out[4, k, ia, i] = ph0
                out[5, k, ia, i] = math.sqrt(ux0 * ux0 + uy0 * uy0)
                out[6, k, ia, i] = fa
    return out


@njit(cache=True, parallel=True)
def _grid_coefficients(phi, w, cl, cd, phi0, w0, cl0, cd0, fa, rs, chords, nb, tip, nchi, ntsr):
    """The N_ALL coefficients (`_sum_loads`) of the grid's elements loaded with c_l, c_d (and their
    no-redistribution counterparts cl0, cd0 for M1_ASYM, M2_ASYM), each (points, n_azimuth, stations)."""
    npt, naz, ns = phi.shape
    out = np.empty((N_ALL, nchi, ntsr))
    for k in prange(npt):
        fn = np.empty((naz, ns))
        ft = np.empty((naz, ns))
        fn0 = np.empty((naz, ns))
        for ia in range(naz):
            for i in range(ns):
                q = w[k, ia, i] * w[k, ia, i] * chords[i]
                s, c = math.sin(phi[k, ia, i]), math.cos(phi[k, ia, i])
                fn[ia, i] = q * (cl[k, ia, i] * c + cd[k, ia, i] * s)
                ft[ia, i] = q * (cl[k, ia, i] * s - cd[k, ia, i] * c)
                q0 = w0[k, ia, i] * w0[k, ia, i] * chords[i]
                s0, c0 = math.sin(phi0[k, ia, i]), math.cos(phi0[k, ia, i])
                fn0[ia, i] = q0 * (cl0[k, ia, i] * c0 + cd0[k, ia, i] * s0)
        buf = np.empty(N_ALL)
        _sum_loads(fn, ft, fn0, fa[k], rs, nb, tip, buf)
        out[:, k // ntsr, k % ntsr] = buf
    return out


@njit(cache=True, parallel=True)
def _grid_flap_ratio(tsr, chi, rs, chords, sigmas, thetas, al, cl, cd, opts, nb, tip, hub, skew_k, naz, du):
    """The flap damping per blade with every element's induction re-solved, C = ∫⟨∂f_n/∂V_x⟩ r² dr,
    over the Lock number's πρΩ∫c r³ dr, at each grid point (skew, tsr); |V| = 1, ½ρ = 1."""
    ns = rs.shape[0]
    out = np.ones((chi.shape[0], tsr.shape[0]))
    c3 = 0.0
    for i in range(ns - 1):
        c3 += 0.5 * (rs[i + 1] - rs[i]) * (chords[i] * rs[i] ** 3 + chords[i + 1] * rs[i + 1] ** 3)
    for k in prange(chi.shape[0] * tsr.shape[0]):
        j, m = k // tsr.shape[0], k % tsr.shape[0]
        lam, chi0 = tsr[m], chi[j]
        if lam <= 0.0:
            continue
        vn, vip = math.cos(chi0), math.sin(chi0)
        d = np.zeros(ns)
        for ia in range(naz):
            beta = 2.0 * math.pi * (ia + 0.5) / naz
            cb, sb = math.cos(beta), math.sin(beta)
            for i in range(ns):
                vy = lam * rs[i] / tip + vip * sb
                fixed = _fixed(opts, i, ns)
                hi = _element(vn + du, vy, rs[i], chords[i], sigmas[i], thetas[i], al, cl[i], cd[i], opts, nb, tip, hub,
                              skew_k, chi0, cb, cl[i], cd[i], fixed)[0]
                lo = _element(vn - du, vy, rs[i], chords[i], sigmas[i], thetas[i], al, cl[i], cd[i], opts, nb, tip, hub,
                              skew_k, chi0, cb, cl[i], cd[i], fixed)[0]
                d[i] += (hi - lo) / (2.0 * du) / naz
        c = 0.0
        for i in range(ns - 1):
            c += 0.5 * (rs[i + 1] - rs[i]) * (d[i] * rs[i] ** 2 + d[i + 1] * rs[i + 1] ** 2)
        out[j, m] = c / (2.0 * math.pi * (lam / tip) * c3)
    return out


def flap_damping_ratios(blade: Blade, tsr_grid, skew_grid, pitch: float = 0.0, options: BemOptions | None = None,
                        skew_factor: float = DEFAULT_SKEW_FACTOR, n_azimuth: int = 24, fixed_end_nodes: bool = False,
                        du: float = 1e-3) -> np.ndarray:
    """(skew, tsr) table of the blades' aerodynamic flap damping with the induction re-solved, as
    AeroDyn re-solves it every step, over the Lock number's (frozen induction, lift slope 2π):
    furl_twin.model.rotor.flap_damping's `ratio` on the tables' grid (1 where λ = 0), held within
    [0, RATIO_MAX]: where ±du straddles a jump of the BEM solution (near stall, skew beyond 70°)
    the difference quotient is not a damping."""
    options = BemOptions() if options is None else options
    _check_inputs(blade, float(pitch), 1.0)
    tsr = _check_grid(tsr_grid, "tip-speed ratio", 0.0, 100.0)
    chi = _check_grid(skew_grid, "skew", 0.0, 0.5 * math.pi - 1e-3)
    rs, chords, sigmas, thetas, al, cl, cd, opts, nb, tip, hub = _packed(blade, float(pitch), options, fixed_end_nodes)
    out = _grid_flap_ratio(tsr, chi, rs, chords, sigmas, thetas, al, cl, cd, opts, nb, tip, hub, float(skew_factor),
                           int(n_azimuth), float(du))
    if not np.all(np.isfinite(out)):
        raise ModelError("flap damping ratios: non-finite values (check the blade and polars)")
    return np.clip(out, 0.0, RATIO_MAX)


POLAR_GRID = np.linspace(-math.pi, math.pi, 2881)  # 0.125° steps: O(1) lookups in the element solve


# the last `_packed` blade and its arrays: the modal blades' harmonic balance asks for the same
# blade's thousands of times (the polars' resampling was a tenth of its time)
_LAST: list = [None]


def _packed(blade: Blade, pitch: float, options: BemOptions, fixed_end_nodes: bool = False):
    """The element solve's inputs of `blade` at `pitch` (the polars resampled on POLAR_GRID), kept for
    the last blade (the same object: Blade is frozen; the arrays are read, never written)."""
    key = (float(pitch), options, bool(fixed_end_nodes))
    last = _LAST[0]
    if last is not None and last[0] is blade and last[1] == key:
        return last[2]
    packed = _pack(blade, pitch, options, fixed_end_nodes)
    _LAST[0] = (blade, key, packed)
    return packed


def _pack(blade: Blade, pitch: float, options: BemOptions, fixed_end_nodes: bool = False):
    cl = np.array([np.interp(POLAR_GRID, p.alpha, p.cl) for p in blade.polars])
    cd = np.array([np.interp(POLAR_GRID, p.alpha, p.cd) for p in blade.polars])
    sig = blade.n_blades * blade.chord / (2.0 * math.pi * blade.r)
    opts = element_options(options, fixed_end_nodes, uniform_polar=True)
    return (blade.r, blade.chord, sig, blade.twist + pitch, POLAR_GRID, cl, cd, opts,
            int(blade.n_blades), blade.tip_radius, blade.hub_radius)


@dataclass(frozen=True)
class SkewTables:
    """Hub-load coefficients over tip-speed ratio × skew: `coef[c, j, i]` at skew[j], tsr[i], for
    c in FX, F1, F2, MX, M1, M2, AMEAN (module docstring); `asym[c, j, i]` the in-plane moments
    M1, M2 of the same solve without the redistribution; `flap_loads` MN, T1, T2; both grids uniform."""

    tsr: np.ndarray
    skew: np.ndarray
    coef: np.ndarray
    pitch: float
    skew_factor: float
    n_azimuth: int
    asym: np.ndarray | None = None
    flap_loads: np.ndarray | None = None

    def lookup(self, tsr: float, skew: float) -> np.ndarray:
        """Bilinear interpolation of the seven coefficients (clamped to the grids)."""
        out = np.empty(N_COEF)
        for c in range(N_COEF):
            row = np.array([np.interp(tsr, self.tsr, self.coef[c, j]) for j in range(self.skew.size)])
            out[c] = np.interp(skew, self.skew, row)
        return out


def _check_grid(grid, what: str, lo: float, hi: float) -> np.ndarray:
    g = np.ascontiguousarray(grid, dtype=np.float64)
    if g.ndim != 1 or g.size < 2 or not np.all(np.isfinite(g)):
        raise ModelError(f"skewed rotor tables: {what} grid must be a 1-D array of at least 2 finite values")
    d = np.diff(g)
    if np.any(d <= 0.0) or not np.allclose(d, d[0], rtol=1e-9, atol=1e-12) or g[0] < lo or g[-1] > hi:
        raise ModelError(f"skewed rotor tables: {what} grid must be uniform, increasing, within [{lo:g}, {hi:g}]")
    return g


def skewed_rotor_tables(blade: Blade, tsr_grid, skew_grid, pitch: float = 0.0, options: BemOptions | None = None,
                        skew_factor: float = DEFAULT_SKEW_FACTOR, n_azimuth: int = 24,
                        load_coefficients: tuple[np.ndarray, np.ndarray] | None = None,
                        fixed_end_nodes: bool = False, cone: float = 0.0, shear: tuple[float, float] = (0.0, 0.0)
                        ) -> SkewTables:
    """SkewTables of `blade` at `pitch` (rad) on uniform grids of λ ≥ 0 and χ₀ in [0, π/2) rad,
    the blades coned downwind by `cone` (rad; `_point_inflow`), in a normal wind sheared across the
    disk by `shear` = (s₁, s₂) (`_point_inflow`; `shear_tables`).
    skew_factor: K of the Pitt/Peters redistribution (0 turns it off). load_coefficients: (c_l, c_d),
    each (stations, POLAR_GRID.size), to load the elements with instead of the polars, the induction
    still solved with the polars (as AeroDyn with unsteady airfoil aerodynamics); None: the polars.
    fixed_end_nodes: AeroDyn's end nodes (module docstring)."""
    options = BemOptions() if options is None else options
    _check_inputs(blade, float(pitch), 1.0)
    tsr = _check_grid(tsr_grid, "tip-speed ratio", 0.0, 100.0)
    chi = _check_grid(skew_grid, "skew", 0.0, 0.5 * math.pi - 1e-3)
    if not (math.isfinite(skew_factor) and 0.0 <= skew_factor <= 5.0):
        raise ModelError(f"skewed rotor tables: skew factor {skew_factor!r} must be in [0, 5]")
    if int(n_azimuth) != n_azimuth or not 4 <= n_azimuth <= 720:
        raise ModelError(f"skewed rotor tables: n_azimuth {n_azimuth!r} must be a whole number in [4, 720]")
    packed = _packed(blade, float(pitch), options, fixed_end_nodes)
    cl_l, cd_l = packed[5], packed[6]
    if load_coefficients is not None:
        cl_l, cd_l = (np.ascontiguousarray(x, dtype=np.float64) for x in load_coefficients)
        if cl_l.shape != packed[5].shape or cd_l.shape != packed[5].shape or not (
                np.all(np.isfinite(cl_l)) and np.all(np.isfinite(cd_l))):
            raise ModelError(f"skewed rotor tables: load coefficients must be finite arrays of shape {packed[5].shape}")
    rs, chords, sigmas, thetas, al, cl, cd, opts, nb, tip, hub = packed
    args = (tsr, chi, rs, sigmas, thetas, al, cl, cd, opts, nb, tip, hub, float(skew_factor), int(n_azimuth),
            float(cone), float(shear[0]), float(shear[1]))
    st = _kept(lambda: _table_inflow(*args), "table", *args)
    coef = _table_coefficients(st, chi.size, tsr.size, rs, chords, thetas, al, cl_l, cd_l, nb, tip)
    if not np.all(np.isfinite(coef)):
        raise ModelError("skewed rotor tables: BEM gave non-finite loads (check the blade and polars)")
    return _split(coef, tsr, chi, pitch, skew_factor, n_azimuth)


def _split(coef: np.ndarray, tsr, chi, pitch: float, skew_factor: float, n_azimuth: int) -> SkewTables:
    return SkewTables(tsr, chi, np.ascontiguousarray(coef[:N_COEF]), float(pitch), float(skew_factor), int(n_azimuth),
                      np.ascontiguousarray(coef[N_COEF:MN]), np.ascontiguousarray(coef[MN:]))


def coning_moments(blade: Blade, tsr_grid, skew_grid, pitch: float = 0.0, options: BemOptions | None = None,
                   skew_factor: float = DEFAULT_SKEW_FACTOR, n_azimuth: int = 24,
                   load_coefficients: tuple[np.ndarray, np.ndarray] | None = None, fixed_end_nodes: bool = False,
                   d_cone: float = 0.01) -> np.ndarray:
    """(2, skew, tsr): the in-plane moments C_M1, C_M2 per radian of the blades' coning downwind, at
    each grid point (central difference at ±d_cone rad, every element's induction re-solved): a
    coned blade's normal takes the in-plane wind along it, −V_ip cos β sin(cone), a 1P load that
    flexible blades coned by their thrust carry in skewed flow."""
    if not (math.isfinite(d_cone) and 0.0 < d_cone <= 0.1):
        raise ModelError(f"coning moments: d_cone {d_cone!r} must be in (0, 0.1] rad")
    up, down = (skewed_rotor_tables(blade, tsr_grid, skew_grid, pitch, options, skew_factor, n_azimuth,
                                    load_coefficients, fixed_end_nodes, cone=c) for c in (d_cone, -d_cone))
    return (np.stack([up.coef[M1], up.coef[M2]]) - np.stack([down.coef[M1], down.coef[M2]])) / (2.0 * d_cone)


#: the hub loads whose response to shear `shear_tables` gives, in its rows' order, for s₁ then s₂
SHEAR_COEFS = (FX, F1, F2, MX, M1, M2)
N_SHEAR = 2 * len(SHEAR_COEFS)


def shear_tables(blade: Blade, tsr_grid, skew_grid, pitch: float = 0.0, options: BemOptions | None = None,
                 skew_factor: float = DEFAULT_SKEW_FACTOR, n_azimuth: int = 24,
                 load_coefficients: tuple[np.ndarray, np.ndarray] | None = None, fixed_end_nodes: bool = False,
                 ds: float = 0.02, cycle: tuple | None = None) -> np.ndarray:
    """(N_SHEAR, skew, tsr): the hub-load coefficients' response to a normal wind linear across the
    disk, ∂C/∂s₁ then ∂C/∂s₂ for C in SHEAR_COEFS, s_k = R (∂V_n/∂ê_k)/|V| (ê₁ the in-plane wind's
    direction, ê₂ = x̂ × ê₁): each element sees V_x + (r/R)(s₁ cos β + s₂ sin β) and its induction is
    re-solved there (as AeroDyn solves every element at its own inflow). Central differences at ±ds;
    the hub yaw moment's response is linear within 3 % up to the tip's s = ±0.15 where the SWRT runs
    (test/test_rotor_shear.py). With `cycle` = (ua, tip_mach, speed_of_sound, dt) the elements are
    loaded by UnsteadyAero through the revolution (`cycle_rotor_tables`; load_coefficients unused),
    whose lag turns part of the 1P moment a quarter period on."""
    if not (math.isfinite(ds) and 0.0 < ds <= 0.05):
        raise ModelError(f"shear tables: ds {ds!r} must be in (0, 0.05]")

    def solve(shear):
        if cycle is None:
            return skewed_rotor_tables(blade, tsr_grid, skew_grid, pitch, options, skew_factor, n_azimuth,
                                       load_coefficients, fixed_end_nodes, shear=shear).coef
        ua, tip_mach, sound, dt = cycle
        return _cycle_coefficients(blade, tsr_grid, skew_grid, ua, tip_mach, sound, dt, pitch, options, skew_factor,
                                   n_azimuth, fixed_end_nodes, 2, 100, shear, False)[0]

    rows = []
    for k in range(2):
        up, down = (solve((sign * ds, 0.0) if k == 0 else (0.0, sign * ds)) for sign in (1.0, -1.0))
        rows += [(up[c] - down[c]) / (2.0 * ds) for c in SHEAR_COEFS]
    return np.stack(rows)


def cycle_rotor_tables(blade: Blade, tsr_grid, skew_grid, ua, tip_mach: float, speed_of_sound: float,
                       dt: float, pitch: float = 0.0, options: BemOptions | None = None,
                       skew_factor: float = DEFAULT_SKEW_FACTOR, n_azimuth: int = 24, fixed_end_nodes: bool = False,
                       revolutions: int = 2, max_steps_per_sample: int = 100,
                       shear: tuple[float, float] = (0.0, 0.0)) -> SkewTables:
    """SkewTables (as `skewed_rotor_tables`) whose elements are loaded by UnsteadyAero run through
    the revolution (`unsteady_airfoil.cycle`, one UaParameters per station) at tip Mach number
    |Ω|R/speed_of_sound = tip_mach > 0, at AeroDyn's time step dt (s; at most max_steps_per_sample
    steps between azimuth samples, which matters below ≈ 0.1 tip Mach only); the induction solved
    with the polars, as AeroDyn; the normal wind sheared across the disk by `shear` (`_point_inflow`)."""
    coef, tsr, chi = _cycle_coefficients(blade, tsr_grid, skew_grid, ua, tip_mach, speed_of_sound, dt, pitch, options,
                                         skew_factor, n_azimuth, fixed_end_nodes, revolutions, max_steps_per_sample,
                                         shear, True)
    return _split(coef, tsr, chi, pitch, skew_factor, n_azimuth)


def _cycle_coefficients(blade, tsr_grid, skew_grid, ua, tip_mach, speed_of_sound, dt, pitch, options, skew_factor,
                        n_azimuth, fixed_end_nodes, revolutions, max_steps_per_sample, shear, asym: bool):
    """(N_ALL coefficients (skew, tsr), tsr, skew) of `cycle_rotor_tables`; without `asym` the rows
    M1_ASYM, M2_ASYM are the redistributed M1, M2 (UnsteadyAero not run on the inflow without the
    redistribution), where only the hub loads are wanted."""
    options = BemOptions() if options is None else options
    tsr, chi = _ua_grid_inputs("cycle rotor tables", blade, pitch, tsr_grid, skew_grid, ua, tip_mach, speed_of_sound, dt)
    packed = _packed(blade, float(pitch), options, fixed_end_nodes)
    rs, chords, sigmas, thetas, al, cl, cd, opts, nb, tip, hub = packed
    args = (tsr, chi, rs, chords, sigmas, thetas, al, cl, cd, opts, nb, tip, hub, float(skew_factor), int(n_azimuth),
            0.0, float(shear[0]), float(shear[1]))
    st = _kept(lambda: _grid_inflow(*args), "grid", *args)
    run = _ua_runner(blade, tsr, chi, ua, tip_mach, speed_of_sound, dt, int(n_azimuth), revolutions,
                     max_steps_per_sample)
    c_l, c_d = run(st[0], st[2])
    if asym:
        # UnsteadyAero on the inflow without the redistribution, where it differs (not at χ₀ = 0)
        differ = np.flatnonzero(np.any((st[3] != st[0]) | (st[5] != st[2]), axis=(1, 2)))
        c_l0, c_d0 = c_l.copy(), c_d.copy()
        if differ.size:
            c_l0[differ], c_d0[differ] = run(st[3], st[5], differ)
        coef = _grid_coefficients(st[1], st[2], c_l, c_d, st[4], st[5], c_l0, c_d0, st[6], rs, chords, nb, tip,
                                  chi.size, tsr.size)
    else:
        coef = _grid_coefficients(st[1], st[2], c_l, c_d, st[1], st[2], c_l, c_d, st[6], rs, chords, nb, tip,
                                  chi.size, tsr.size)
    if not np.all(np.isfinite(coef)):
        raise ModelError("cycle rotor tables: non-finite loads (check the blade, polars and UA constants)")
    return coef, tsr, chi


def _ua_grid_inputs(what: str, blade: Blade, pitch: float, tsr_grid, skew_grid, ua, tip_mach: float,
                    speed_of_sound: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The checked (tsr, skew) grids of an UnsteadyAero table build; `what` names it in the errors."""
    _check_inputs(blade, float(pitch), 1.0)
    tsr = _check_grid(tsr_grid, "tip-speed ratio", 0.0, 100.0)
    chi = _check_grid(skew_grid, "skew", 0.0, 0.5 * math.pi - 1e-3)
    if not (math.isfinite(tip_mach) and 0.0 < tip_mach < 1.0) or not (speed_of_sound > 0.0) or not (dt > 0.0):
        raise ModelError(f"{what}: tip Mach {tip_mach!r} must be in (0, 1), speed of sound and dt > 0")
    if len(ua) != blade.r.size:
        raise ModelError(f"{what}: {len(ua)} UA constant sets for {blade.r.size} stations")
    return tsr, chi


def _ua_runner(blade: Blade, tsr, chi, ua, tip_mach: float, speed_of_sound: float, dt: float, n_azimuth: int,
               revolutions: int, max_steps_per_sample: int):
    """run(α, W) -> (c_l, c_d): UnsteadyAero through the revolution for grid element histories
    (skew·tsr, n_azimuth, stations) at |V| = 1, dimensional at tip Mach number tip_mach."""
    from furl_twin.model.rotor import unsteady_airfoil as uam

    tip = blade.tip_radius
    omega = tip_mach * speed_of_sound / tip
    period = 2.0 * math.pi / omega
    per_sample = min(max(1, int(math.ceil(period / (n_azimuth * dt)))), int(max_steps_per_sample))
    lam = np.tile(tsr, chi.size)
    scale = np.where(lam > 0.0, omega * tip / np.where(lam > 0.0, lam, 1.0), 0.0)
    cn_t, cc_t = uam.force_tables(blade.polars, ua, POLAR_GRID)
    consts = uam.constants(ua)
    rows = np.arange(blade.r.size)
    g0, dg = float(POLAR_GRID[0]), float(POLAR_GRID[1] - POLAR_GRID[0])

    def run(alpha, w, points=None):
        """(c_l, c_d) of the histories α, W (skew·tsr, n_azimuth, stations), or of those grid points only."""
        sc = scale
        if points is not None:
            alpha, w, sc = (np.ascontiguousarray(x[points]) for x in (alpha, w, scale))
        l_out = np.empty(alpha.shape)
        d_out = np.empty(alpha.shape)
        uam.cycle(alpha, w, sc, rows, blade.chord, cn_t, cc_t, consts, period / (n_azimuth * per_sample),
                  float(speed_of_sound), per_sample, int(revolutions), g0, dg, POLAR_GRID.size, l_out, d_out)
        return l_out, d_out

    return run


def flap_ua_ratios(blade: Blade, tsr_grid, skew_grid, ua, tip_mach: float, speed_of_sound: float, dt: float,
                   pitch: float = 0.0, options: BemOptions | None = None, skew_factor: float = DEFAULT_SKEW_FACTOR,
                   n_azimuth: int = 24, fixed_end_nodes: bool = False, revolutions: int = 2,
                   max_steps_per_sample: int = 100, du: float = 2e-2) -> np.ndarray:
    """(2, skew, tsr): the blades' aerodynamic flap damping with the elements loaded by UnsteadyAero
    through the revolution (as `cycle_rotor_tables`, the induction re-solved at the flap rate), over
    the Lock number's (as `flap_damping_ratios`). A flap rate β̇ = b cos β (±du/R at |V| = 1) changes
    the 1P flap moment by −(C cos β + C_q sin β) b: [0] C, the damping in phase with the rate; [1] C_q,
    the part UnsteadyAero's lag puts a quarter period later, in phase with the flap angle, so ΩC_q acts
    as an aerodynamic flap stiffness. [0] is held within [0, RATIO_MAX], [1] within ±RATIO_MAX;
    at λ = 0 they are 1 and 0. UnsteadyAero switches its time constants with the sign of α̇ and
    near its break points, so a tip plunge much below 1 % of |V| picks up those switches instead of
    a derivative: du = 0.02 is smooth over the grid and within 1 % of du = 0.05 where both are."""
    options = BemOptions() if options is None else options
    tsr, chi = _ua_grid_inputs("flap UA ratios", blade, pitch, tsr_grid, skew_grid, ua, tip_mach, speed_of_sound, dt)
    if not (math.isfinite(du) and 0.0 < du < 0.05):
        raise ModelError(f"flap UA ratios: du {du!r} must be in (0, 0.05)")
    rs, chords, sigmas, thetas, al, cl, cd, opts, nb, tip, hub = _packed(blade, float(pitch), options, fixed_end_nodes)
    run = _ua_runner(blade, tsr, chi, ua, tip_mach, speed_of_sound, dt, int(n_azimuth), revolutions,
                     max_steps_per_sample)
    moment = []
    for sign in (1.0, -1.0):
        args = (tsr, chi, rs, chords, sigmas, thetas, al, cl, cd, opts, nb, tip, hub, float(skew_factor),
                int(n_azimuth), sign * du, 0.0, 0.0)
        st = _kept(lambda: _grid_inflow(*args), "grid", *args)
        c_l, c_d = run(st[0], st[2])
        fn = st[2] * st[2] * chords * (c_l * np.cos(st[1]) + c_d * np.sin(st[1]))
        moment.append(np.trapezoid(fn * rs, rs, axis=-1))
    dm = (moment[0] - moment[1]) / (2.0 * du / tip)  # per unit flap rate, (points, n_azimuth)
    beta = 2.0 * math.pi * (np.arange(n_azimuth) + 0.5) / n_azimuth
    c_in = -2.0 * (dm * np.cos(beta)).mean(axis=1)
    c_q = -2.0 * (dm * np.sin(beta)).mean(axis=1)
    lock = 2.0 * math.pi * np.tile(tsr, chi.size) / tip * float(np.trapezoid(chords * rs ** 3, rs))
    ok = lock > 0.0
    out = np.zeros((2, chi.size * tsr.size))
    out[0] = np.where(ok, c_in / np.where(ok, lock, 1.0), 1.0)
    out[1] = np.where(ok, c_q / np.where(ok, lock, 1.0), 0.0)
    if not np.all(np.isfinite(out)):
        raise ModelError("flap UA ratios: non-finite values (check the blade, polars and UA constants)")
    out = out.reshape(2, chi.size, tsr.size)
    return np.stack([np.clip(out[0], 0.0, RATIO_MAX), np.clip(out[1], -RATIO_MAX, RATIO_MAX)])


def hub_loads(blade: Blade, wind: np.ndarray, omega: float, pitch: float = 0.0, rho: float = 1.225,
              options: BemOptions | None = None, skew_factor: float = DEFAULT_SKEW_FACTOR,
              n_azimuth: int = 72, fixed_end_nodes: bool = False, cone: float = 0.0,
              shear: tuple[float, float] = (0.0, 0.0)) -> dict[str, float | np.ndarray]:
    """Dimensional hub loads by direct azimuth integration, for wind `wind` (3,) m/s in the shaft
    frame (x downwind along the shaft) and rotor speed Ω ≥ 0 about +x, the blades coned downwind
    by `cone` rad, the normal wind sheared across the disk by `shear` = (s₁, s₂) (`shear_tables`).

    Returns force (3,) N and moment about the apex (3,) N·m in the same frame, the skew χ₀ (rad),
    λ and the coefficients (`asym`: M1_ASYM, M2_ASYM; `flap_loads`: MN, T1, T2); the check on the
    tables and on OpenFAST's hub loads."""
    options = BemOptions() if options is None else options
    v = np.asarray(wind, dtype=float)
    speed = float(np.linalg.norm(v))
    if v.shape != (3,) or not math.isfinite(speed) or speed <= 0.0 or v[0] <= 0.0:
        raise ModelError(f"hub loads: wind {wind!r} must be a finite 3-vector blowing downwind (x > 0)")
    _check_inputs(blade, float(pitch), float(rho))
    ip = v.copy()
    ip[0] = 0.0
    vip = float(np.linalg.norm(ip))
    e1 = ip / vip if vip > 1e-12 * speed else np.array([0.0, 1.0, 0.0])
    e2 = np.cross([1.0, 0.0, 0.0], e1)
    chi0 = math.atan2(vip, float(v[0]))
    lam = float(omega) * blade.tip_radius / speed
    c = np.empty(N_ALL)
    rs, chords, sigmas, thetas, al, cl, cd, opts, nb, tip, hub = _packed(blade, float(pitch), options, fixed_end_nodes)
    st = np.empty((4, int(n_azimuth), rs.size))
    _point_inflow(lam, chi0, rs, sigmas, thetas, al, cl, cd, opts, nb, tip, hub, float(skew_factor), st, float(cone),
                  float(shear[0]), float(shear[1]))
    _point_coefficients(st, rs, chords, thetas, al, cl, cd, nb, tip, c)
    q = 0.5 * rho * math.pi * blade.tip_radius ** 2 * speed ** 2
    x = np.array([1.0, 0.0, 0.0])
    force = q * (c[FX] * x + c[F1] * e1 + c[F2] * e2)
    moment = q * blade.tip_radius * (c[MX] * x + c[M1] * e1 + c[M2] * e2)
    return {"force": force, "moment": moment, "skew": chi0, "tsr": lam, "coef": c[:N_COEF], "asym": c[N_COEF:MN],
            "flap_loads": c[MN:]}


def element_states(blade: Blade, wind: np.ndarray, omega: float, pitch: float = 0.0,
                   options: BemOptions | None = None, skew_factor: float = DEFAULT_SKEW_FACTOR,
                   n_azimuth: int = 72, fixed_end_nodes: bool = False,
                   flap_rate: float = 0.0) -> dict[str, np.ndarray | float]:
    """The converged state of every element over azimuth, as `hub_loads` solves it: for wind
    `wind` (3,) m/s in the shaft frame and rotor speed Ω about +x, arrays (n_azimuth, stations) of
    the angle of attack α (rad), inflow angle φ (rad) and relative speed W (m/s), with the blade
    angle β (n_azimuth,) from ê₁, the in-plane wind direction ê₁ (3,) and the skew χ₀ (rad). A
    station that carries no load (at the tip with tip loss) has W = 0. What other load
    coefficients than the polars (AeroDyn's unsteady airfoil model, `furl_twin.analysis.ua_steady`)
    would make of the same inflow is computed from these. With flap_rate b (rad/s) the blades flap
    downwind at β̇ = b cos β, so each element sees V_x − r β̇ (the induction re-solved)."""
    if int(n_azimuth) != n_azimuth or not 4 <= n_azimuth <= 720:
        raise ModelError(f"element states: n_azimuth {n_azimuth!r} must be a whole number in [4, 720]")
    beta = 2.0 * math.pi * (np.arange(n_azimuth) + 0.5) / n_azimuth
    dvn = -(np.asarray(blade.r, dtype=float)[None, :] * float(flap_rate)) * np.cos(beta)[:, None]
    s = deflected_loads(blade, wind, omega, dvn, np.zeros_like(dvn), pitch, options, skew_factor, fixed_end_nodes,
                        beta=beta)
    return {"alpha": s["alpha"], "phi": s["phi"], "w": s["w"], "beta": beta, "e1": s["e1"], "skew": s["skew"],
            "r": s["r"], "chord": blade.chord.copy()}


def deflected_loads(blade: Blade, wind: np.ndarray, omega: float, dvn: np.ndarray, dvt: np.ndarray,
                    pitch: float = 0.0, options: BemOptions | None = None,
                    skew_factor: float = DEFAULT_SKEW_FACTOR, fixed_end_nodes: bool = False,
                    load_coefficients: tuple[np.ndarray, np.ndarray] | None = None,
                    beta: np.ndarray | None = None) -> dict[str, np.ndarray | float]:
    """Element loads of a deflected, moving blade in skewed inflow, as `hub_loads` solves an element.

    wind (3,) m/s in the shaft frame, Ω rad/s; dvn, dvt (azimuths, stations) m/s what the blade's
    slope and velocity add to each element's normal and in-plane inflow at the azimuths `beta`
    (rad from ê₁; by default β_k = 2π(k + ½)/n_azimuth, n_azimuth the rows of dvn):
    V_x = V_n + dvn, V_y = Ωr + V_ip sin β + dvt, the induction
    solved at each element as AeroDyn solves it every step. Returns f_n, f_t (n_azimuth, stations)
    N/m for ½ρ = 1 and the inflow φ, W, α they were loaded at (zero where a station carries no
    load), the azimuths β, ê₁ (3,), ê₂ (3,), the skew χ₀ and the stations' radii.
    load_coefficients as `skewed_rotor_tables`. Several states at the same Ω (a harmonic balance's):
    wind (states, 3), dvn, dvt (states, azimuths, stations); every result but β and r then has the
    states first (solved together, in parallel)."""
    options = BemOptions() if options is None else options
    v = np.asarray(wind, dtype=float)
    many = v.ndim == 2
    v = v if many else v[None]
    speed = np.linalg.norm(v, axis=-1) if v.ndim == 2 else np.zeros(0)
    if v.ndim != 2 or v.shape[1] != 3 or not np.all(np.isfinite(speed)) or np.any(speed <= 0.0) or np.any(v[:, 0] <= 0.0):
        raise ModelError(f"skewed BEM: wind {wind!r} must be a finite 3-vector blowing downwind (x > 0)")
    dvn = np.ascontiguousarray(dvn if many else np.asarray(dvn)[None], dtype=np.float64)
    dvt = np.ascontiguousarray(dvt if many else np.asarray(dvt)[None], dtype=np.float64)
    if dvn.ndim != 3 or dvn.shape != dvt.shape or dvn.shape[0] != v.shape[0] or dvn.shape[2] != blade.r.size or not (
            np.all(np.isfinite(dvn)) and np.all(np.isfinite(dvt))):
        raise ModelError(f"deflected loads: dvn, dvt must be finite arrays of one shape (azimuths, {blade.r.size} stations)")
    naz = dvn.shape[1]
    if beta is None:
        beta = 2.0 * math.pi * (np.arange(naz) + 0.5) / naz
    beta = np.ascontiguousarray(beta, dtype=np.float64)
    if beta.shape != (naz,) or not np.all(np.isfinite(beta)):
        raise ModelError(f"deflected loads: beta must be {naz} finite azimuths (rad)")
    _check_inputs(blade, float(pitch), 1.0)
    rs, chords, sigmas, thetas, al, cl, cd, opts, nb, tip, hub = _packed(blade, float(pitch), options, fixed_end_nodes)
    cl_l, cd_l = cl, cd
    if load_coefficients is not None:
        cl_l, cd_l = (np.ascontiguousarray(x, dtype=np.float64) for x in load_coefficients)
        if cl_l.shape != cl.shape or cd_l.shape != cl.shape:
            raise ModelError(f"deflected loads: load coefficients must be arrays of shape {cl.shape}")
    e1 = np.empty((v.shape[0], 3))
    vip, chi0 = np.empty(v.shape[0]), np.empty(v.shape[0])
    for k in range(v.shape[0]):
        ip = v[k].copy()
        ip[0] = 0.0
        vip[k] = float(np.linalg.norm(ip))
        e1[k] = ip / vip[k] if vip[k] > 1e-12 * float(speed[k]) else np.array([0.0, 1.0, 0.0])
        chi0[k] = math.atan2(vip[k], float(v[k, 0]))
    out = np.zeros((v.shape[0], 5) + dvn.shape[1:])
    _deflected(np.ascontiguousarray(v[:, 0]), vip, float(omega), chi0, beta, dvn, dvt, rs, chords, sigmas, thetas, al,
               cl, cd, opts, nb, tip, hub, float(skew_factor), cl_l, cd_l, out)
    e2 = np.cross([1.0, 0.0, 0.0], e1)
    one = (lambda x: x) if many else (lambda x: x[0])
    return {"fn": one(out[:, 0]), "ft": one(out[:, 1]), "phi": one(out[:, 2]), "w": one(out[:, 3]),
            "alpha": one(out[:, 4]), "beta": beta, "e1": one(e1), "e2": one(e2),
            "skew": chi0 if many else float(chi0[0]), "r": rs.copy()}
