"""Turbulent hub-height wind: IEC 61400-1 (ed. 3/4, Annex C) Kaimal spectra, reproducible by seed.

    f S_k(f) / σ_k² = 4 f L_k/V / (1 + 6 f L_k/V)^(5/3),  k = u (along the mean wind), v (lateral),
    σ_u = TI · V,  σ_v = 0.8 σ_u,  L_u = 8.1 Λ_1,  L_v = 2.7 Λ_1,  Λ_1 = 0.7 z_hub (<= 60 m) else 42 m.

u and v are independent random-phase Fourier series on a periodic window (default the longer of
1 h and the requested duration) sampled every dt <= 0.05 s, built by one inverse FFT from a seeded
numpy Generator. The discrete amplitudes are scaled so that each component's variance over the
window is exactly σ_k² (the few % of the Kaimal variance outside [1/window, 1/(2 dt)] is put back
into the resolved band). Between samples the velocity is interpolated linearly; the series repeats
with the window's period, so any t is valid. The lateral component v turns the direction.

Fleets: `variant(i)` is a new realisation drawn from `SeedSequence(seed, spawn_key=key + (i,))`
(i >= 1; variant(0) is the source itself), so turbines get independent but reproducible winds.
"""
from __future__ import annotations

import math

import numpy as np

from furl_twin.errors import WindError
from furl_twin.wind.base import MAX_WIND_MPS, WindSource, _check_index, check_number, unit_heading
from furl_twin.wind.gust import turbulence_scale_m

#: Largest sample step of the generated series (s).
MAX_DT_S = 0.05
#: Shortest default periodic window (s).
MIN_WINDOW_S = 3600.0
#: Largest turbulence intensity accepted (fraction).
MAX_TI = 0.5
#: Smallest sample step (s) and most samples of one generated series (bounded work and memory).
MIN_DT_S = 1e-3
MAX_SAMPLES = 2**24


def kaimal_spectrum(f, sigma: float, length_scale_m: float, v_mean: float):
    """One-sided Kaimal PSD S(f) ((m/s)²/Hz) of a component with std `sigma` and scale L."""
    f = np.asarray(f, dtype=np.float64)
    tau = length_scale_m / v_mean
    return 4.0 * sigma**2 * tau / (1.0 + 6.0 * f * tau) ** (5.0 / 3.0)


class Turbulent(WindSource):
    """Mean wind `v_mean_mps` from `direction_deg` plus Kaimal u, v turbulence of intensity `ti`.

    `duration` is `duration_s` when given (the run it is made for), else None (periodic, unbounded).
    """

    def __init__(self, v_mean_mps: float, ti: float, seed: int = 0, direction_deg: float = 270.0, *,
                 hub_height_m: float = 18.0, duration_s: float | None = None,
                 window_s: float | None = None, dt_s: float = MAX_DT_S,
                 spawn_key: tuple[int, ...] = ()):
        super().__init__()
        self.v_mean_mps = check_number("V_MEAN", v_mean_mps, lo=0.0, hi=MAX_WIND_MPS, lo_open=True, unit="m/s")
        self.ti = check_number("TI", ti, lo=0.0, hi=MAX_TI,
                               hint=" (a fraction: 0.15 means 15 %)")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise WindError(f"SEED must be an integer >= 0, got {seed!r}")
        self.seed = int(seed)
        self.spawn_key = tuple(int(k) for k in spawn_key)
        self.direction_deg = float(np.mod(check_number("DIR_DEG", direction_deg, unit="deg"), 360.0))
        self.hub_height_m = check_number("hub", hub_height_m, lo=0.0, lo_open=True, unit="m")
        self.dt_s = check_number("dt", dt_s, lo=MIN_DT_S, hi=MAX_DT_S, unit="s")
        if duration_s is not None:
            duration_s = check_number("duration", duration_s, lo=0.0, lo_open=True, unit="s")
        self.duration = duration_s
        if window_s is None:
            window_s = max(MIN_WINDOW_S, duration_s or 0.0)
        window_s = check_number("window", window_s, lo=0.0, lo_open=True, unit="s")
        if window_s / self.dt_s > MAX_SAMPLES:
            raise WindError(f"window: {window_s:g} s at dt {self.dt_s:g} s is {window_s / self.dt_s:.3g} samples, more than "
                            f"{MAX_SAMPLES} (give a shorter window= or duration, or a larger dt=)")
        n = max(4, 2 * math.ceil(window_s / (2.0 * self.dt_s)))
        self.window_s = n * self.dt_s
        self.n_samples = n
        lam_1 = turbulence_scale_m(self.hub_height_m)
        self.sigma_u = self.ti * self.v_mean_mps
        self.sigma_v = 0.8 * self.sigma_u
        self.length_u_m, self.length_v_m = 8.1 * lam_1, 2.7 * lam_1
        rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=self.spawn_key))
        u = self._series(rng, self.sigma_u, self.length_u_m)
        v = self._series(rng, self.sigma_v, self.length_v_m)
        c, s = unit_heading(self.direction_deg)
        along = u + self.v_mean_mps
        vx = along * c - v * s
        vy = along * s + v * c
        self._vx = np.append(vx, vx[0])
        self._vy = np.append(vy, vy[0])
        self._inv_dt = 1.0 / self.dt_s

    def _series(self, rng: np.random.Generator, sigma: float, length_m: float) -> np.ndarray:
        """Zero-mean periodic series of n samples with a Kaimal spectrum and variance sigma²:
        x_j = sum_k a_k cos(2π k j / n + φ_k), a_k ∝ sqrt(S(k / window)), sum a_k² / 2 = sigma²."""
        n = self.n_samples
        k = np.arange(1, n // 2)
        amp = np.sqrt(kaimal_spectrum(k / self.window_s, 1.0, length_m, self.v_mean_mps))
        amp *= sigma / math.sqrt(0.5 * float(np.sum(amp * amp)))
        phase = rng.uniform(0.0, 2.0 * math.pi, size=k.size)
        spec = np.zeros(n // 2 + 1, dtype=np.complex128)
        spec[1:n // 2] = (0.5 * n) * amp * np.exp(1j * phase)
        return np.fft.irfft(spec, n=n)

    def _velocity(self, t):
        x = np.mod(t * self._inv_dt, self.n_samples)
        i = np.minimum(x.astype(np.intp), self.n_samples - 1)
        w = x - i
        out = np.empty(np.shape(t) + (2,))
        for j, grid in enumerate((self._vx, self._vy)):
            a = grid[i]
            out[..., j] = a + w * (grid[i + 1] - a)
        return out

    def variant(self, index: int) -> "Turbulent":
        """Fleet member `index`: an independent realisation (index 0: this source)."""
        index = _check_index(index)
        if index == 0:
            return self
        return Turbulent(self.v_mean_mps, self.ti, self.seed, self.direction_deg,
                         hub_height_m=self.hub_height_m, duration_s=self.duration,
                         window_s=self.window_s, dt_s=self.dt_s, spawn_key=self.spawn_key + (index,))

    def _describe(self):
        key = f" key {list(self.spawn_key)}" if self.spawn_key else ""
        return (f"turbulent Kaimal {self.v_mean_mps:.4g} m/s TI {self.ti:.4g} seed {self.seed}{key}, "
                f"from {self.direction_deg:.4g} deg, hub {self.hub_height_m:.4g} m, "
                f"period {self.window_s:.4g} s at {self.dt_s:.4g} s")
