"""Constrained turbulence: full fields that pass through a measured point series (the hub point).

A met mast or a nacelle sonic gives the wind at one point; the rotor feels the field over its disk.
`ConstrainedGenerator` draws fields of IEC 61400-1 ed. 3 Kaimal turbulence with IEC coherence (as
`FullField`, TurbSim's IECKAI) conditioned on the measured series at the hub node, the conditional
Gaussian at each frequency (what pyconturb and TurbSim's TIMESR input do):

    X_p(f) = Coh(r_ph, f) X_h(f) + L(f) ξ_p(f),   L Lᵀ = Coh_rr − c_r c_rᵀ  (the Schur complement),

X_h the measured hub coefficients (rfft of the series less its mean), ξ random phases of the Kaimal
amplitude sqrt(S(f) Δf / 2) N. Every node's spectrum is S(f), so the hub node carries the measured
series exactly and a node far from it (Coh → 0) is an unconstrained realisation. v and w are
uncorrelated between points (IEC ed. 3, TurbSim's SCMod2 = SCMod3 = NONE): only their hub node is
constrained, and w only when the series has a vertical component (an all-zero w is "not measured").

Only the nodes the twin reads are made: a `points` × `points` grid over the disk's square, 2 R
wide, hub at its centre node (`GridField.linear_field` fits the rotor's plane to it), widened by
whole cells of the same spacing where `reach_m` asks (the yawed disk's and the tail fin's points,
which lie beside the hub point's disk: sim/fin_wind.py `reach`). The field
is periodic over the series' span (as a TurbSim ID 8 box) and starts at the series' first sample
(field time 0). The factorisation depends only on the spectra and the grid, so it is made once and
shared by every member (`field(member)`); a member's phases come from SeedSequence(seed, (member,)).

Spectra (`PointStatistics`): the mean wind and each component's σ from the series itself; the
length scale of each measured component fitted to the series' own spectrum (`kaimal_length`: the
Kaimal shape's likelihood over the periodogram between FIT_FROM_HZ and FIT_TO_HZ, IEC's scale the
prior), or IEC's 8.1 Λ_1, 2.7 Λ_1, 0.66 Λ_1 (`spectrum="iec"`, with σ_v = 0.8 σ_u and σ_w =
0.5 σ_u); an unmeasured w takes IEC's ratio to L_u; the coherence scale L_c = L_u (both 8.1 Λ_1
in IEC). A record a few minutes long does not show L in its autocorrelation: integrated up to its
first zero, that gives FF16A's TurbSim u (L_u 196 m) 29–41 m at every node over the bag's 125 s,
its v (65 m) 21–47 m (5–95 % over 64 nodes); the fit gives u 107–234 m (median 170 m), v 49–80 m
(median 68 m), w 14–19 m (16 m).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

from furl_twin.errors import WindError
from furl_twin.numbers import fmt
from furl_twin.wind.fullfield import iec_coherence
from furl_twin.wind.grid import GridField
from furl_twin.wind.gust import turbulence_scale_m
from furl_twin.wind.shear import Profile
from furl_twin.wind.turbulent import kaimal_spectrum

#: IEC 61400-1 ed. 3 length scales of u, v, w in units of Λ_1, and σ_v/σ_u, σ_w/σ_u.
IEC_LENGTHS = (8.1, 2.7, 0.66)
IEC_SIGMA_RATIOS = (1.0, 0.8, 0.5)
#: Bounds of a length scale fitted to the series, as a fraction of IEC's (a short or trended
#: series gives a wild estimate; it is held within these).
SCALE_BOUNDS = (0.25, 4.0)
#: the spread (a factor, one standard deviation of its logarithm) of the prior that a fitted length
#: scale is IEC's: sites' scales differ from the standard's by about a factor 2
SCALE_PRIOR_SPREAD = 2.0
#: A vertical component whose std is below this (m/s) is taken as not measured.
W_MEASURED_MPS = 1e-6
SPECTRA = ("bag", "iec")
#: frequencies whose coherence and Schur complement are made at once (bounded memory beside the factors)
FACTOR_CHUNK = 256
#: spectra are fitted to a series above FIT_FROM_HZ (Hz), where a ramp or a slow change of the mean
#: has none (a record's trend is its mean, not turbulence); length scales below FIT_TO_HZ, where
#: the yaw, the furl and the rotor respond (above it a sensor's noise and aliasing would lead)
FIT_FROM_HZ = 1.0 / 60.0
FIT_TO_HZ = 2.0


def integral_time_s(x: np.ndarray, dt: float) -> float:
    """Integral time scale (s) of a series: its autocorrelation integrated up to its first zero."""
    x = np.asarray(x, dtype=float) - np.mean(x)
    n = x.size
    var = float(np.dot(x, x)) / n
    if n < 4 or var <= 0.0:
        return 0.0
    f = np.fft.rfft(x, 2 * n)
    r = np.fft.irfft(f * np.conj(f))[:n] / (var * (n - np.arange(n)))
    zero = np.flatnonzero(r[: n // 2] <= 0.0)
    k = int(zero[0]) if zero.size else n // 2
    return float(np.trapezoid(r[: k + 1], dx=dt))


def kaimal_length(x: np.ndarray, dt: float, u_mean: float, prior_m: float) -> float | None:
    """The length scale (m) of the Kaimal spectrum most likely to give the series' periodogram
    between FIT_FROM_HZ and FIT_TO_HZ (Whittle's likelihood: the bins independent, each exponential
    about S(f) Δf, σ profiled out), as the posterior mode with IEC's scale `prior_m` for a
    log-normal prior of spread SCALE_PRIOR_SPREAD, within SCALE_BOUNDS of it: a record whose
    spectrum does not show its scale (the Kaimal knee U / (6 L) below FIT_FROM_HZ) stays near IEC's.
    None for a series with no variance there."""
    from scipy.optimize import minimize_scalar

    x = np.asarray(x, dtype=float)
    n = x.size
    f = np.fft.rfftfreq(n, dt)
    band = (f > FIT_FROM_HZ) & (f <= FIT_TO_HZ)
    p = np.abs(np.fft.rfft(x - x.mean()))[band] ** 2
    f = f[band]
    if not f.size or not np.any(p > 0.0):
        return None
    centre, spread = math.log(float(prior_m)), math.log(SCALE_PRIOR_SPREAD)

    def nll(log_l: float) -> float:
        shape = kaimal_spectrum(f, 1.0, math.exp(log_l), u_mean)
        return (f.size * math.log(float(np.mean(p / shape))) + float(np.sum(np.log(shape)))
                + 0.5 * ((log_l - centre) / spread) ** 2)

    lo, hi = (centre + math.log(b) for b in SCALE_BOUNDS)
    return math.exp(float(minimize_scalar(nll, bounds=(lo, hi), method="bounded", options={"xatol": 1e-4}).x))


@dataclass(frozen=True)
class PointStatistics:
    """What the spectra are made from: mean speed and heading (rad, ENU, the way the wind blows),
    σ and length scale (m) of u, v, w, the coherence scale (m), whether w was measured, where
    the numbers came from (`source`: "bag" or "iec") and the u series' own integral time (s,
    `integral_time_s`: what the record's length is checked against)."""

    u_mean: float
    heading_rad: float
    sigma: tuple[float, float, float]
    length_m: tuple[float, float, float]
    coherence_scale_m: float
    w_measured: bool
    source: str
    integral_time_s: float

    @classmethod
    def from_series(cls, vel: np.ndarray, dt: float, hub_height_m: float, spectrum: str = "bag") -> "PointStatistics":
        """The statistics of a uniform series `vel` (n, 3) ENU m/s at step `dt` (module doc)."""
        if spectrum not in SPECTRA:
            raise WindError(f"spectrum must be one of {', '.join(SPECTRA)}, got {spectrum!r}")
        vel = np.asarray(vel, dtype=float)
        mean = vel.mean(axis=0)
        heading = math.atan2(mean[1], mean[0])
        box = to_box(vel, heading)
        u_mean = float(box[:, 0].mean())
        if not u_mean > 0.0:
            raise WindError("the point series has no mean wind to carry the field")
        sig = box.std(axis=0)
        w_measured = bool(sig[2] > W_MEASURED_MPS)
        lam = turbulence_scale_m(hub_height_m)
        iec_l = lam * np.array(IEC_LENGTHS)
        if spectrum == "bag":
            fitted = [kaimal_length(box[:, k], dt, u_mean, float(iec_l[k])) if k < 2 or w_measured else None
                      for k in range(3)]
            lu = fitted[0] if fitted[0] is not None else float(iec_l[0])
            lengths = [lu if k == 0 else fitted[k] if fitted[k] is not None else lu * IEC_LENGTHS[k] / IEC_LENGTHS[0]
                       for k in range(3)]
            sv = float(sig[1])
            sw = float(sig[2]) if w_measured else IEC_SIGMA_RATIOS[2] * float(sig[0])
        else:
            lengths = iec_l
            sv, sw = IEC_SIGMA_RATIOS[1] * float(sig[0]), IEC_SIGMA_RATIOS[2] * float(sig[0])
        return cls(u_mean=u_mean, heading_rad=heading, sigma=(float(sig[0]), sv, sw),
                   length_m=tuple(float(x) for x in lengths), coherence_scale_m=float(lengths[0]),
                   w_measured=w_measured, source=spectrum, integral_time_s=integral_time_s(box[:, 0], dt))

    def as_dict(self) -> dict:
        return {"source": self.source, "mean_mps": self.u_mean, "sigma_mps": list(self.sigma),
                "length_scale_m": list(self.length_m), "coherence_scale_m": self.coherence_scale_m,
                "integral_time_s": self.integral_time_s, "w_measured": self.w_measured}


def to_box(vel: np.ndarray, heading: float) -> np.ndarray:
    c, s = math.cos(heading), math.sin(heading)
    out = np.empty_like(vel)
    out[:, 0] = c * vel[:, 0] + s * vel[:, 1]
    out[:, 1] = -s * vel[:, 0] + c * vel[:, 1]
    out[:, 2] = vel[:, 2]
    return out


def grid_sides(points: int, radius_m: float, reach_m: tuple[float, float] | None) -> tuple[int, int]:
    """Nodes (across, up) of a generator's grid: `points` over the disk's square 2 R wide, and whole
    cells of its spacing added on each side until the grid reaches `reach_m` (lateral, vertical) m."""
    cell = 2.0 * radius_m / (points - 1)
    extra = [max(0, math.ceil((float(r) - radius_m) / cell - 1e-9)) for r in (reach_m or (0.0, 0.0))]
    return points + 2 * extra[0], points + 2 * extra[1]


class ConstrainedGenerator:
    """Fields through a point series `vel` (n, 3) ENU m/s sampled every `dt` s from field time 0,
    measured at the hub point (0, 0, hub_height_m), over a disk of `radius_m` (module doc).
    `trend` (n, 3): the slowly changing mean (default the series' mean), carried by the profile over
    the whole disk; the turbulence is the series less it. `reach_m` (lateral, vertical) m: how far
    from the hub point the grid must reach across and up/down (default R: the disk's square); it is
    widened by whole cells of the disk's spacing 2 R / (points − 1), the hub staying on its centre node."""

    def __init__(self, vel: np.ndarray, dt: float, *, hub_height_m: float, radius_m: float,
                 stats: PointStatistics | None = None, points: int = 9, seed: int = 0,
                 profile: Profile | None = None, trend: np.ndarray | None = None,
                 reach_m: tuple[float, float] | None = None):
        vel = np.ascontiguousarray(vel, dtype=float)
        if vel.ndim != 2 or vel.shape[1] != 3 or vel.shape[0] < 8:
            raise WindError(f"the point series must be (n >= 8, 3) m/s, got {vel.shape}")
        if not np.all(np.isfinite(vel)):
            raise WindError("the point series has a non-finite value")
        if points < 3 or points % 2 == 0:
            raise WindError(f"points must be an odd integer >= 3 (the hub on the centre node), got {points}")
        if not (radius_m > 0.0 and radius_m < hub_height_m):
            raise WindError(f"radius {radius_m:g} m must be > 0 and below the hub height {hub_height_m:g} m")
        self.dt, self.hub_height_m, self.radius_m, self.points = float(dt), float(hub_height_m), float(radius_m), int(points)
        self.seed = int(seed)
        cell = 2.0 * radius_m / (points - 1)
        self.ny, self.nz = grid_sides(points, radius_m, reach_m)
        extra = ((self.ny - points) // 2, (self.nz - points) // 2)
        if hub_height_m - radius_m - extra[1] * cell <= 0.0:
            raise WindError(f"the grid's reach {fmt(reach_m[1])} m below the hub reaches the ground (hub height "
                            f"{fmt(hub_height_m)} m)")
        trend = np.broadcast_to(vel.mean(axis=0), vel.shape) if trend is None else np.asarray(trend, dtype=float)
        if trend.shape != vel.shape:
            raise WindError(f"trend must be shaped as the series {vel.shape}, got {trend.shape}")
        fluct = vel - trend
        self.stats = stats if stats is not None else PointStatistics.from_series(fluct + trend.mean(axis=0), dt, hub_height_m)
        self.profile = profile if profile is not None else Profile("power", hub_height_m, alpha=0.2)
        st = self.stats
        nt = vel.shape[0]
        self.nt = nt
        box, mean = to_box(fluct, st.heading_rad), to_box(np.ascontiguousarray(trend), st.heading_rad)
        ny, nz = self.ny, self.nz
        half = (radius_m + extra[0] * cell, radius_m + extra[1] * cell)
        self._y = np.linspace(-half[0], half[0], ny)
        self._z = hub_height_m + np.linspace(-half[1], half[1], nz)
        yy, zz = np.meshgrid(self._y, self._z, indexing="ij")
        pts = np.column_stack([yy.ravel(), zz.ravel()])
        self._pts = pts
        self.hub = (ny // 2) * nz + nz // 2
        others = np.delete(np.arange(ny * nz), self.hub)
        self._others = others
        r = np.hypot(pts[:, None, 0] - pts[None, :, 0], pts[:, None, 1] - pts[None, :, 1])
        f = np.fft.rfftfreq(nt, dt)
        self._f = f
        amp_scale = nt * np.sqrt(0.5 / (nt * dt))  # |X_k| = N sqrt(S Δf / 2)
        self._amp = [amp_scale * np.sqrt(kaimal_spectrum(f, st.sigma[k], st.length_m[k], st.u_mean)) for k in range(3)]
        for a in self._amp:
            a[0] = 0.0  # the mean is the profile's
            if nt % 2 == 0:
                a[-1] = 0.0  # a real Nyquist term: left to the measured series
        # the grid has few distinct distances: the coherence of each, then spread to the pairs
        dist, inverse = np.unique(np.round(r, 9), return_inverse=True)
        # made FACTOR_CHUNK frequencies at a time: only the Cholesky factors of all of them are held,
        # in single precision (half the memory; a field's values to ~1e-7 of its σ); one BLAS thread
        # (OpenBLAS threads a factor above ~100 nodes: 14 × the CPU for the SWRT's 143 on a loaded machine)
        coh_d = iec_coherence(f, dist[None, :], st.u_mean, st.coherence_scale_m)[:, 0]
        self._c = np.empty((f.size, others.size))
        self._chol = np.empty((f.size, others.size, others.size), dtype=np.float32)
        with threadpool_limits(limits=1, user_api="blas"):
            for a in range(0, f.size, FACTOR_CHUNK):
                coh = coh_d[a:a + FACTOR_CHUNK][:, inverse.reshape(r.shape)]
                c = coh[:, others, self.hub]  # (chunk, n_others)
                schur = coh[:, others[:, None], others[None, :]] - c[:, :, None] * c[:, None, :]
                schur += 1e-10 * np.eye(others.size)[None]
                self._c[a:a + FACTOR_CHUNK] = c
                self._chol[a:a + FACTOR_CHUNK] = np.linalg.cholesky(schur)
        self._hub_coef = np.fft.rfft(box - box.mean(axis=0), axis=0)  # (nf, 3)
        self._mean = mean + box.mean(axis=0)  # (nt, 3) the mean at the hub in the box frame
        self._measured = (True, True, st.w_measured)

    def field(self, member: int) -> GridField:
        """Member `member`'s field (a periodic `GridField` from field time 0, the hub on its centre node)."""
        return self.fields([member])[0]

    def fields(self, members) -> list[GridField]:
        """The fields of `members`, their u coefficients constrained together (one batched product
        per frequency); each member's phases are its own, so a field does not depend on its batch."""
        nt, nn, nf = self.nt, self.ny * self.nz, self._f.size
        members = [int(m) for m in members]
        phases = []
        for m in members:
            rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(m,)))
            phases.append([self._amp[k][:, None] * np.exp(1j * rng.uniform(0.0, 2.0 * math.pi, size=(nf, nn)))
                           for k in range(3)])
        xi = np.stack([p[0][:, self._others] for p in phases], axis=2)  # (nf, others, members)
        u = np.empty(xi.shape, dtype=complex)
        with threadpool_limits(limits=1, user_api="blas"):  # small products: threads cost more than they give
            for a in range(0, nf, FACTOR_CHUNK):
                chol, x = self._chol[a:a + FACTOR_CHUNK].astype(float), xi[a:a + FACTOR_CHUNK]
                u[a:a + FACTOR_CHUNK] = chol @ x.real + 1j * (chol @ x.imag)
        u += (self._c * self._hub_coef[:, :1])[:, :, None]
        out = []
        for j, (m, ph) in enumerate(zip(members, phases)):
            vel = np.empty((nt, nn, 3))
            for k in range(3):
                coef = ph[k].copy()
                if k == 0:
                    coef[:, self._others] = u[:, :, j]
                if self._measured[k]:
                    coef[:, self.hub] = self._hub_coef[:, k]
                vel[:, :, k] = np.fft.irfft(coef, n=nt, axis=0)
            vel[:, :, 0] += self._mean[:, :1] * self.profile.factor(self._pts[:, 1])[None, :]
            vel[:, :, 1:] += self._mean[:, None, 1:]
            y, cell = self._y, float(self._y[1] - self._y[0])
            out.append(GridField(vel.reshape(nt, self.ny, self.nz, 3), y0=float(y[0]), dy=cell, z0=float(self._z[0]),
                                 dz=cell, dt=self.dt, u_mean=self.stats.u_mean, z_ref=self.hub_height_m,
                                 periodic=True, heading_rad=self.stats.heading_rad, label=f"constrained field {m}"))
        return out

    def describe(self) -> str:
        st = self.stats
        return (f"constrained IEC Kaimal/Veers fields through the hub series ({self.nt} samples at {fmt(self.dt)} s), "
                f"mean {fmt(st.u_mean)} m/s, σ_u {fmt(st.sigma[0])} m/s, L_u {fmt(st.length_m[0])} m ({st.source}), "
                f"{self.ny} x {self.nz} points over {fmt(self._y[-1] - self._y[0])} x {fmt(self._z[-1] - self._z[0])} m, "
                f"seed {self.seed}")
