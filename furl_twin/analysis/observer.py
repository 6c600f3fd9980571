"""The tracking observer: an extended Kalman filter that keeps the twin on the measured turbine.

State z = (yaw θ, furl ψ, θ̇, ψ̇[, rotor speed Ω for rotor_model 'free_speed'], V, s): V the
rotor-effective wind speed and s the horizontal shear across the disk (∂V/∂l, 1/s, l the
horizontal axis to the left looking downwind), random walks (the augmented Kalman filter of
Branlard et al. 2020, Wind Energ. Sci. 5, 1155; the shear as Hoghooghi 2026's observers take it).
The twin is driven by V along the measured wind's direction, with s as a linear field (the 12
channels of Twin.advance: the rotor takes the gradient across its disk, a yaw moment), so V and s
are whatever wind makes the twin's yaw, furl (and rotor speed) follow the measured ones: soft
sensors of the wind the rotor and the vane feel, which a point anemometer does not measure.
s is bounded (SHEAR_MAX) and slow (`q_shear`): it is what a steady yaw offset of a healthy turbine
tells, so a fault that shifts the yaw (a fin lost) pulls it to its bound.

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
  seconds, so V can follow the gusts that furl the tail;
- `sigma_shear` (1/s), the shear's prior, and `q_shear` ((1/s)²/s), its random walk: 0.1 1/s in
  about 10 s (a site's shear changes with the weather and the wind's meandering, not the gusts).
- `seized_furl_coulomb` (N·m): the seized-tail signature's hinge dry friction (health.HYPOTHESES;
  default 20 × the turbine's, at least 20 N·m): a tail whose hinge moments are kN·m (the SWRT's)
  needs one that holds it on its stop.

Besides the filter's own rows, the batch carries `hypotheses` (named parameter overrides, the
furl held: `LOCKED`, or sensors reading an offset: `OFFSET`): copies of the twin that run open
loop from the estimate (in its wind and shear), re-synchronised to it every `horizon_s`; their
prediction errors are what furl_twin.analysis.health compares to name a probable cause. Two more
rows, the spread pair, run as the healthy hypothesis in the estimated wind ± `spread_mps`:
half their difference is how far the prediction depends on what a point-measured wind cannot
tell (near the furling threshold, in a gust that swings the yaw, far; on a resting tail, little):
health widens its learned error variance by its square. The
offset twin starts from the estimate less its yaw and furl offsets and predicts the readings
plus them; at each re-synchronisation the offsets move by OFFSET_GAIN of its mean error over the
horizon (a 10 s time constant at the 2 s horizon), so they converge on a sensor's offset.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Mapping

import numpy as np

from furl_twin import schema
from furl_twin.analysis.cases import AnalysisError
from furl_twin.sim.twin import Twin, TurbineSpec

LOCKED = "__locked_furl__"  # a hypothesis override: the furl held where it was at the last re-synchronisation
OFFSET = "__sensor_offset__"  # a hypothesis override: yaw and furl read `offset` more than the turbine's
OFFSET_GAIN = 0.5  # each re-synchronisation moves the offsets by this fraction of the offset twin's mean error
SHEAR_MAX = 0.5  # 1/s: the bound of the horizontal shear estimate (a 2.2 m disk: 1.1 m/s across it)
TWO_PI = 2.0 * math.pi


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
    spread_mps: float = 0.5
    sigma_shear: float = 0.2
    q_shear: float = 1e-3
    horizon_s: float = 2.0
    seized_furl_coulomb: float | None = None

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
    the estimate (NX, the twin's state), `wind_speed` V (m/s) and `shear` (1/s) with their standard
    deviations; `hyp_error` (h, 2): each hypothesis's yaw and furl prediction error (measured −
    hypothesis); `spread` (2,): half the yaw and furl difference of the spread pair (rad), what
    the wind's uncertainty alone makes of the open-loop prediction now."""

    innovation: np.ndarray
    sigma: np.ndarray
    state: np.ndarray
    wind_speed: float
    wind_sigma: float
    hyp_error: np.ndarray
    spread: np.ndarray
    shear: float = 0.0
    shear_sigma: float = 0.0


class TrackingObserver:
    """The extended Kalman filter over the twin of `spec` (see the module docstring)."""

    def __init__(self, spec: TurbineSpec, tuning: ObserverTuning | None = None,
                 hypotheses: Mapping[str, Mapping[str, Any]] | None = None):
        self.tuning = tuning or ObserverTuning()
        self.free_rotor = "rotor_speed" in schema.dofs(spec.values)
        self.cols = np.array([0, 1, 2, 3] + ([4] if self.free_rotor else []))  # twin state columns in z
        self.nz = self.cols.size + 2  # the twin's states, V, the horizontal shear
        self.iv, self.ish = self.nz - 2, self.nz - 1
        self.hyp_names = list(hypotheses or {})
        overrides: list[dict] = [{}] * (1 + self.nz)
        locked, offset = [], []
        for name in self.hyp_names:
            o = dict(hypotheses[name])
            locked.append(bool(o.pop(LOCKED, False)))
            offset.append(bool(o.pop(OFFSET, False)))
            overrides.append(o)
        overrides += [{}, {}]  # the spread pair: the healthy twin in the estimated wind ± spread_mps
        self._locked = np.flatnonzero(locked)
        self._offset = np.flatnonzero(offset)
        self.twin = Twin(spec, n=len(overrides), overrides=overrides)
        self.twin.warm_up()
        self.h0 = 1 + self.nz  # first hypothesis row
        self.eps = np.array([1e-5, 1e-5, 1e-4, 1e-4] + ([1e-3] if self.free_rotor else []) + [1e-3, 1e-4])
        self._fd = np.arange(1, 1 + self.nz)  # the finite-difference rows
        self.z = np.zeros(self.nz)
        self.P = np.eye(self.nz)
        self.x = np.zeros(self.twin.x.shape[1])  # the estimate as a full twin state
        self.direction = np.array([1.0, 0.0])
        nh = len(self.hyp_names)
        self._hx = np.zeros((nh + 2, self.twin.x.shape[1]))  # the hypotheses, then the spread pair
        self._held_furl = np.zeros(nh + 2)
        self.offset = np.zeros(2)  # the sensor-offset hypothesis's yaw and furl offsets (rad)
        self._off_sum = np.zeros(2)
        self._off_n = np.zeros(2)
        self._age = 0.0
        self.started = False
        # fixed parts of the filter
        q = np.zeros(self.nz)
        q[2], q[3], q[self.iv], q[self.ish] = self.tuning.q_yaw_acc, self.tuning.q_furl_acc, self.tuning.q_wind, \
            self.tuning.q_shear
        self._q = q
        self._H = np.zeros((4, self.nz))
        self._H[0, 0] = self._H[1, 1] = self._H[3, self.iv] = 1.0
        self._I = np.eye(self.nz)
        self._speeds = np.zeros(self.twin.n)
        self._shears = np.zeros(self.twin.n)
        self._x0 = np.zeros_like(self.twin.x)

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
        self.z = np.concatenate([self.x[self.cols], [v, 0.0]])
        sig = [tu.sigma_yaw, tu.sigma_furl, 0.2, 0.2] + ([max(1.0, 0.1 * abs(self.x[4]))] if self.free_rotor else [])
        self.P = np.diag(np.square(sig + [tu.sigma_anemometer, tu.sigma_shear]))
        self._resync()
        self.started = True

    def _set_direction(self, wind3: np.ndarray) -> None:
        s = math.hypot(wind3[0], wind3[1])
        if s > 0.2:
            self.direction = np.array([wind3[0] / s, wind3[1] / s])

    def _resync(self) -> None:
        """The hypotheses start again from the estimate; the offset hypothesis from the estimate less
        its offsets, which first move by OFFSET_GAIN of its mean error over the horizon just run."""
        if self._offset.size:
            m = self._off_n > 0
            self.offset[m] += OFFSET_GAIN * self._off_sum[m] / self._off_n[m]
            self._off_sum[:] = 0.0
            self._off_n[:] = 0.0
        self._hx[:] = self.x
        self._hx[self._offset, :2] -= self.offset
        self._held_furl[:] = self.x[1]
        self._age = 0.0

    def winds(self, speeds: np.ndarray, shears: np.ndarray, vz: float) -> np.ndarray:
        """The twin's wind per row: `speeds` (m/s) along the measured direction, `vz` up, and the
        horizontal shear `shears` (1/s: ∂V/∂l, l the horizontal axis to the left looking downwind)
        as a linear field (Twin.advance's 12 channels; 3 when no row has a shear)."""
        dx, dy = self.direction
        if not shears.any():
            w = np.empty((speeds.size, 3))
        else:
            w = np.zeros((speeds.size, 12))
            # ∂u_i/∂x_j = d_i s l_j, d the wind's heading, l = (−d_y, d_x): columns 3 + 3j + i
            w[:, 3] = -dx * dy * shears
            w[:, 4] = -dy * dy * shears
            w[:, 6] = dx * dx * shears
            w[:, 7] = dx * dy * shears
        w[:, 0] = speeds * dx
        w[:, 1] = speeds * dy
        w[:, 2] = vz
        return w

    # ------------------------------------------------------------------ one measurement
    def step(self, dt: float, wind3: np.ndarray, y: np.ndarray) -> Step:
        """Predict over `dt` s with the wind `wind3` (ENU m/s) held from the last measurement, then
        correct with y = (yaw, furl, rotor speed, anemometer speed), NaN for what is not measured."""
        tw, tu = self.twin, self.tuning
        nz, h0, cols, iv, ish = self.nz, self.h0, self.cols, self.iv, self.ish
        v, sh = max(float(self.z[iv]), 0.0), float(self.z[ish])
        speeds, shears = self._speeds, self._shears
        speeds[:] = v
        speeds[1 + iv] += self.eps[iv]
        speeds[-2] += tu.spread_mps
        speeds[-1] = max(v - tu.spread_mps, 0.0)
        shears[:h0] = sh
        shears[1 + ish] += self.eps[ish]
        shears[h0:] = sh
        x0 = self._x0
        x0[:h0] = self.x
        x0[1 + np.arange(cols.size), cols] += self.eps[:cols.size]
        x0[h0:] = self._hx
        tw.x[:] = x0
        vz = float(wind3[2])
        tw.advance(self.winds(speeds, shears, vz)[None], dt, parallel=False)
        xs = tw.x
        zp = np.empty(nz)
        zp[:-2], zp[iv], zp[ish] = xs[0, cols], v, sh
        F = self._I.copy()
        F[:-2, :] = ((xs[self._fd][:, cols] - xs[0, cols]) / self.eps[:, None]).T
        P = F @ self.P @ F.T
        P[np.diag_indices(nz)] += self._q * dt
        # the hypotheses: open loop since their last re-synchronisation (a locked tail holds its furl)
        hx = self._hx
        hx[:] = xs[h0:]
        if self._locked.size:
            hx[self._locked, 1], hx[self._locked, 3] = self._held_furl[self._locked], 0.0
        self._age += dt
        # the measurement prediction: yaw, furl, the rotor speed the twin gives there, V
        xp = xs[0].copy()
        xr = x0  # reused: the predicted state, perturbed along each state in the finite-difference rows
        xr[:] = xp
        xr[1 + np.arange(cols.size), cols] += self.eps[:cols.size]
        self._set_direction(wind3)
        om = tw.derivatives(xr, self.winds(speeds, shears, vz))[0][:, 5]
        hp = np.array([zp[0], zp[1], om[0], v])
        H = self._H.copy()
        H[2, :] = (om[1:1 + nz] - om[0]) / self.eps
        H[2, ish] = 0.0  # the shear is the yaw's to tell: the rotor speed sees it only through the hub's offset, as a calibration error
        r = np.array([tu.sigma_yaw, tu.sigma_furl, tu.sigma_rotor * max(abs(om[0]), 1.0), tu.sigma_anemometer]) ** 2
        nu = np.asarray(y, dtype=float) - hp
        nu[0] = (nu[0] + math.pi) % TWO_PI - math.pi
        PHt = P @ H.T
        S_full = H @ PHt
        S_full[np.diag_indices(4)] += r
        sigma = np.sqrt(np.diag(S_full))
        m = np.isfinite(nu)
        if m.any():
            if m.all():
                Hm, num, S, PHm, rm = H, nu, S_full, PHt, r
            else:
                Hm, num, S, PHm, rm = H[m], nu[m], S_full[np.ix_(m, m)], PHt[:, m], r[m]
            K = np.linalg.solve(S, PHm.T).T
            zp += K @ num
            IKH = self._I - K @ Hm
            P = IKH @ P @ IKH.T + (K * rm) @ K.T
        zp[iv] = max(zp[iv], 0.0)
        zp[ish] = min(max(zp[ish], -SHEAR_MAX), SHEAR_MAX)
        self.z, self.P = zp, 0.5 * (P + P.T)
        self.x = xp
        self.x[cols] = zp[:-2]
        nh = len(self.hyp_names)
        hyp_err = np.empty((nh, 2))
        hyp_err[:, 0] = (y[0] - hx[:nh, 0] + math.pi) % TWO_PI - math.pi
        hyp_err[:, 1] = y[1] - hx[:nh, 1]
        spread = np.abs(hx[-2, :2] - hx[-1, :2]) / 2.0
        if self._offset.size:
            hyp_err[self._offset] -= self.offset
            e = hyp_err[self._offset[0]]
            f = np.isfinite(e)
            self._off_sum[f] += e[f]
            self._off_n[f] += 1
        if self._age >= tu.horizon_s - 1e-9:
            self._resync()
        return Step(innovation=nu[:3], sigma=sigma[:3], state=self.x.copy(), wind_speed=float(zp[iv]),
                    wind_sigma=float(math.sqrt(max(self.P[iv, iv], 0.0))), hyp_error=hyp_err, spread=spread,
                    shear=float(zp[ish]), shear_sigma=float(math.sqrt(max(self.P[ish, ish], 0.0))))

    def loads(self) -> dict[str, float]:
        """The twin's loads at the estimate in the estimated wind (Twin.loads): thrust (N), the tail
        hinge moment (furl_moment, N·m), the rotor's and the vane's yaw moments (N·m) and more."""
        tw = self.twin
        xr = np.repeat(self.x[None, :], tw.n, axis=0)
        w = self.winds(np.full(tw.n, max(float(self.z[self.iv]), 0.0)), np.full(tw.n, float(self.z[self.ish])), 0.0)
        return {k: float(v[0]) for k, v in tw.loads(xr, w).items()}
