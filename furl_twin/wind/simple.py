"""Deterministic winds: constant, sine, ramp, up-down, and tabulated (from a log).

Before t = 0 the profiles hold their starting value (the sine runs for all t).
"""
from __future__ import annotations

import numpy as np

from furl_twin.errors import WindError
from furl_twin.wind.base import MAX_WIND_MPS, FixedDirectionSource, WindSource, check_number


class Constant(FixedDirectionSource):
    """Steady wind of `speed_mps` from `direction_deg`."""

    duration = None

    def __init__(self, speed_mps: float, direction_deg: float = 270.0, *, variant_offset_s: float = 0.0):
        super().__init__(direction_deg, variant_offset_s=variant_offset_s)
        self.speed_mps = check_number("V", speed_mps, lo=0.0, hi=MAX_WIND_MPS, unit="m/s")

    def _speed(self, t):
        return np.full(t.shape, self.speed_mps)

    def _describe(self):
        return f"constant {self.speed_mps:.4g} m/s {self._from()}"


class Sine(FixedDirectionSource):
    """V(t) = V0 + DV sin(2π t / PERIOD_S); |DV| <= V0 keeps the speed >= 0 (paper Fig. 13)."""

    duration = None

    def __init__(self, v0_mps: float, dv_mps: float, period_s: float, direction_deg: float = 270.0,
                 *, variant_offset_s: float = 0.0):
        super().__init__(direction_deg, variant_offset_s=variant_offset_s)
        self.v0_mps = check_number("V0", v0_mps, lo=0.0, hi=MAX_WIND_MPS, unit="m/s")
        self.dv_mps = check_number("DV", dv_mps, lo=-min(self.v0_mps, MAX_WIND_MPS - self.v0_mps),
                                   hi=min(self.v0_mps, MAX_WIND_MPS - self.v0_mps), unit="m/s",
                                   hint=f" (|DV| <= V0 keeps the speed >= 0, V0 + |DV| <= {MAX_WIND_MPS:g} m/s)")
        self.period_s = check_number("PERIOD_S", period_s, lo=0.0, lo_open=True, unit="s")
        self._omega = 2.0 * np.pi / self.period_s

    def _speed(self, t):
        s = np.sin(self._omega * t)
        s *= self.dv_mps
        s += self.v0_mps
        return s

    def _describe(self):
        return (f"sine {self.v0_mps:.4g} +/- {self.dv_mps:.4g} m/s, period {self.period_s:.4g} s, "
                f"{self._from()}")


class Ramp(FixedDirectionSource):
    """Linear from V_START (t <= 0) to V_END at t = DURATION_S, then holds V_END."""

    def __init__(self, v_start_mps: float, v_end_mps: float, duration_s: float,
                 direction_deg: float = 270.0, *, variant_offset_s: float = 0.0):
        super().__init__(direction_deg, variant_offset_s=variant_offset_s)
        self.v_start_mps = check_number("V_START", v_start_mps, lo=0.0, hi=MAX_WIND_MPS, unit="m/s")
        self.v_end_mps = check_number("V_END", v_end_mps, lo=0.0, hi=MAX_WIND_MPS, unit="m/s")
        self.duration = check_number("DURATION_S", duration_s, lo=0.0, lo_open=True, unit="s")

    def _speed(self, t):
        x = np.clip(t * (1.0 / self.duration), 0.0, 1.0)
        x *= self.v_end_mps - self.v_start_mps
        x += self.v_start_mps
        return x

    def _describe(self):
        return (f"ramp {self.v_start_mps:.4g} -> {self.v_end_mps:.4g} m/s over "
                f"{self.duration:.4g} s then hold, {self._from()}")


class UpDown(FixedDirectionSource):
    """Up from V_LOW to V_HIGH over DURATION_S, back down over DURATION_S, then holds V_LOW.

    The quasi-steady hysteresis test of the paper (wind stepped up then down); `duration`
    is 2 DURATION_S.
    """

    def __init__(self, v_low_mps: float, v_high_mps: float, duration_s: float,
                 direction_deg: float = 270.0, *, variant_offset_s: float = 0.0):
        super().__init__(direction_deg, variant_offset_s=variant_offset_s)
        self.v_low_mps = check_number("V_LOW", v_low_mps, lo=0.0, hi=MAX_WIND_MPS, unit="m/s")
        self.v_high_mps = check_number("V_HIGH", v_high_mps, lo=self.v_low_mps, hi=MAX_WIND_MPS, unit="m/s",
                                       hint=" (V_LOW <= V_HIGH <= the model's largest wind)")
        self.leg_s = check_number("DURATION_S", duration_s, lo=0.0, lo_open=True, unit="s")
        self.duration = 2.0 * self.leg_s

    def _speed(self, t):
        x = 1.0 - np.minimum(np.abs(t * (1.0 / self.leg_s) - 1.0), 1.0)
        x *= self.v_high_mps - self.v_low_mps
        x += self.v_low_mps
        return x

    def _describe(self):
        return (f"updown {self.v_low_mps:.4g} -> {self.v_high_mps:.4g} -> {self.v_low_mps:.4g} m/s, "
                f"{self.leg_s:.4g} s each way then hold, {self._from()}")


def _column(a, copy: bool) -> np.ndarray:
    return (np.array(a, dtype=np.float64) if copy else np.asarray(a, dtype=np.float64)).ravel()


class Tabulated(WindSource):
    """Wind from a table (t, vx, vy[, vz]): linear interpolation of the velocity components, the
    end values held outside the table, or (loop=True) the table repeated with period t[-1] − t[0].

    Interpolating components (not speed and direction) keeps a 359° -> 1° turn short.
    `duration` is the last time in the table. `vz` (vertical, z up) is optional: without it
    `velocity3` gives z = 0. `epoch_s`: the absolute time (Unix s, UTC) of t = 0 when the log
    has one (timestamped logs, bags), else None. `report`: what the reader found (missing
    values, gaps), or None. `copy=False`: keep the caller's float64 arrays (made read-only)
    instead of copying them (a reader handing over a long log).
    """

    def __init__(self, t, vx, vy, vz=None, *, loop: bool = False, label: str = "table",
                 variant_offset_s: float = 0.0, epoch_s: float | None = None, report=None, copy: bool = True):
        super().__init__(variant_offset_s=variant_offset_s)
        t, vx, vy = (_column(a, copy) for a in (t, vx, vy))
        columns = [("t", t), ("vx", vx), ("vy", vy)]
        if vz is not None:
            vz = _column(vz, copy)
            columns.append(("vz", vz))
        if t.size == 0:
            raise WindError(f"{label}: wind table is empty")
        if any(a.size != t.size for _, a in columns):
            raise WindError(f"{label}: {', '.join(n for n, _ in columns)} must have the same length, got "
                            f"{', '.join(str(a.size) for _, a in columns)}")
        for name, a in columns:
            if not np.all(np.isfinite(a)):
                raise WindError(f"{label}: {name} has a non-finite value at index "
                                f"{int(np.flatnonzero(~np.isfinite(a))[0])}")
        if t.size > 1 and not np.all(np.diff(t) > 0):
            i = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1
            raise WindError(f"{label}: time must increase strictly, t[{i}] = {t[i]:g} after {t[i - 1]:g}")
        if loop and t.size < 2:
            raise WindError(f"{label}: a looped table needs at least 2 samples")
        self.t, self.vx, self.vy, self.vz = t, vx, vy, vz
        for _, a in columns:
            a.setflags(write=False)
        self.loop = bool(loop)
        self.label = label
        self.duration = float(t[-1])
        self.epoch_s = None if epoch_s is None else float(epoch_s)
        self.report = report

    def _table_time(self, t):
        if self.loop:
            t0 = self.t[0]
            t = t0 + np.mod(t - t0, self.t[-1] - t0)
        return t

    def _velocity(self, t):
        t = self._table_time(t)
        out = np.empty(t.shape + (2,))
        out[..., 0] = np.interp(t, self.t, self.vx)
        out[..., 1] = np.interp(t, self.t, self.vy)
        return out

    def _velocity3(self, t):
        t = self._table_time(t)
        out = np.zeros(t.shape + (3,))
        out[..., 0] = np.interp(t, self.t, self.vx)
        out[..., 1] = np.interp(t, self.t, self.vy)
        if self.vz is not None:
            out[..., 2] = np.interp(t, self.t, self.vz)
        return out

    def _describe(self):
        how = "looped" if self.loop else "ends held"
        text = f"log {self.label} ({self.t.size} samples, {(self.t[0]):.4g}..{(self.t[-1]):.4g} s, {how}"
        if self.vz is not None:
            text += ", with vertical wind"
        if self.report is not None:
            text += f"; {self.report.summary()}"
        return text + ")"
