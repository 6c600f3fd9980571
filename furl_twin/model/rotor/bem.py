"""Steady blade-element momentum (BEM) theory with guaranteed convergence (Ning 2014).

Each blade station is solved for its inflow angle φ alone: the residual
    R(φ) = λ_r sin φ / (1 − a(φ)) − (cos φ − σ′ c_t / (4F sin φ))        (momentum region, φ > 0)
    R(φ) = λ_r sin φ (1 − k(φ))  − (cos φ − σ′ c_t / (4F sin φ))        (propeller brake, φ < 0)
is Ning's residual (S. A. Ning, "A simple solution method for the blade element momentum
equations with guaranteed convergence", Wind Energy 17, 2014) multiplied by the local speed
ratio λ_r = Ωr/V > 0, which keeps its roots and sign and makes it finite at λ_r = 0, so a
stationary rotor is the continuous limit of a turning one. a(φ) follows from k = σ′c_n/(4F sin²φ):
a = k/(1+k) up to k = 2/3 (a = 0.4), above it Buhl's empirical (Glauert) high-induction curve.
A sign change is bracketed in (0, π/2], else in [−π/4, 0), else in [π/2, π) (Ning's order; a
slow section, λ_r < 1, tries [π/2, π) before the propeller-brake range) and Brent's method finds
the root, so every station converges. Prandtl tip and hub losses
F = (2/π) acos(exp(−B(R − r)/(2r|sin φ|))) · (2/π) acos(exp(−B(r − R_h)/(2R_h|sin φ|))).

Conventions: α = φ − (twist + pitch), twist and pitch positive towards feather (AeroDyn). The
wind speed is the component normal to the rotor plane; precone, shaft tilt and skew are not
modelled here (the dynamics applies its own yaw-error law to these aligned-rotor results).
Loads are per blade per unit span, integrated over the stations by the trapezoidal rule (as
AeroDyn does over its nodes); a station at r ≥ tip radius (F = 0) or r ≤ hub radius with hub
loss carries no load. The coefficients do not depend on wind speed or density (one polar per
station, no Reynolds or Mach effects), so `rotor_tables` is one table per pitch.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from furl_twin.errors import ModelError
from furl_twin.model.polar import Polar, interp_uniform, wrap_scalar

_EPS = 1e-6  # rad: bracket margin from φ = 0 and φ = π (Ning)
_TWO_THIRDS = 2.0 / 3.0


@dataclass(frozen=True)
class Blade:
    """Aerodynamic blade: stations r (m from the rotor centre, increasing), chord (m), twist (rad,
    positive towards feather), one `Polar` per station, number of blades, tip and hub radius (m)."""

    r: np.ndarray
    chord: np.ndarray
    twist: np.ndarray
    polars: tuple[Polar, ...]
    n_blades: int
    tip_radius: float
    hub_radius: float
    name: str = ""

    def __post_init__(self) -> None:
        r = np.ascontiguousarray(self.r, dtype=np.float64)
        c = np.ascontiguousarray(self.chord, dtype=np.float64)
        t = np.ascontiguousarray(self.twist, dtype=np.float64)
        pol = tuple(self.polars)
        label = f"blade {self.name!r}" if self.name else "blade"
        if r.ndim != 1 or r.size < 2:
            raise ModelError(f"{label}: needs at least 2 stations")
        if c.shape != r.shape or t.shape != r.shape or len(pol) != r.size:
            raise ModelError(f"{label}: r, chord, twist and polars must have the same length ({r.size})")
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(c)) and np.all(np.isfinite(t))):
            raise ModelError(f"{label}: r, chord and twist must be finite")
        if np.any(np.diff(r) <= 0.0):
            raise ModelError(f"{label}: station radii must be strictly increasing")
        if np.any(c <= 0.0):
            raise ModelError(f"{label}: chord must be > 0 at every station")
        if not all(isinstance(p, Polar) for p in pol):
            raise ModelError(f"{label}: every station needs a Polar")
        if int(self.n_blades) != self.n_blades or not 1 <= self.n_blades <= 20:
            raise ModelError(f"{label}: n_blades {self.n_blades!r} must be a whole number in [1, 20]")
        tip, hub = float(self.tip_radius), float(self.hub_radius)
        if not (math.isfinite(tip) and math.isfinite(hub) and 0.0 <= hub < tip):
            raise ModelError(f"{label}: need 0 <= hub_radius ({hub:g} m) < tip_radius ({tip:g} m)")
        tol = 1e-9 * tip
        if r[0] < hub - tol or r[-1] > tip + tol:
            raise ModelError(f"{label}: stations {r[0]:g}..{r[-1]:g} m must lie within hub {hub:g} m and tip {tip:g} m")
        object.__setattr__(self, "r", r)
        object.__setattr__(self, "chord", c)
        object.__setattr__(self, "twist", t)
        object.__setattr__(self, "polars", pol)
        object.__setattr__(self, "n_blades", int(self.n_blades))
        object.__setattr__(self, "tip_radius", tip)
        object.__setattr__(self, "hub_radius", hub)

    @property
    def solidity(self) -> float:
        """Rotor solidity: blade planform area B∫c dr over the disk area πR²."""
        return float(self.n_blades * np.trapezoid(self.chord, self.r) / (math.pi * self.tip_radius ** 2))


@dataclass(frozen=True)
class BemOptions:
    """BEM switches (AeroDyn names in brackets): Prandtl tip loss [TipLoss], hub loss [HubLoss],
    tangential induction [TanInd], drag in the axial [AIDrag] and tangential [TIDrag] induction."""

    tip_loss: bool = True
    hub_loss: bool = True
    tangential_induction: bool = True
    axial_drag: bool = True
    tangential_drag: bool = True


@dataclass(frozen=True)
class BemResult:
    """Steady rotor loads and the converged state of every station.

    thrust N, torque N·m, power W; ct = T/(½ρπR²V²), cq = Q/(½ρπR³V²), cp = P/(½ρπR²V³);
    a_mean: the azimuth-averaged axial induction F·a averaged over the swept annulus by area.
    Per station: a, ap (a′), phi, alpha (rad), F (Prandtl factor), cl, cd, and fn, ft, the normal
    (thrust-wise) and tangential (torque-wise) force per blade per unit span (N/m).
    """

    wind_speed: float
    omega: float
    pitch: float
    rho: float
    tsr: float
    thrust: float
    torque: float
    power: float
    ct: float
    cq: float
    cp: float
    a_mean: float
    r: np.ndarray
    a: np.ndarray
    ap: np.ndarray
    phi: np.ndarray
    alpha: np.ndarray
    F: np.ndarray
    cl: np.ndarray
    cd: np.ndarray
    fn: np.ndarray
    ft: np.ndarray


# The element solver, compiled, shared by this module's aligned rotor and skew_bem's elements in
# skewed inflow: one station at one local speed ratio, its polar looked up on the polar's own angles
# (np.interp) or, with OPT_UNIFORM, on a uniform grid in O(1) (skew_bem's POLAR_GRID).
OPT_TIP, OPT_HUB, OPT_TAN, OPT_AXIAL_DRAG, OPT_TAN_DRAG, OPT_FIXED, OPT_UNIFORM = range(7)


def element_options(options: BemOptions, fixed_end_nodes: bool = False, uniform_polar: bool = False) -> np.ndarray:
    """The switches of `element_state`/`solve_element` as one bool array (OPT_* indices): options,
    AeroDyn's fixed end nodes (read by skew_bem) and whether the polars sit on a uniform angle grid."""
    return np.array([options.tip_loss, options.hub_loss, options.tangential_induction, options.axial_drag,
                     options.tangential_drag, bool(fixed_end_nodes), bool(uniform_polar)], dtype=np.bool_)


@njit(cache=True)
def _loss(tip_loss, hub_loss, nb, r, tip, hub, s_abs):
    """Prandtl's tip and hub loss factor F at |sin φ| = s_abs."""
    f = 1.0
    if tip_loss:
        x = 0.5 * nb * (tip - r) / (r * s_abs) if s_abs > 0.0 else 1e300
        f *= 2.0 / math.pi * math.acos(min(1.0, math.exp(-x)))
    if hub_loss and hub > 0.0:
        x = 0.5 * nb * (r - hub) / (hub * s_abs) if s_abs > 0.0 else 1e300
        f *= 2.0 / math.pi * math.acos(min(1.0, math.exp(-x)))
    return f


_interp_uniform = njit(cache=True)(interp_uniform)
_wrap = njit(cache=True)(wrap_scalar)


@njit(cache=True)
def polar_at(alpha, al, y, uniform):
    """y at α from the angles al: linear on any ascending al, or in O(1) when al is uniform."""
    if uniform:
        return _interp_uniform(alpha, al[0], al[1] - al[0], y)
    return np.interp(alpha, al, y)


@njit(cache=True)
def element_state(phi, lam, r, sigma, theta, al, cl_t, cd_t, opts, nb, tip, hub):
    """(residual, a, a′, F, α, c_l, c_d, W/V) of one element at inflow angle φ: Ning's residual times
    the local speed ratio λ_r (module docstring), solidity σ′, twist + pitch θ, polar (al, cl_t, cd_t)."""
    s, c = math.sin(phi), math.cos(phi)
    alpha = _wrap(phi - theta)
    uniform = opts[OPT_UNIFORM]
    cl = polar_at(alpha, al, cl_t, uniform)
    cd = polar_at(alpha, al, cd_t, uniform)
    cn = cl * c + (cd * s if opts[OPT_AXIAL_DRAG] else 0.0)
    ct = cl * s - (cd * c if opts[OPT_TAN_DRAG] else 0.0)
    F = _loss(opts[OPT_TIP], opts[OPT_HUB], nb, r, tip, hub, abs(s))
    k = sigma * cn / (4.0 * F * s * s)
    g = sigma * ct / (4.0 * F * s) if opts[OPT_TAN] else 0.0  # = k′ cos φ
    tang = c - g  # cos φ (1 − k′)
    if phi > 0.0 and k <= _TWO_THIRDS:
        # momentum: a = k/(1+k), so 1/(1 − a) = 1 + k (no pole at k = −1)
        a = k / (1.0 + k) if abs(1.0 + k) > 1e-12 else 0.0
        res = lam * s * (1.0 + k) - tang
        w = 1.0 / (s * (1.0 + k)) if abs(1.0 + k) > 1e-12 else abs(lam / c)
    elif phi > 0.0:  # Buhl's empirical curve above a = 0.4
        g1 = 2.0 * F * k - (10.0 / 9.0 - F)
        g2 = 2.0 * F * k - F * (4.0 / 3.0 - F)
        g3 = 2.0 * F * k - (25.0 / 9.0 - 2.0 * F)
        if abs(g3) < 1e-6:
            a = 1.0 - 0.5 / math.sqrt(g2)
        else:
            a = (g1 - math.sqrt(g2)) / g3
        res = lam * s / (1.0 - a) - tang
        w = (1.0 - a) / s
    else:  # propeller brake
        one_k = 1.0 - k
        res = lam * s * one_k - tang
        a = k / (k - 1.0) if abs(one_k) > 1e-12 else 0.0
        w = abs(1.0 / (s * one_k)) if abs(one_k) > 1e-12 else abs(lam / c)
    ap = 0.0
    if opts[OPT_TAN] and lam > 0.0 and abs(c) > 1e-12 and abs(tang) > 1e-15:
        kp = g / c
        ap = kp / (1.0 - kp)
    return res, a, ap, F, alpha, cl, cd, abs(w)


@njit(cache=True)
def _residual(phi, lam, r, sigma, theta, al, cl_t, cd_t, opts, nb, tip, hub):
    return element_state(phi, lam, r, sigma, theta, al, cl_t, cd_t, opts, nb, tip, hub)[0]


@njit(cache=True)
def _brent(a, b, fa, fb, lam, r, sigma, theta, al, cl_t, cd_t, opts, nb, tip, hub):
    """Brent–Dekker root of the residual on [a, b] with f(a)·f(b) ≤ 0 (bracket kept at every step),
    to 1e-12 rad."""
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    c, fc = a, fa
    d = e = b - a
    for _ in range(200):
        if fb * fc > 0.0:
            c, fc = a, fa
            d = e = b - a
        if abs(fc) < abs(fb):
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
        tol = 2.0 * 1e-16 * abs(b) + 0.5e-12
        m = 0.5 * (c - b)
        if abs(m) <= tol or fb == 0.0:
            return b
        if abs(e) >= tol and abs(fa) > abs(fb):
            s = fb / fa
            if a == c:
                p, q = 2.0 * m * s, 1.0 - s
            else:
                q, rr = fa / fc, fb / fc
                p = s * (2.0 * m * q * (q - rr) - (b - a) * (rr - 1.0))
                q = (q - 1.0) * (rr - 1.0) * (s - 1.0)
            if p > 0.0:
                q = -q
            else:
                p = -p
            if 2.0 * p < min(3.0 * m * q - abs(tol * q), abs(e * q)):
                e, d = d, p / q
            else:
                d = e = m
        else:
            d = e = m
        a, fa = b, fb
        b += d if abs(d) > tol else (tol if m > 0.0 else -tol)
        fb = _residual(b, lam, r, sigma, theta, al, cl_t, cd_t, opts, nb, tip, hub)
    return b


@njit(cache=True)
def solve_element(lam, r, sigma, theta, al, cl_t, cd_t, opts, nb, tip, hub):
    """Inflow angle φ of one element (arguments as `element_state`); NaN when no bracket exists.
    A sign change in (0, π/2], else in the propeller-brake range [−π/4, 0) or in [π/2, π), then
    Brent. Ning tries the brake range first; a slow section (λ_r < 1, e.g. a parked or starting
    rotor) tries [π/2, π) first, where the blade's own swirl exceeds its speed, the physical state
    there (the brake range gives a > 1 nonsense)."""
    half = 0.5 * math.pi
    flo = _residual(_EPS, lam, r, sigma, theta, al, cl_t, cd_t, opts, nb, tip, hub)
    fhi = _residual(half, lam, r, sigma, theta, al, cl_t, cd_t, opts, nb, tip, hub)
    if flo * fhi <= 0.0:
        return _brent(_EPS, half, flo, fhi, lam, r, sigma, theta, al, cl_t, cd_t, opts, nb, tip, hub)
    fpi = _residual(math.pi - _EPS, lam, r, sigma, theta, al, cl_t, cd_t, opts, nb, tip, hub)
    fm = _residual(-0.25 * math.pi, lam, r, sigma, theta, al, cl_t, cd_t, opts, nb, tip, hub)
    fe = _residual(-_EPS, lam, r, sigma, theta, al, cl_t, cd_t, opts, nb, tip, hub)
    brake = fm < 0.0 < fe
    if lam >= 1.0 and brake:
        return _brent(-0.25 * math.pi, -_EPS, fm, fe, lam, r, sigma, theta, al, cl_t, cd_t, opts, nb, tip, hub)
    if fhi * fpi <= 0.0:
        return _brent(half, math.pi - _EPS, fhi, fpi, lam, r, sigma, theta, al, cl_t, cd_t, opts, nb, tip, hub)
    if brake:
        return _brent(-0.25 * math.pi, -_EPS, fm, fe, lam, r, sigma, theta, al, cl_t, cd_t, opts, nb, tip, hub)
    return math.nan


@njit(cache=True)
def unloaded(opts, r, tip, hub):
    """Whether a station at r carries no load: at the tip with tip loss, at the hub with hub loss (F = 0)."""
    return (opts[OPT_TIP] and r >= tip * (1.0 - 1e-12)) or (opts[OPT_HUB] and hub > 0.0 and r <= hub * (1.0 + 1e-12))


def _solve_stations(blade: Blade, tsr: float, pitch: float, options: BemOptions):
    """Per-station state at tip-speed ratio tsr for unit wind speed (W in units of V)."""
    n = blade.r.size
    out = np.zeros((9, n))  # a, a′, φ, α, F, cl, cd, and the load coefficients cn, ct (with drag)
    w2 = np.zeros(n)  # (W/V)²
    tip, hub, nb = blade.tip_radius, blade.hub_radius, blade.n_blades
    opts = element_options(options)
    for i in range(n):
        r = float(blade.r[i])
        lam_r = tsr * r / tip
        sigma = nb * float(blade.chord[i]) / (2.0 * math.pi * r)
        theta = float(blade.twist[i]) + pitch
        pol = blade.polars[i]
        args = (lam_r, r, sigma, theta, pol.alpha, pol.cl, pol.cd, opts, nb, tip, hub)
        if unloaded(opts, r, tip, hub):
            phi = math.atan2(1.0, lam_r)
            alpha = (phi - theta + math.pi) % (2.0 * math.pi) - math.pi
            out[:, i] = (0.0, 0.0, phi, alpha, 0.0, np.interp(alpha, pol.alpha, pol.cl),
                         np.interp(alpha, pol.alpha, pol.cd), 0.0, 0.0)
            continue
        phi = solve_element(*args)
        if math.isnan(phi):
            raise ModelError(f"BEM: no inflow-angle bracket at r = {r:g} m (local speed ratio "
                             f"{lam_r:g}, twist+pitch {math.degrees(theta):g} deg)")
        _, a, ap, F, alpha, cl, cd, w = element_state(phi, *args)
        s, c = math.sin(phi), math.cos(phi)
        out[:, i] = (a, ap, phi, alpha, F, cl, cd, cl * c + cd * s, cl * s - cd * c)
        w2[i] = w * w
    return out, w2


def _check_inputs(blade: Blade, pitch: float, rho: float) -> None:
    if not isinstance(blade, Blade):
        raise ModelError(f"BEM: expected a Blade, got {type(blade).__name__}")
    if not math.isfinite(pitch) or abs(pitch) > math.pi:
        raise ModelError(f"BEM: pitch {pitch!r} rad must be finite and within ±π")
    if not (math.isfinite(rho) and rho > 0.0):
        raise ModelError(f"BEM: air density {rho!r} kg/m³ must be > 0")


def bem_solve(blade: Blade, wind_speed: float, omega: float, pitch: float = 0.0, rho: float = 1.225,
              options: BemOptions | None = None) -> BemResult:
    """Steady BEM loads of `blade` at wind speed V > 0 (m/s, normal to the rotor), rotor speed
    Ω ≥ 0 (rad/s), blade pitch (rad) and air density ρ (kg/m³). Ω = 0 is the parked rotor."""
    options = BemOptions() if options is None else options
    V, Om, pitch, rho = float(wind_speed), float(omega), float(pitch), float(rho)
    _check_inputs(blade, pitch, rho)
    if not (math.isfinite(V) and V > 0.0):
        raise ModelError(f"BEM: wind speed {wind_speed!r} m/s must be > 0")
    if not (math.isfinite(Om) and Om >= 0.0):
        raise ModelError(f"BEM: rotor speed {omega!r} rad/s must be finite and >= 0")
    R = blade.tip_radius
    tsr = Om * R / V
    st, w2 = _solve_stations(blade, tsr, pitch, options)
    a, ap, phi, alpha, F, cl, cd, cn, ct = st
    q = 0.5 * rho * V * V * w2 * blade.chord
    fn, ft = q * cn, q * ct
    r = blade.r
    B = blade.n_blades
    thrust = float(B * np.trapezoid(fn, r))
    torque = float(B * np.trapezoid(ft * r, r))
    power = torque * Om
    qa = 0.5 * rho * math.pi * R * R * V * V
    a_mean = float(np.trapezoid(F * a * r, r) * 2.0 / (r[-1] ** 2 - r[0] ** 2))
    return BemResult(V, Om, pitch, rho, tsr, thrust, torque, power, thrust / qa, torque / (qa * R),
                     power / (qa * V), a_mean, r.copy(), a, ap, phi, alpha, F, cl, cd, fn, ft)


@dataclass(frozen=True)
class RotorTables:
    """Non-dimensional aligned-rotor tables on a uniform tip-speed-ratio grid (for O(1) lookup).

    tsr, ct, cq, cp, a_mean: contiguous float64 arrays, tsr[i] = tsr0 + i·dtsr. Thrust
    T = ½ρπR²V²·ct, torque Q = ½ρπR³V²·cq, power ½ρπR²V³·cp, wake induction a_mean (see
    BemResult). parked_ct, parked_cq: the values at tsr = 0 (stationary rotor).
    """

    tsr: np.ndarray
    ct: np.ndarray
    cq: np.ndarray
    cp: np.ndarray
    a_mean: np.ndarray
    tsr0: float
    dtsr: float
    pitch: float
    tip_radius: float
    parked_ct: float
    parked_cq: float

    def lookup(self, tsr: float) -> tuple[float, float, float, float]:
        """(ct, cq, cp, a_mean) linearly interpolated at tsr (clamped to the grid)."""
        x = float(tsr)
        return (float(np.interp(x, self.tsr, self.ct)), float(np.interp(x, self.tsr, self.cq)),
                float(np.interp(x, self.tsr, self.cp)), float(np.interp(x, self.tsr, self.a_mean)))


def _coefficients(blade: Blade, tsr: float, pitch: float, rho: float, options: BemOptions):
    """(ct, cq, cp, a_mean) at one tip-speed ratio via a dimensional solve at V = 10 m/s."""
    v_ref = 10.0
    res = bem_solve(blade, v_ref, tsr * v_ref / blade.tip_radius, pitch, rho, options)
    return res.ct, res.cq, res.cp, res.a_mean


def _find_runaway(blade: Blade, pitch: float, rho: float, options: BemOptions, tsr_cap: float = 40.0) -> float:
    """Smallest tsr above the CP peak where CQ crosses zero (bisection on a coarse scan)."""
    step = 0.5
    prev_t = 0.0
    seen_positive = _coefficients(blade, 0.0, pitch, rho, options)[1] > 0.0
    t = step
    while t <= tsr_cap:
        q = _coefficients(blade, t, pitch, rho, options)[1]
        if q > 0.0:
            seen_positive = True
        elif seen_positive:
            lo, hi = prev_t, t
            for _ in range(30):
                mid = 0.5 * (lo + hi)
                if _coefficients(blade, mid, pitch, rho, options)[1] > 0.0:
                    lo = mid
                else:
                    hi = mid
            return 0.5 * (lo + hi)
        prev_t = t
        t += step
    raise ModelError(f"BEM: the rotor torque does not fall to zero below tip-speed ratio {tsr_cap:g} "
                     f"(pitch {math.degrees(pitch):g} deg); cannot place the runaway end of the table")


def rotor_tables(blade: Blade, tsr_grid=None, pitch: float = 0.0, rho: float = 1.225,
                 options: BemOptions | None = None) -> RotorTables:
    """CT, CQ, CP and mean induction against tip-speed ratio for the aligned rotor.

    tsr_grid: ascending uniform array of tsr ≥ 0, or None for 0 … 1.25 × the runaway tsr (where
    CQ falls back to 0) in steps of 0.05. ρ does not change the coefficients (no Reynolds effects).
    """
    options = BemOptions() if options is None else options
    pitch, rho = float(pitch), float(rho)
    _check_inputs(blade, pitch, rho)
    if tsr_grid is None:
        runaway = _find_runaway(blade, pitch, rho, options)
        dt = 0.05
        n = int(math.ceil(1.25 * runaway / dt)) + 1
        grid = dt * np.arange(n, dtype=np.float64)
    else:
        grid = np.ascontiguousarray(tsr_grid, dtype=np.float64)
        if grid.ndim != 1 or grid.size < 2 or not np.all(np.isfinite(grid)):
            raise ModelError("rotor tables: tsr_grid must be a 1-D array of at least 2 finite values")
        d = np.diff(grid)
        if grid[0] < 0.0 or np.any(d <= 0.0) or not np.allclose(d, d[0], rtol=1e-9, atol=1e-12):
            raise ModelError("rotor tables: tsr_grid must be uniform, strictly increasing and start at tsr >= 0")
    vals = np.array([_coefficients(blade, float(t), pitch, rho, options) for t in grid])
    parked = vals[0] if grid[0] == 0.0 else _coefficients(blade, 0.0, pitch, rho, options)
    dt = float(grid[1] - grid[0])
    return RotorTables(grid, np.ascontiguousarray(vals[:, 0]), np.ascontiguousarray(vals[:, 1]),
                       np.ascontiguousarray(vals[:, 2]), np.ascontiguousarray(vals[:, 3]),
                       float(grid[0]), dt, pitch, blade.tip_radius, float(parked[0]), float(parked[1]))


def optimal_tsr(tables: RotorTables) -> float:
    """Tip-speed ratio of the CP peak (parabola through the best grid point and its neighbours)."""
    i = int(np.argmax(tables.cp))
    if 0 < i < tables.cp.size - 1:
        y0, y1, y2 = tables.cp[i - 1], tables.cp[i], tables.cp[i + 1]
        den = y0 - 2.0 * y1 + y2
        if den < 0.0:
            return float(tables.tsr[i] + 0.5 * tables.dtsr * (y0 - y2) / den)
    return float(tables.tsr[i])


def runaway_tsr(tables: RotorTables) -> float:
    """First tsr above the CP peak where CQ crosses zero (linear between grid points); inf if none."""
    i0 = int(np.argmax(tables.cp))
    q = tables.cq
    for i in range(i0, q.size - 1):
        if q[i] > 0.0 >= q[i + 1]:
            return float(tables.tsr[i] + tables.dtsr * q[i] / (q[i] - q[i + 1]))
    return math.inf
