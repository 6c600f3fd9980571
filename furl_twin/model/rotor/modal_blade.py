"""The steady periodic rotor of ElastoDyn's modal blades in skewed inflow: a reference for the
spring-hinge blade of the twin (furl_twin.model.rotor.spring_hinge.flap) at one operating state, and
the tables of its steady response that the kernel reads (`static_tables`).

Each blade carries ElastoDyn's modes (flap 1 and 2 along the flap direction d̂ = cos ϑ x̂ + sin ϑ t̂,
the edge mode along d̂ = cos ϑ t̂ − sin ϑ x̂; ϑ the blade pitch plus structural twist, with which
ElastoDyn turns its mode shapes), deflection u(r, β) = Σ q_i(β) φ_i(r) d̂_i (frames as skew_bem: x̂
downwind along the shaft, the blade at β from ê₁ along ẑ_b, moving along t̂). Its elements are
loaded as skew_bem loads a rigid blade, with what the deflection adds to their inflow
(skew_bem.deflected_loads): the slope s = Σ q_i φ_i′ d̂_i turns each element, so its normal takes
−(s·x̂)(V·ẑ_b) of the wind along the blade and its in-plane inflow +(s·t̂)(V·ẑ_b), and the
element's velocity Σ q̇_i φ_i d̂_i is taken off its inflow; the induction is solved at every element
as AeroDyn solves it each step, so the loads are nonlinear in the deflection. The modal equations at
constant Ω,

    M q̈ + C q̇ + [K_e + Ω²(K_cf − S)] q = ∫ φ_i f·d̂_i dr + (∫ m φ_i dr) g⃗·d̂_i,

with M = ∫m φ_i φ_j d̂_i·d̂_j, K_e the bending stiffness (FlpStff for flap modes, EdgStff for the
edge mode, FlStTunr on the diagonal), K_cf = ∫N φ_i′ φ_j′ d̂_i·d̂_j the centrifugal stiffening with
the tension N(r) = ∫_r m s Ω² ds, S = ∫m φ_i φ_j (d̂_i·t̂)(d̂_j·t̂) the spin softening of the in-plane
motion and C = 2ζ_i K_e/ω_i (ElastoDyn's damping, ω_i the mode's frequency at rest), are solved for
the periodic state by harmonic balance: harmonics 0 … H of β, the loads evaluated at n_azimuth
points.

In a periodic state the rotor's angular momentum returns every revolution, so the mean load the
rotor puts on its shaft is the mean aerodynamic load on its deflected blades (about the apex: each
element's force at its deflected position, along its turned normal and tangent) plus its weight,
whose moment has no vertical part. No structural reaction needs computing; the structure only sets
the deflection. Pure numpy on the model's element solve; no I/O.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from furl_twin.errors import ModelError
from furl_twin.model.rotor import skew_bem
from furl_twin.model.rotor.bem import BemOptions, Blade
from furl_twin.model.rotor.unsteady_airfoil import periodic_coefficients

MODE_NAMES = ("flap1", "flap2", "edge")


def mode_shape(coef, x, length: float):
    """φ, φ′ (1/m), φ″ (1/m²) of ElastoDyn's mode polynomial Σ c_k x^k (k = 2 … 6, coef its c₂ … c₆) at
    blade fractions x of a blade `length` m long."""
    phi = sum(c * x ** (k + 2) for k, c in enumerate(coef))
    d1 = sum((k + 2) * c * x ** (k + 1) for k, c in enumerate(coef)) / length
    d2 = sum((k + 2) * (k + 1) * c * x ** k for k, c in enumerate(coef)) / length ** 2
    return phi, d1, d2


@dataclass(frozen=True)
class BladeModes:
    """ElastoDyn's blade modes on its BldNodes equal elements: element centres r (m from the apex)
    and masses (kg), the flap and edge stiffness (N·m²) there, and per mode (`MODE_NAMES`) the
    polynomial coefficients of x² … x⁶ (x the fraction of the blade length), its direction ('flap'
    or 'edge'), structural damping (fraction of critical) and modal stiffness tuner."""

    hub_radius: float
    length: float
    r: np.ndarray
    mass: np.ndarray
    flap_stiffness: np.ndarray
    edge_stiffness: np.ndarray
    coefficients: dict[str, tuple[float, ...]]
    direction: dict[str, str]
    damping: dict[str, float]
    tuner: dict[str, float]

    def shape(self, name: str, r) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """φ, φ′ (1/m), φ″ (1/m²) of mode `name` at radii r (m from the apex), φ = 1 at the tip."""
        return mode_shape(self.coefficients[name], (np.asarray(r, dtype=float) - self.hub_radius) / self.length,
                          self.length)


@dataclass(frozen=True)
class ModalSystem:
    """The modal matrices of some of a blade's modes at mode axis ϑ, and their shapes at the aerodynamic
    stations: d̂_i·x̂ and d̂_i·t̂ (n,), mass, bending stiffness, centrifugal stiffness per Ω², spin
    softening per Ω², damping (n, n), ∫m φ_i dr (n,), φ_i and φ_i′ at the stations (n, stations)."""

    names: tuple[str, ...]
    dx: np.ndarray
    dt: np.ndarray
    mass: np.ndarray
    stiffness: np.ndarray
    centrifugal: np.ndarray
    softening: np.ndarray
    damping: np.ndarray
    weight: np.ndarray
    phi: np.ndarray
    slope: np.ndarray

    def frequencies(self, omega: float = 0.0) -> np.ndarray:
        """The undamped natural frequencies (Hz) at rotor speed Ω (rad/s), ascending."""
        k = self.stiffness + omega ** 2 * (self.centrifugal - self.softening)
        w2 = np.linalg.eigvals(np.linalg.solve(self.mass, k)).real
        return np.sqrt(np.sort(np.clip(w2, 0.0, None))) / (2.0 * math.pi)


def modal_system(modes, names: Sequence[str], axis: float, stations: np.ndarray) -> ModalSystem:
    """ModalSystem of the modes `names` of `modes` (BladeModes) turned by
    `axis` (rad) off the shaft, with shapes at the aerodynamic `stations` (m from the apex)."""
    names = tuple(names)
    if not names or any(n not in modes.coefficients for n in names) or len(set(names)) != len(names):
        raise ModelError(f"modal system: modes {names!r} must be distinct names of {tuple(modes.coefficients)}")
    r, m = modes.r, modes.mass
    dr = modes.length / r.size
    shapes = [modes.shape(n, r) for n in names]
    ca, sa = math.cos(axis), math.sin(axis)
    flap = [modes.direction[n] == "flap" for n in names]
    dx = np.array([ca if f else -sa for f in flap])
    dt = np.array([sa if f else ca for f in flap])
    dot = np.outer(dx, dx) + np.outer(dt, dt)
    tension = np.cumsum((m * r)[::-1])[::-1] - 0.5 * m * r
    n = len(names)
    mass, kcf, soft, ke = (np.zeros((n, n)) for _ in range(4))
    for i in range(n):
        for j in range(n):
            pi, pj = shapes[i], shapes[j]
            mass[i, j] = float((m * pi[0] * pj[0]).sum()) * dot[i, j]
            kcf[i, j] = float((tension * pi[1] * pj[1]).sum() * dr) * dot[i, j]
            soft[i, j] = float((m * pi[0] * pj[0]).sum()) * dt[i] * dt[j]
            if flap[i] == flap[j]:
                ei = modes.flap_stiffness if flap[i] else modes.edge_stiffness
                ke[i, j] = float((ei * pi[2] * pj[2]).sum() * dr)
        ke[i, i] *= modes.tuner[names[i]]
    omega0 = np.sqrt(np.diag(ke) / np.diag(mass))
    damping = 2.0 * np.array([modes.damping[nm] for nm in names])[:, None] * ke / omega0[:, None]
    at = [modes.shape(nm, stations) for nm in names]
    return ModalSystem(names, dx, dt, mass, ke, kcf, soft, damping, np.array([float((m * s[0]).sum()) for s in shapes]),
                       np.array([s[0] for s in at]), np.array([s[1] for s in at]))


@dataclass(frozen=True)
class PeriodicRotor:
    """A periodic state: the modal coordinates' harmonics (modes, 2H + 1: mean, then cos hβ, sin hβ
    for h = 1 … H; m at the tip), the hub force (3,) N and moment about the apex (3,) N·m in the shaft
    frame (x̂, and the in-plane ê₁, ê₂ of the result), the residual's largest harmonic (N), and ê₁."""

    harmonics: np.ndarray
    force: np.ndarray
    moment: np.ndarray
    residual: float
    e1: np.ndarray


class _Rotor:
    """One state's loads and modal residual as functions of the harmonics."""

    def __init__(self, blade, system, wind, omega, gravity, pitch, rho, options, skew_factor, fixed_end_nodes,
                 load_coefficients, n_azimuth, harmonics, unsteady):
        self.blade, self.system, self.wind, self.omega = blade, system, np.asarray(wind, float), float(omega)
        self.args = (pitch, options, skew_factor, fixed_end_nodes, load_coefficients)
        self.unsteady = unsteady
        self.half_rho = 0.5 * rho
        beta = 2.0 * math.pi * (np.arange(n_azimuth) + 0.5) / n_azimuth
        cols, dcols, ddcols = [np.ones_like(beta)], [np.zeros_like(beta)], [np.zeros_like(beta)]
        for h in range(1, harmonics + 1):
            c, s = np.cos(h * beta), np.sin(h * beta)
            cols += [c, s]
            dcols += [-h * s, h * c]
            ddcols += [-h * h * c, -h * h * s]
        self.basis, self.d1, self.d2 = np.array(cols).T, np.array(dcols).T, np.array(ddcols).T
        self.beta = beta
        ip = self.wind.copy()
        ip[0] = 0.0
        vip = float(np.linalg.norm(ip))
        self.vip = vip
        self.e1 = ip / vip if vip > 1e-12 * float(np.linalg.norm(self.wind)) else np.array([0.0, 1.0, 0.0])
        self.e2 = np.cross([1.0, 0.0, 0.0], self.e1)
        self.er = np.cos(beta)[:, None] * self.e1 + np.sin(beta)[:, None] * self.e2
        self.tv = -np.sin(beta)[:, None] * self.e1 + np.cos(beta)[:, None] * self.e2
        g = np.asarray(gravity, dtype=float)
        self.g_t = self.tv @ g
        self.g_x = float(g[0])
        self.k = system.stiffness + self.omega ** 2 * (system.centrifugal - system.softening)
        # the loads of every deflection asked for (each solve asks for some twice, `prefetch` ahead)
        self._kept: dict[bytes, tuple] = {}

    def _motion(self, x):
        q = x @ self.basis.T  # (modes, azimuths)
        qd = self.omega * (x @ self.d1.T)
        sy = self.system
        s_x = q.T @ (sy.slope * sy.dx[:, None])
        s_t = q.T @ (sy.slope * sy.dt[:, None])
        u_x = qd.T @ (sy.phi * sy.dx[:, None])
        u_t = qd.T @ (sy.phi * sy.dt[:, None])
        return q, qd, s_x, s_t, u_x, u_t

    def loads(self, x):
        x = np.asarray(x, dtype=float)
        key = x.tobytes()
        if key not in self._kept:
            prefetch([(self, x)])
        return self._kept[key]

    def _inflow_change(self, x):
        """(q, s_x, s_t, dvn, dvt): the deflection's modal coordinates, slopes and what it adds to each
        element's normal and in-plane inflow (skew_bem.deflected_loads)."""
        q, qd, s_x, s_t, u_x, u_t = self._motion(x)
        along = self.vip * np.cos(self.beta)[:, None]
        return q, s_x, s_t, -s_x * along - u_x, s_t * along + u_t

    def _keep(self, x, q, s_x, s_t, fn, ft):
        self._kept[np.asarray(x, dtype=float).tobytes()] = (q, s_x, s_t, self.half_rho * fn, self.half_rho * ft)

    def residual(self, x):
        x = x.reshape(len(self.system.names), -1)
        q, _, _, fn, ft = self.loads(x)
        sy, r = self.system, self.blade.r
        gen = np.trapezoid(sy.phi[:, None, :] * (fn[None] * sy.dx[:, None, None] + ft[None] * sy.dt[:, None, None]),
                           r, axis=2)
        gen += sy.weight[:, None] * (sy.dx[:, None] * self.g_x + sy.dt[:, None] * self.g_t[None, :])
        lhs = (self.omega ** 2 * sy.mass @ (x @ self.d2.T) + self.omega * sy.damping @ (x @ self.d1.T) + self.k @ q)
        res = lhs - gen
        return (res @ self.basis / np.sum(self.basis ** 2, axis=0)).ravel()

    def hub(self, x):
        q, s_x, s_t, fn, ft = self.loads(x)
        sy, r = self.system, self.blade.r
        xv = np.array([1.0, 0.0, 0.0])
        # per azimuth and station: position, turned normal and tangent
        disp_x = q.T @ (sy.phi * sy.dx[:, None])
        disp_t = q.T @ (sy.phi * sy.dt[:, None])
        pos = (r[None, :, None] * self.er[:, None, :] + disp_x[..., None] * xv + disp_t[..., None] * self.tv[:, None, :])
        nrm = xv - s_x[..., None] * self.er[:, None, :]
        tng = self.tv[:, None, :] - s_t[..., None] * self.er[:, None, :]
        f = fn[..., None] * nrm + ft[..., None] * tng
        nb = self.blade.n_blades
        force = nb * np.trapezoid(f, r, axis=1).mean(axis=0)
        moment = nb * np.trapezoid(np.cross(pos, f), r, axis=1).mean(axis=0)
        return force, moment


def prefetch(pairs) -> None:
    """Solve and keep the loads of each (rotor, harmonics x) pair that its rotor does not hold yet, the
    states at one rotor speed together (skew_bem.deflected_loads, then UnsteadyAero through the
    revolution; in parallel over them, the same numbers as one by one)."""
    groups: dict[tuple, dict] = {}
    for rot, x in pairs:
        x = np.asarray(x, dtype=float).reshape(len(rot.system.names), -1)
        if x.tobytes() not in rot._kept:
            pitch, options, skew_factor, fixed, coefficients = rot.args
            key = (rot.omega, id(rot.blade), float(pitch), options, float(skew_factor), bool(fixed), id(coefficients),
                   id(rot.unsteady), rot.beta.size)
            groups.setdefault(key, {})[(id(rot), x.tobytes())] = (rot, x)
    for group in groups.values():
        todo = list(group.values())
        rot0 = todo[0][0]
        change = [rot._inflow_change(x) for rot, x in todo]
        out = skew_bem.deflected_loads(rot0.blade, np.stack([rot.wind for rot, _ in todo]), rot0.omega,
                                       np.stack([c[3] for c in change]), np.stack([c[4] for c in change]), *rot0.args)
        fn, ft = out["fn"], out["ft"]
        if rot0.unsteady is not None:
            ua, speed_of_sound, dt = rot0.unsteady
            cl, cd = periodic_coefficients(out["alpha"], out["w"], rot0.blade.chord, rot0.blade.polars, ua, rot0.omega,
                                           speed_of_sound, skew_bem.POLAR_GRID, dt)
            q_dyn = out["w"] ** 2 * rot0.blade.chord
            sp, cp = np.sin(out["phi"]), np.cos(out["phi"])
            fn, ft = q_dyn * (cl * cp + cd * sp), q_dyn * (cl * sp - cd * cp)
        for k, ((rot, x), (q, s_x, s_t, _, _)) in enumerate(zip(todo, change)):
            rot._keep(x, q, s_x, s_t, fn[k], ft[k])


def periodic_rotor(blade: Blade, system: ModalSystem, wind: np.ndarray, omega: float, gravity=(0.0, 0.0, 0.0),
                   pitch: float = 0.0, rho: float = 1.225, options: BemOptions | None = None,
                   skew_factor: float = skew_bem.DEFAULT_SKEW_FACTOR, fixed_end_nodes: bool = False,
                   load_coefficients: tuple[np.ndarray, np.ndarray] | None = None, n_azimuth: int = 72,
                   harmonics: int = 2, linear: bool = False, rigid: bool = False,
                   unsteady: tuple[Sequence, float, float] | None = None, tolerance: float = 1e-7) -> PeriodicRotor:
    """The periodic state of the modal blades at wind `wind` (3,) m/s in the shaft frame, rotor speed
    Ω > 0 rad/s and gravity (3,) m/s² in the same frame. The elements are loaded with the polars (or
    load_coefficients, as skew_bem) or, with unsteady = (UA parameters per station, speed of sound
    m/s, time step s), by UnsteadyAero through the revolution (unsteady_airfoil.periodic_coefficients), the induction
    from the polars as in AeroDyn. Newton's method with a finite-difference Jacobian at the
    undeflected blade (tip deflections of 0.1 mm; 1 mm with UnsteadyAero, whose discrete switches
    a smaller step would pick up), to `tolerance` m. linear: one step of it (the response linearized
    about the undeflected blade, the hub loads then taken on that deflection); rigid: no deflection."""
    if not (math.isfinite(omega) and omega > 0.0):
        raise ModelError(f"periodic rotor: rotor speed {omega!r} rad/s must be > 0")
    if int(harmonics) != harmonics or not 1 <= harmonics <= 6:
        raise ModelError(f"periodic rotor: harmonics {harmonics!r} must be a whole number in [1, 6]")
    if int(n_azimuth) != n_azimuth or n_azimuth < 4 * harmonics + 4:
        raise ModelError(f"periodic rotor: n_azimuth {n_azimuth!r} must be a whole number >= {4 * harmonics + 4}")
    options = BemOptions() if options is None else options
    rot = _Rotor(blade, system, wind, omega, gravity, pitch, rho, options, skew_factor, fixed_end_nodes,
                 load_coefficients, int(n_azimuth), int(harmonics), unsteady)
    size = len(system.names) * (2 * harmonics + 1)
    if rigid:
        x, res = np.zeros(size), rot.residual(np.zeros(size))
    else:
        x, res = _solve(rot, size, unsteady is not None, linear, tolerance)
    xm = x.reshape(len(system.names), -1)
    force, moment = rot.hub(xm)
    if not (np.all(np.isfinite(force)) and np.all(np.isfinite(moment))):
        raise ModelError("periodic rotor: non-finite hub loads")
    return PeriodicRotor(xm, force, moment, float(np.abs(res).max()), rot.e1)


def hub_loads(blade: Blade, system: ModalSystem, wind: np.ndarray, omega: float, harmonics: np.ndarray,
              pitch: float = 0.0, rho: float = 1.225, options: BemOptions | None = None,
              skew_factor: float = skew_bem.DEFAULT_SKEW_FACTOR, fixed_end_nodes: bool = False,
              load_coefficients: tuple[np.ndarray, np.ndarray] | None = None, n_azimuth: int = 72,
              unsteady: tuple[Sequence, float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The mean hub force (3,) N and moment about the apex (3,) N·m (shaft frame) of the blades held
    in a given periodic deflection, `harmonics` (modes, 2H + 1) as PeriodicRotor's: to split a state's
    loads by mode and harmonic."""
    x = np.asarray(harmonics, dtype=float)
    if x.ndim != 2 or x.shape[0] != len(system.names) or x.shape[1] % 2 != 1 or not np.all(np.isfinite(x)):
        raise ModelError(f"hub loads: harmonics must be finite ({len(system.names)}, 2H + 1), got {x.shape}")
    options = BemOptions() if options is None else options
    rot = _Rotor(blade, system, wind, omega, (0.0, 0.0, 0.0), pitch, rho, options, skew_factor, fixed_end_nodes,
                 load_coefficients, int(n_azimuth), (x.shape[1] - 1) // 2, unsteady)
    return rot.hub(x)


# what static_tables holds per grid node: the flexible blades' change to the rigid rotor's in-plane
# force and moment along ê₁, ê₂, as skew_bem's coefficients (C_F over ½ρπR²|V|², C_M over that × R)
STATIC_F1, STATIC_F2, STATIC_M1, STATIC_M2 = range(4)


def static_tables(blade: Blade, system: ModalSystem, tsr_grid, skew_grid, tip_mach, speed_of_sound: float,
                  rho: float, pitch: float = 0.0, options: BemOptions | None = None,
                  skew_factor: float = skew_bem.DEFAULT_SKEW_FACTOR, fixed_end_nodes: bool = False,
                  ua: Sequence | None = None, dt: float = 1e-3, n_azimuth: int = 72,
                  progress: Callable[[int, int], None] | None = None) -> np.ndarray:
    """The modal blades' steady change to the rigid rotor's in-plane hub loads, (4, tip Mach, skew,
    tip-speed ratio): at each node the rotor speed is Ω = M·a/R and the wind |V| = ΩR/λ at skew χ₀, the
    periodic state linearized about the undeflected blades with one harmonic, without the blades'
    weight and at zero yaw rate (what depends on them the kernel's hinge adds), the elements loaded by
    UnsteadyAero through the revolution (`ua` given) or by the polars. Zero at λ = 0 or χ₀ = 0 (no
    rotation, no 1P load). `progress(done, total)` (nodes) is called after each tip-Mach slab."""
    options = BemOptions() if options is None else options
    tsr, chi, mach = (np.asarray(g, dtype=float) for g in (tsr_grid, skew_grid, tip_mach))
    if not (np.all(np.isfinite(tsr)) and np.all(tsr >= 0.0) and np.all(np.isfinite(chi)) and np.all(chi >= 0.0)
            and np.all(chi < 0.5 * math.pi) and np.all(np.isfinite(mach)) and np.all(mach > 0.0)):
        raise ModelError("modal static tables: λ ≥ 0, χ₀ in [0, π/2) and tip Mach numbers > 0 must be finite")
    unsteady = None if ua is None else (ua, float(speed_of_sound), float(dt))
    radius = blade.tip_radius
    size = len(system.names) * 3
    out = np.zeros((4, mach.size, chi.size, tsr.size))
    shape = (len(system.names), 3)
    for m, tip in enumerate(mach):
        omega = float(tip) * float(speed_of_sound) / radius
        nodes = {}
        for j, c in enumerate(chi):
            for i, lam in enumerate(tsr):
                if lam > 0.0 and c > 0.0:
                    speed = omega * radius / lam
                    wind = speed * np.array([math.cos(c), math.sin(c), 0.0])
                    nodes[j, i] = speed, _Rotor(blade, system, wind, omega, (0.0, 0.0, 0.0), pitch, rho, options,
                                                skew_factor, fixed_end_nodes, None, n_azimuth, 1, unsteady)
        # one slab's nodes solved together: the Jacobians' loads, then the linear step's
        step = _step(unsteady is not None)
        prefetch([(rot, x) for _, rot in nodes.values() for x in _jacobian_points(size, step)])
        steps = {ji: np.zeros(size) + _newton_step(rot, size, unsteady is not None, np.zeros(size))[0]
                 for ji, (_, rot) in nodes.items()}
        prefetch([(nodes[ji][1], x) for ji, x in steps.items()])
        for (j, i), (speed, rot) in nodes.items():
            force, moment = rot.hub(steps[j, i].reshape(shape))
            force0, moment0 = rot.hub(np.zeros(shape))
            q = 0.5 * rho * math.pi * radius ** 2 * speed ** 2
            df, dm = (force - force0) / q, (moment - moment0) / (q * radius)
            out[:, m, j, i] = (df @ rot.e1, df @ rot.e2, dm @ rot.e1, dm @ rot.e2)
        if progress is not None:
            progress((m + 1) * chi.size * tsr.size, out[0].size)
    if not np.all(np.isfinite(out)):
        raise ModelError("modal static tables: non-finite loads (check the blade, its modes and polars)")
    return out


def _solve(rot: _Rotor, size: int, unsteady: bool, linear: bool, tolerance: float = 1e-7):
    """(harmonics (size,), residual there): Newton's method with the Jacobian at the undeflected
    blades (`_jacobian`), to `tolerance` m; linear: its first step."""
    x, jac = np.zeros(size), None
    for _ in range(1 if linear else 50):
        dx, jac = _newton_step(rot, size, unsteady, x, jac)
        x = x + dx
        res = rot.residual(x)
        if linear or np.abs(dx).max() < tolerance:
            return x, res
    raise ModelError(f"periodic rotor: the harmonic balance did not converge to {tolerance:g} m "
                     f"(last step {np.abs(dx).max():.2g} m)")


def _newton_step(rot: _Rotor, size: int, unsteady: bool, x: np.ndarray, jac: np.ndarray | None = None):
    """(Newton's step from x, the Jacobian it used: `jac`, else `_jacobian`)."""
    res = rot.residual(x)
    jac = _jacobian(rot, size, unsteady) if jac is None else jac
    return np.linalg.solve(jac, -res), jac


def _step(unsteady: bool) -> float:
    """The Jacobian's tip deflection (m): 0.1 mm; 1 mm with UnsteadyAero, whose discrete switches a
    smaller step would pick up."""
    return 1e-3 if unsteady else 1e-4


def _jacobian_points(size: int, step: float) -> list[np.ndarray]:
    """The harmonics at which `_jacobian` takes the residual: the undeflected blades, ±step on each."""
    points = [np.zeros(size)]
    for j in range(size):
        dx = np.zeros(size)
        dx[j] = step
        points += [dx, -dx]
    return points


def _jacobian(rot: _Rotor, size: int, unsteady: bool) -> np.ndarray:
    """The modal residual's Jacobian at the undeflected blades, by central differences (`_step`),
    its loads solved together (`prefetch`)."""
    step = _step(unsteady)
    points = _jacobian_points(size, step)
    prefetch([(rot, x) for x in points])
    jac = np.empty((size, size))
    for j in range(size):
        jac[:, j] = (rot.residual(points[2 * j + 1]) - rot.residual(points[2 * j + 2])) / (2.0 * step)
    return jac
