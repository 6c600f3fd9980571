"""The steady equations of a batch of turbines, their Jacobians and stability, on `Twin.derivatives`.

Steady state = zero rates and zero accelerations. With the wind along +x the yaw θ is the yaw
error, and the unknowns are u = (θ, ψ) (and the rotor speed Ω for the free-speed rotor); the
residual is (θ̈, ψ̈[, Ω̇]) from the physics core, so this module holds no physics of its own.

Dry friction is set-valued at rest: a stuck joint holds any moment inside its static band, so a
whole range of states is steady. The quasi-static path of a slowly changing wind follows the edge
of that range where the joint slides: there the friction moment is ∓ the sliding moment,
opposing the motion. `Steady(..., slide=s)` evaluates the physics core with the joints sliding
in directions s (rates s·ε, ε = 4e-6 rad/s, with the stick band shrunk to 1e-6 rad/s, so the
kernel applies the sliding moment and the rate-dependent terms are ~1e-6 of it); with
`slide=None` dry friction is switched off (the frictionless equilibria).

Stability: eigenvalues of the Jacobian of the first-order system (θ, ψ, θ̇, ψ̇[, Ω]) at the
equilibrium, by one-sided finite differences (rates perturbed in the sliding direction, so
friction stays the constant sliding moment that it is along the branch).
"""
from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from furl_twin import schema
from furl_twin.sim.twin import OUT_NAMES, Twin, TurbineSpec

EPS_RATE = 4e-6  # rad/s: the sliding rate of a joint with dry friction
STICK_BAND = 1e-6  # rad/s: stick band while evaluating steady equations
H_POS = 1e-7  # rad: finite-difference step of angles
H_RATE = 1e-5  # rad/s: finite-difference step of rates
H_WIND = 1e-6  # m/s per (m/s): relative finite-difference step of the wind speed
OMEGA_SCALE = 10.0  # rad/s: the rotor speed unknown is Ω / OMEGA_SCALE


class Steady:
    """Steady equations of n cases (one spec, per-case overrides) in a wind blowing towards +x."""

    def __init__(self, spec: TurbineSpec, overrides: Sequence[dict[str, Any]], slide: np.ndarray | None = None,
                 dt: float | None = None):
        n = len(overrides)
        extra: dict[str, Any] = {} if dt is None else {"dt": dt}
        if slide is None:
            ov = [{**o, **extra, "yaw_coulomb": 0.0, "furl_coulomb": 0.0} for o in overrides]
            self.rates = np.zeros((n, 2))
        else:
            s = np.asarray(slide, dtype=float).reshape(n, 2)
            ov = [{**o, **extra, "stick_rate": STICK_BAND} for o in overrides]
            self.rates = np.where(s >= 0.0, 1.0, -1.0) * EPS_RATE
        self.twin = Twin(spec, n, ov)
        self.n = n
        self.values = self.twin.values
        self.free_speed = "rotor_speed" in schema.dofs(spec.values)
        self.m = 3 if self.free_speed else 2
        self._tsr_r = np.array([v["tsr"] / v["R"] for v in self.values])
        self._nx = self.twin.x.shape[1]

    # ------------------------------------------------------------------ evaluation
    def state(self, u: np.ndarray, wind: np.ndarray) -> np.ndarray:
        """Full twin states (n, NX) of unknowns u (n, m) at wind speeds (n,)."""
        x = np.zeros((self.n, self._nx))
        x[:, 0] = u[:, 0]
        x[:, 1] = u[:, 1]
        x[:, 2:4] = self.rates
        x[:, 4] = u[:, 2] * OMEGA_SCALE if self.free_speed else self._tsr_r * np.maximum(wind, 0.0)
        return x

    def evaluate(self, x: np.ndarray, wind: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        w = np.zeros((self.n, 2))
        w[:, 0] = wind
        return self.twin.derivatives(x, w)

    def residual(self, u: np.ndarray, wind: np.ndarray) -> np.ndarray:
        dx, _ = self.evaluate(self.state(u, wind), wind)
        return self._res(dx)

    def _res(self, dx: np.ndarray) -> np.ndarray:
        return dx[:, [2, 3, 4]] if self.free_speed else dx[:, [2, 3]]

    def jacobian(self, u: np.ndarray, wind: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Residual r (n, m), ∂r/∂u (n, m, m) and ∂r/∂V (n, m) by forward differences."""
        r = self.residual(u, wind)
        ju = np.empty((self.n, self.m, self.m))
        for k in range(self.m):
            du = np.zeros_like(u)
            h = H_POS if k < 2 else H_POS * 10.0
            du[:, k] = h
            ju[:, :, k] = (self.residual(u + du, wind) - r) / h
        hv = H_WIND * np.maximum(np.abs(wind), 1.0)
        jv = (self.residual(u, wind + hv) - r) / hv[:, None]
        return r, ju, jv

    def loads(self, u: np.ndarray, wind: np.ndarray) -> dict[str, np.ndarray]:
        """Output columns (power, thrust, ...) at the steady states u."""
        x = self.state(u, wind)
        _, aux = self.evaluate(x, wind)
        return {name: aux[:, i - self._nx] for i, name in enumerate(OUT_NAMES) if i >= self._nx}

    # ------------------------------------------------------------------ solving
    def solve(self, u0: np.ndarray, wind: np.ndarray, iters: int = 30, tol: float = 1e-10,
              max_step: float = 0.2) -> tuple[np.ndarray, np.ndarray]:
        """Newton at fixed wind speeds from u0; returns (u, converged mask)."""
        u = np.array(u0, dtype=float, copy=True)
        wind = np.asarray(wind, dtype=float)
        conv = np.zeros(self.n, dtype=bool)
        for _ in range(iters):
            r, ju, _ = self.jacobian(u, wind)
            du = np.zeros_like(u)
            for j in np.nonzero(~conv)[0]:
                try:
                    du[j] = -np.linalg.solve(ju[j], r[j])
                except np.linalg.LinAlgError:
                    du[j] = -_lstsq(ju[j], r[j])
            big = np.abs(du).max(axis=1)
            du *= np.minimum(1.0, max_step / np.maximum(big, 1e-300))[:, None]
            # backtracking on the residual norm: Newton from afar must not run off to another branch
            r0 = np.linalg.norm(r, axis=1)
            alpha = np.ones(self.n)
            for _ls in range(12):
                trial = u + alpha[:, None] * du
                rt = np.linalg.norm(self.residual(trial, wind), axis=1)
                worse = ~conv & ~(rt <= r0 * (1.0 - 1e-4 * alpha)) & (big > tol)
                if not worse.any():
                    break
                alpha[worse] *= 0.5
            u = np.where(conv[:, None], u, u + alpha[:, None] * du)
            conv |= (big * alpha < tol) | (big < tol)
            if conv.all():
                break
        ok = conv & np.all(np.isfinite(u), axis=1)
        return u, ok

    def system_matrix(self, u: np.ndarray, wind: np.ndarray) -> np.ndarray:
        """Jacobian (n, k, k) of the first-order system z = (θ, ψ, θ̇, ψ̇[, Ω]) at states u."""
        x0 = self.state(u, wind)
        dx0, _ = self.evaluate(x0, wind)
        cols = [0, 1, 2, 3] + ([4] if self.free_speed else [])
        k = len(cols)
        a = np.zeros((self.n, k, k))
        outs = [0, 1, 2, 3] + ([4] if self.free_speed else [])
        for c, col in enumerate(cols):
            x = x0.copy()
            if col in (2, 3):
                h = np.where(self.rates[:, col - 2] < 0.0, -H_RATE, H_RATE)
            elif col == 4:
                h = np.full(self.n, H_POS * 100.0)
            else:
                h = np.full(self.n, H_POS)
            x[:, col] += h
            dx, _ = self.evaluate(x, wind)
            a[:, :, c] = (dx[:, outs] - dx0[:, outs]) / h[:, None]
        # the kinematic rows are exact
        a[:, 0, :] = 0.0
        a[:, 1, :] = 0.0
        a[:, 0, 2] = 1.0
        a[:, 1, 3] = 1.0
        return a

    def eigenvalues(self, u: np.ndarray, wind: np.ndarray) -> np.ndarray:
        return np.linalg.eigvals(self.system_matrix(u, wind))

    def stable(self, u: np.ndarray, wind: np.ndarray, tol: float = 1e-6) -> np.ndarray:
        return self.eigenvalues(u, wind).real.max(axis=1) < tol


def _lstsq(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.linalg.lstsq(a, b, rcond=None)[0]


def rest_furl(spec: TurbineSpec, overrides: Sequence[dict[str, Any]]) -> np.ndarray:
    """Furl angle (rad) of the zero-wind, frictionless equilibrium of each case (gravity and stops)."""
    st = Steady(spec, overrides)
    lo = np.array([math.radians(v["furl_lower_deg"]) for v in st.values]) - 0.2
    hi = np.array([math.radians(v["furl_upper_deg"]) for v in st.values]) + 0.2
    wind = np.zeros(st.n)

    def furl_acc(psi: np.ndarray) -> np.ndarray:
        u = np.zeros((st.n, st.m))
        u[:, 1] = psi
        return st.residual(u, wind)[:, 1]

    # without wind the yaw is neutral: solve the furl equation alone, by bisection on the sign of ψ̈
    # from the gravity side (ψ̈ > 0 below the rest, < 0 above it)
    f_lo = furl_acc(lo)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        f_mid = furl_acc(mid)
        up = (f_mid > 0.0) == (f_lo > 0.0)
        lo = np.where(up, mid, lo)
        f_lo = np.where(up, f_mid, f_lo)
        hi = np.where(up, hi, mid)
    return 0.5 * (lo + hi)


def rotor_yaw_sign(spec: TurbineSpec, overrides: Sequence[dict[str, Any]], wind: float = 10.0) -> np.ndarray:
    """Direction (±1) in which the rotor force turns an aligned rotor: the way the yaw error grows as it furls."""
    st = Steady(spec, overrides)
    u = np.zeros((st.n, st.m))
    u[:, 1] = [math.radians(v["furl0_deg"]) for v in st.values]
    if st.free_speed:
        u[:, 2] = st._tsr_r * wind / OMEGA_SCALE
    q = st.loads(u, np.full(st.n, wind))["yaw_moment_rotor"]
    return np.where(q < 0.0, -1.0, 1.0)
