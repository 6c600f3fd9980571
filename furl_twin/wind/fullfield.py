"""A generated full field: IEC 61400-1 ed. 3 Kaimal turbulence with IEC coherence on a y-z grid
over the rotor (the Veers method, as TurbSim's IECKAI model), sampled as a `GridField`.

    S_k(f) = 4 σ_k² (L_k/V) / (1 + 6 f L_k/V)^(5/3),  σ_u = TI V, σ_v = 0.8 σ_u, σ_w = 0.5 σ_u,
    L_u = 8.1 Λ_1, L_v = 2.7 Λ_1, L_w = 0.66 Λ_1,  Λ_1 = 0.7 z_hub (<= 60 m) else 42 m,
    u coherence Coh(r, f) = exp(−12 sqrt((f r / V)² + (0.12 r / L_c)²)), L_c = 8.1 Λ_1;
    v and w uncorrelated between points (TurbSim's IECKAI defaults for ed. 3: SCMod2 = SCMod3 = NONE).

Veers: at each frequency f_m of a periodic window, the u Fourier coefficients of the n grid points
are H(f_m) (sqrt(S_u(f_m)/2 · N Δf ...) e^{iφ}), H the Cholesky factor of the coherence matrix and φ
uniform random phases; one inverse real FFT per point gives the series. Each component is then
scaled so that its variance at the hub node is σ_k² exactly (TurbSim's ScaleIEC = 1, "use hub
scale uniformly"). The mean wind V (z / z_hub)^α (or the log law) is added to u. The box is
periodic (as a TurbSim ID 8 file), so any run length is valid; it blows from DIR_DEG.

pyconturb (a kept IEC/Veers generator) was measured first: a 600 s field at 0.05 s on 7 × 7
points took 79 s, the target is 5 s; this generator factors the coherence once per frequency
for all points in a batched numpy Cholesky, which is what makes it fast (bench/bench_wind_field.py).
Reproducible: the phases come from `SeedSequence(seed, spawn_key)`; `variant(i)` draws fleet
member i's own realisation (spawn key + (i,)), as `Turbulent` does.
"""
from __future__ import annotations

import math

import numpy as np

from furl_twin.errors import WindError
from furl_twin.wind.base import MAX_WIND_MPS, _check_index, check_number, unit_heading
from furl_twin.wind.gust import turbulence_scale_m
from furl_twin.wind.grid import GridField
from furl_twin.wind.shear import Profile
from furl_twin.wind.turbulent import MAX_TI, kaimal_spectrum

#: Most values (frames x points x 3) of one generated field, and the most grid points a side.
MAX_FIELD_VALUES = 2**26
MAX_POINTS = 31
#: Frequencies factored per Cholesky batch (bounded memory).
BATCH = 512


def iec_coherence(f: np.ndarray, r: np.ndarray, v_mean: float, coherence_scale_m: float) -> np.ndarray:
    """IEC 61400-1 ed. 3 u coherence exp(−12 sqrt((f r/V)² + (0.12 r/L_c)²)) for frequencies f (m,) and distances r (n, n)."""
    a = (f[:, None, None] * r[None] / v_mean) ** 2 + (0.12 * r[None] / coherence_scale_m) ** 2
    return np.exp(-12.0 * np.sqrt(a))


class FullField(GridField):
    """IEC Kaimal/Veers full field of mean `v_mean_mps` at the hub and intensity `ti` (module doc)."""

    def __init__(self, v_mean_mps: float, ti: float, seed: int = 0, direction_deg: float = 270.0, *,
                 hub_height_m: float = 18.0, size_m: float = 3.1, points: int = 7, dt_s: float = 0.05,
                 window_s: float = 600.0, profile: Profile | None = None, spawn_key: tuple[int, ...] = ()):
        v = check_number("V_MEAN", v_mean_mps, lo=0.0, hi=MAX_WIND_MPS, lo_open=True, unit="m/s")
        ti = check_number("TI", ti, lo=0.0, hi=MAX_TI, hint=" (a fraction: 0.15 means 15 %)")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise WindError(f"SEED must be an integer >= 0, got {seed!r}")
        hub = check_number("hub", hub_height_m, lo=0.0, lo_open=True, unit="m")
        size = check_number("size", size_m, lo=0.0, lo_open=True, unit="m")
        if size / 2.0 >= hub:
            raise WindError(f"size must be below twice the hub height ({2 * hub:g} m) so the grid stays above the ground, got {size:g}")
        if isinstance(points, bool) or not isinstance(points, (int, np.integer)) or not 3 <= points <= MAX_POINTS:
            raise WindError(f"points must be an integer in [3, {MAX_POINTS}], got {points!r}")
        dt = check_number("dt", dt_s, lo=1e-3, hi=1.0, unit="s")
        window = check_number("window", window_s, lo=0.0, lo_open=True, unit="s")
        nt = max(8, 2 * math.ceil(window / (2.0 * dt)))
        if nt * points * points * 3 > MAX_FIELD_VALUES:
            raise WindError(f"window: {window:g} s at dt {dt:g} s on {points} x {points} points is "
                            f"{nt * points * points * 3:.3g} values, more than {MAX_FIELD_VALUES} (shorter window=, larger dt= or fewer points=)")
        self.v_mean_mps, self.ti, self.seed, self.direction_deg = v, ti, int(seed), float(np.mod(direction_deg, 360.0))
        self.hub_height_m, self.size_m, self.points, self.dt_s, self.window_s = hub, size, int(points), dt, nt * dt
        self.profile = profile if profile is not None else Profile("power", hub, alpha=0.2)
        self.spawn_key = tuple(int(k) for k in spawn_key)
        n = int(points)
        y = np.linspace(-size / 2.0, size / 2.0, n)
        z = hub + y
        lam = turbulence_scale_m(hub)
        sig = ti * v * np.array([1.0, 0.8, 0.5])
        lengths = lam * np.array([8.1, 2.7, 0.66])
        rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=self.spawn_key))
        yy, zz = np.meshgrid(y, z, indexing="ij")
        pts = np.column_stack([yy.ravel(), zz.ravel()])
        r = np.hypot(pts[:, None, 0] - pts[None, :, 0], pts[:, None, 1] - pts[None, :, 1])
        f = np.arange(1, nt // 2) / (nt * dt)
        vel = np.empty((nt, n * n, 3))
        for k in range(3):
            amp = np.sqrt(kaimal_spectrum(f, 1.0, lengths[k], v))
            phase = np.exp(1j * rng.uniform(0.0, 2.0 * math.pi, size=(f.size, n * n)))
            coef = amp[:, None] * phase
            if k == 0:
                for b in range(0, f.size, BATCH):
                    h = np.linalg.cholesky(iec_coherence(f[b:b + BATCH], r, v, 8.1 * lam))
                    coef[b:b + BATCH] = np.einsum("fij,fj->fi", h, coef[b:b + BATCH])
            spec = np.zeros((nt // 2 + 1, n * n), dtype=np.complex128)
            spec[1:nt // 2] = coef
            series = np.fft.irfft(spec, n=nt, axis=0)
            hub_node = (n // 2) * n + n // 2
            series *= sig[k] / max(float(np.std(series[:, hub_node])), 1e-300)
            vel[:, :, k] = series
        vel[:, :, 0] += v * self.profile.factor(pts[:, 1])[None, :]
        c, s = unit_heading(self.direction_deg)
        super().__init__(vel.reshape(nt, n, n, 3), y0=float(y[0]), dy=float(y[1] - y[0]), z0=float(z[0]),
                         dz=float(z[1] - z[0]), dt=dt, u_mean=v, z_ref=hub, periodic=True,
                         heading_rad=math.atan2(s, c), label="fullfield")
        self.sigma = sig

    def variant(self, index: int) -> "FullField":
        """Fleet member `index`: its own realisation (index 0: this field)."""
        index = _check_index(index)
        if index == 0:
            return self
        return FullField(self.v_mean_mps, self.ti, self.seed, self.direction_deg, hub_height_m=self.hub_height_m,
                         size_m=self.size_m, points=self.points, dt_s=self.dt_s, window_s=self.window_s,
                         profile=self.profile, spawn_key=self.spawn_key + (index,))

    def _describe(self):
        key = f" key {list(self.spawn_key)}" if self.spawn_key else ""
        return (f"full field IEC Kaimal/Veers {self.v_mean_mps:.4g} m/s TI {self.ti:.4g} seed {self.seed}{key}, "
                f"from {self.direction_deg:.4g} deg, {self.points} x {self.points} points over {self.size_m:.4g} m "
                f"about hub {self.hub_height_m:.4g} m, {self.profile.describe()}, periodic every "
                f"{self.window_s:.4g} s at {self.dt_s:.4g} s")
