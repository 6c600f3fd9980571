"""The tracking observer: an extended Kalman filter that keeps the twin on the measured turbine.

State z = (yaw θ, furl ψ, θ̇, ψ̇[, rotor speed Ω for rotor_model 'free_speed'], V), V the
rotor-effective wind speed, a random walk (the augmented Kalman filter of Branlard et al. 2020,
Wind Energ. Sci. 5, 1155): the twin is driven by V along the measured wind's direction, so V is
whatever speed makes the twin's yaw, furl (and rotor speed) follow the measured ones: a soft
sensor of the wind the rotor and the vane feel, which a point anemometer does not measure.

The dynamics are the twin's own: the prediction is one `Twin.advance` over the measurement
interval, in a batch whose other rows start from the estimate perturbed along each state (their
differences are the Jacobian F, by finite differences), so no physics is written here. The rotor
speed the twin gives at a state (its azimuth rate, `Twin.derivatives`) is the prediction of a
measured rotor speed, with its Jacobian by finite differences too.

Measurements: yaw, furl, rotor speed (each when finite) and the anemometer's speed, an
observation of V with a large variance (a point measurement upwind of a 2 m rotor).

Tuning (`ObserverTuning`, every value in SI):
- sensor noise `sigma_yaw`, `sigma_furl` (rad), `sigma_rotor` (fraction of the rotor speed): the
  encoders' resolution and noise;
- `sigma_anemometer` (m/s): how far a point anemometer's speed strays from the rotor-effective
  speed (turbulence the rotor averages out, the mast's distance): 1 m/s, so yaw, furl and rotor
  speed dominate V where they are informative and the anemometer holds V where they are not
  (a tail resting on its stop says little about the wind);
- process noise: `q_yaw_acc`, `q_furl_acc` ((rad/s²)²·s), the spectral density of the unmodelled
  angular accelerations (the wind's variation over the rotor and the vane), and `q_wind`
  ((m/s)²/s), the random walk of V: about (TI·V)² / T_L with a Kaimal integral time T_L of a few
  seconds, so V can follow the gusts that furl the tail.

Besides the filter's own rows, the batch carries `hypotheses` (named parameter overrides, or the
furl held: `LOCKED`): copies of the twin that run open loop from the estimate, re-synchronised to
it every `horizon_s`; their prediction errors are what furl_twin.analysis.health compares to
name a probable cause.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Mapping

import numpy as np

from furl_twin import schema
from furl_twin.analysis.cases import AnalysisError
from furl_twin.model.frames import wrap_angle
from furl_twin.sim.twin import Twin, TurbineSpec

LOCKED = "__locked_furl__"  # a hypothesis override: the furl held where it was at the last re-synchronisation


@dataclass(frozen=True)
class ObserverTuning:
    """The filter's noise levels (SI; see the module docstring)."""

    sigma_yaw: float = math.radians(0.5)
    sigma_furl: float = math.radians(0.5)
    sigma_rotor: float = 0.02
    sigma_anemometer: float = 1.0
    q_yaw_acc: float = 0.5
    q_furl_acc: float = 2.0
    q_wind: float = 0.5
    horizon_s: float = 2.0

    @classmethod
    def from_mapping(cls, m: Mapping[str, Any] | None) -> "ObserverTuning":
        """Tuning from a mapping of the field names (unknown names and non-positive values refused)."""
        m = dict(m or {})
        names = {f.name for f in fields(cls)}
        bad = sorted(set(m) - names)
        if bad:
            raise AnalysisError(f"observer tuning: unknown field {bad[0]} (known: {', '.join(sorted(names))})")
        for k, v in m.items():
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise AnalysisError(f"observer tuning: {k} = {v!r} must be a positive number")
        return cls(**{k: float(v) for k, v in m.items()})

    def as_dict(self) -> dict[str, float]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass
class Step:
    """One measurement's result. Arrays over yaw, furl, rotor speed: `innovation` (measured − the
    twin's prediction; NaN where not measured), `sigma` (its predicted standard deviation); `state`
    the estimate (NX, the twin's state), `wind_speed` V (m/s) and its standard deviation;
    `hyp_error` (h, 2): each hypothesis's yaw and furl prediction error (measured − hypothesis)."""

    innovation: np.ndarray
    sigma: np.ndarray
    state: np.ndarray
    wind_speed: float
    wind_sigma: float
    hyp_error: np.ndarray


class TrackingObserver:
    """The extended Kalman filter over the twin of `spec` (see the module docstring)."""

    def __init__(self, spec: TurbineSpec, tuning: ObserverTuning | None = None,
                 hypotheses: Mapping[str, Mapping[str, Any]] | None = None):
        self.tuning = tuning or ObserverTuning()
        self.free_rotor = "rotor_speed" in schema.dofs(spec.values)
        self.cols = [0, 1, 2, 3] + ([4] if self.free_rotor else [])  # twin state columns in z
        self.nz = len(self.cols) + 1
        self.hyp_names = list(hypotheses or {})
        overrides: list[dict] = [{}] * (1 + self.nz)
        self._locked = []
        for name in self.hyp_names:
            o = dict(hypotheses[name])
            self._locked.append(bool(o.pop(LOCKED, False)))
            overrides.append(o)
        self.twin = Twin(spec, n=len(overrides), overrides=overrides)
        self.twin.warm_up()
        self.h0 = 1 + self.nz  # first hypothesis row
        self.eps = np.array([1e-5, 1e-5, 1e-4, 1e-4] + ([1e-3] if self.free_rotor else []) + [1e-3])
        self.z = np.zeros(self.nz)
        self.P = np.eye(self.nz)
        self.x = np.zeros(self.twin.x.shape[1])  # the estimate as a full twin state
        self.direction = np.array([1.0, 0.0])
        self._hx = np.zeros((len(self.hyp_names), self.twin.x.shape[1]))
        self._held_furl = np.zeros(len(self.hyp_names))
        self._age = 0.0
        self.started = False

    # ------------------------------------------------------------------ set-up
    def start(self, y: np.ndarray, wind3: np.ndarray) -> None:
        """Initialise from the first measurement: y = (yaw, furl, rotor speed, anemometer speed)."""
        tu = self.tuning
        self._set_direction(wind3)
        v = float(np.hypot(wind3[0], wind3[1]))
        self.x[:] = 0.0
        self.x[0] = y[0] if np.isfinite(y[0]) else 0.0
        self.x[1] = y[1] if np.isfinite(y[1]) else 0.0
        if self.free_rotor and np.isfinite(y[2]):
            self.x[4] = y[2]
        self.z = np.concatenate([self.x[self.cols], [v]])
        sig = [tu.sigma_yaw, tu.sigma_furl, 0.2, 0.2] + ([max(1.0, 0.1 * abs(self.x[4]))] if self.free_rotor else [])
        self.P = np.diag(np.square(sig + [tu.sigma_anemometer]))
        self._resync()
        self.started = True

    def _set_direction(self, wind3: np.ndarray) -> None:
        s = math.hypot(wind3[0], wind3[1])
        if s > 0.2:
            self.direction = np.array([wind3[0] / s, wind3[1] / s])

    def _resync(self) -> None:
        self._hx[:] = self.x
        self._held_furl[:] = self.x[1]
        self._age = 0.0

    def _winds(self, speeds: np.ndarray, vz: float) -> np.ndarray:
        w = np.empty((speeds.size, 3))
        w[:, 0] = speeds * self.direction[0]
        w[:, 1] = speeds * self.direction[1]
        w[:, 2] = vz
        return w

    # ------------------------------------------------------------------ one measurement
    def step(self, dt: float, wind3: np.ndarray, y: np.ndarray) -> Step:
        """Predict over `dt` s with the wind `wind3` (ENU m/s) held from the last measurement, then
        correct with y = (yaw, furl, rotor speed, anemometer speed), NaN for what is not measured."""
        tw = self.twin
        n, nz, h0 = tw.n, self.nz, self.h0
        v = max(float(self.z[-1]), 0.0)
        speeds = np.full(n, v)
        speeds[nz] += self.eps[-1]
        x0 = np.repeat(self.x[None, :], n, axis=0)
        for i, c in enumerate(self.cols):
            x0[1 + i, c] += self.eps[i]
        x0[h0:] = self._hx
        tw.x[:] = x0
        tw.advance(self._winds(speeds, float(wind3[2]))[None], dt, parallel=False)
        xs = tw.x
        zp = np.concatenate([xs[0, self.cols], [v]])
        F = np.empty((nz, nz))
        F[:-1, :] = ((xs[1:1 + nz, self.cols] - xs[0, self.cols]) / self.eps[:, None]).T
        F[-1, :] = 0.0
        F[-1, -1] = 1.0
        tu = self.tuning
        q = np.zeros(nz)
        q[2], q[3], q[-1] = tu.q_yaw_acc * dt, tu.q_furl_acc * dt, tu.q_wind * dt
        P = F @ self.P @ F.T + np.diag(q)
        # the hypotheses: open loop since their last re-synchronisation (a locked tail holds its furl)
        self._hx[:] = xs[h0:]
        for k, locked in enumerate(self._locked):
            if locked:
                self._hx[k, 1], self._hx[k, 3] = self._held_furl[k], 0.0
        self._age += dt
        # the measurement prediction: yaw, furl, the rotor speed the twin gives there, V
        xp = xs[0].copy()
        xr = np.repeat(xp[None, :], n, axis=0)
        for i, c in enumerate(self.cols):
            xr[1 + i, c] += self.eps[i]
        self._set_direction(wind3)
        wr = self._winds(np.where(np.arange(n) == nz, v + self.eps[-1], v), float(wind3[2]))
        om = tw.derivatives(xr, wr)[0][:, 5]
        hp = np.array([zp[0], zp[1], om[0], v])
        H = np.zeros((4, nz))
        H[0, 0] = H[1, 1] = H[3, -1] = 1.0
        H[2, :] = (om[1:1 + nz] - om[0]) / self.eps
        r = np.array([tu.sigma_yaw, tu.sigma_furl, tu.sigma_rotor * max(abs(om[0]), 1.0), tu.sigma_anemometer]) ** 2
        nu = np.asarray(y, dtype=float) - hp
        nu[0] = wrap_angle(nu[0])
        S_full = H @ P @ H.T + np.diag(r)
        sigma = np.sqrt(np.diag(S_full))
        m = np.isfinite(nu)
        if m.any():
            Hm, num = H[m], nu[m]
            S = S_full[np.ix_(m, m)]
            K = np.linalg.solve(S, Hm @ P).T
            zp = zp + K @ num
            IKH = np.eye(nz) - K @ Hm
            P = IKH @ P @ IKH.T + K @ np.diag(r[m]) @ K.T
        zp[-1] = max(zp[-1], 0.0)
        self.z, self.P = zp, 0.5 * (P + P.T)
        self.x = xp
        self.x[self.cols] = zp[:-1]
        hyp_err = np.column_stack([wrap_angle(y[0] - self._hx[:, 0]), y[1] - self._hx[:, 1]]) if self.hyp_names \
            else np.zeros((0, 2))
        if self._age >= tu.horizon_s - 1e-9:
            self._resync()
        return Step(innovation=nu[:3], sigma=sigma[:3], state=self.x.copy(), wind_speed=float(zp[-1]),
                    wind_sigma=float(math.sqrt(max(self.P[-1, -1], 0.0))), hyp_error=hyp_err)

    def loads(self) -> dict[str, float]:
        """The twin's loads at the estimate in the estimated wind (Twin.loads): thrust (N), the tail
        hinge moment (furl_moment, N·m), the rotor's and the vane's yaw moments (N·m) and more."""
        tw = self.twin
        xr = np.repeat(self.x[None, :], tw.n, axis=0)
        w = self._winds(np.full(tw.n, max(float(self.z[-1]), 0.0)), 0.0)
        return {k: float(v[0]) for k, v in tw.loads(xr, w).items()}
