"""Offline runner: drive a Twin with a wind source over a duration, as fast as it can."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from furl_twin.errors import ModelError

from furl_twin.model.frames import wrap_angle
from furl_twin.sim import fin_wind
from furl_twin.sim.envelope import Envelope
from furl_twin.sim.twin import Outputs, Twin


@dataclass
class Run:
    """A finished run: outputs at `rate_hz` (the t = 0 sample first) and how long it took."""

    out: Outputs
    wall_time_s: float
    rate_hz: float
    physics_dt_s: float
    compile_time_s: float = 0.0  # loading (numba cache) or compiling the kernels, before wall_time_s
    envelope_violations: int = 0  # samples outside the physical envelope (furl_twin.sim.envelope), as the node counts them
    cpu_time_s: float = 0.0  # the process's CPU time over wall_time_s (a VM's stolen time not in it)

    def summary(self, j: int = 0) -> dict:
        """The `furl-twin run --json` object (angles in degrees) for turbine j."""
        o = self.out
        sim = float(o.t[-1] - o.t[0]) if o.t.size else 0.0
        err = np.degrees(wrap_angle(o.yaw_error[:, j]))
        furl = np.degrees(o.furl[:, j])
        return {
            "sim_time_s": sim,
            "wall_time_s": self.wall_time_s,
            "realtime_factor": sim / self.wall_time_s if self.wall_time_s > 0 else math.inf,
            "compile_time_s": self.compile_time_s,
            "final": {
                "yaw_deg": float(np.degrees(wrap_angle(o.yaw[-1, j]))),
                "furl_deg": float(furl[-1]),
                "yaw_error_deg": float(err[-1]),
                "wind_speed_mps": float(o.wind_speed[-1, j]),
                "thrust_n": float(o.thrust[-1, j]),
            },
            "max_furl_deg": float(furl.max()),
            "max_abs_yaw_error_deg": float(np.abs(err).max()),
            "mean_wind_speed_mps": float(o.wind_speed[:, j].mean()),
            "samples": int(o.t.size),
            "rate_hz": self.rate_hz,
            "physics_dt_s": self.physics_dt_s,
            "envelope_violations": self.envelope_violations,
        }


#: Most output samples one offline run keeps in memory (each turbine: NOUT float64 per sample).
MAX_RUN_SAMPLES = 10_000_000


def sample_times(duration: float, rate_hz: float) -> np.ndarray:
    """Interval start times 0, 1/rate, … covering `duration` (at least one interval, at most
    MAX_RUN_SAMPLES: a ModelError names the duration and the rate otherwise)."""
    n = duration * rate_hz
    if not (math.isfinite(n) and n >= 0.5):
        raise ModelError(f"duration {duration:g} s at rate {rate_hz:g} Hz gives no output interval (need duration x rate >= 1)")
    if n > MAX_RUN_SAMPLES:
        raise ModelError(f"duration {duration:g} s at rate {rate_hz:g} Hz is {n:.3g} samples, more than {MAX_RUN_SAMPLES} "
                         "an offline run keeps in memory (lower the rate or run it in parts)")
    return np.arange(int(round(n))) / rate_hz


def initial_outputs(twin: Twin, wind0: np.ndarray) -> Outputs:
    """The t = 0 sample: the state and the loads before any step (wind0: (k,) for every turbine or
    (n, k), k = 2 or 3 components or a linear field's 12)."""
    w0 = np.asarray(wind0, dtype=float)
    w = np.zeros((twin.n, 12 if w0.shape[-1] == 12 else 3))
    w[:, :w0.shape[-1]] = w0  # writable and contiguous: the warmed kernel's signature
    _, aux = twin.derivatives(twin.x, w)
    data = np.concatenate([twin.x, aux], axis=1)[None, :, :]
    return Outputs(t=np.array([twin.t]), data=data, wind=w[None, :, :2].copy(), wind_z=w[None, :, 2].copy())


@dataclass
class GuardedStep:
    """One interval of `guarded_step`: the outputs row (n, NOUT) of the state kept, the step's own
    result (`stepped`), the turbines whose result left the envelope (`outside`) and of those the
    ones with a value not finite."""

    row: np.ndarray
    stepped: np.ndarray
    outside: np.ndarray
    nonfinite: np.ndarray


def guarded_step(twin: Twin, envelope: Envelope, wind: np.ndarray, interval: float) -> GuardedStep:
    """Advance one interval holding `wind` ((n, k) or (k,)) so that no state outside the physical
    envelope is kept: a turbine whose result leaves it has its step rolled back, to the state before
    it if a value is not finite, else onto the envelope (`Envelope.project`: the tail at the end of
    its stop's travel, rates clamped), and its outputs are those of the state kept. The live node's
    step; the twin moves on rather than repeat a rejected step."""
    x0 = twin.x.copy()
    out = twin.advance(np.asarray(wind, dtype=float)[None], interval, parallel=False)
    row = out.data[0]
    inside = envelope.inside(row)
    if inside.all():
        return GuardedStep(row, row, np.empty(0, dtype=int), np.empty(0, dtype=int))
    bad = np.flatnonzero(~inside)
    finite = np.isfinite(row[bad]).all(axis=-1)
    twin.x[bad[~finite]] = x0[bad[~finite]]
    envelope.project(twin.x, bad[finite])
    kept = row.copy()
    kept[bad] = initial_outputs(twin, wind).data[0][bad]
    return GuardedStep(kept, row, bad, bad[~finite])


def sample_wind(wind, t: np.ndarray, twin: Twin | None = None) -> np.ndarray:
    """(len(t), 3) ENU wind (z up) of a WindSource at times t; with `twin` and a source that varies
    in space (`spatial`), (len(t), 12): its linear field about the hub point (0, 0, hub_height)
    over the rotor's disk (radius R)."""
    if twin is not None and getattr(wind, "spatial", False):
        v = twin.values[0]
        return np.asarray(wind.linear_field(t, (0.0, 0.0, float(v["hub_height"])), float(v["R"])),
                          dtype=float).reshape(t.size, 12)
    return np.asarray(wind.velocity3(t), dtype=float).reshape(t.size, 3)


def run(twin: Twin, wind, duration: float, rate_hz: float = 100.0, chunk_s: float = 600.0) -> Run:
    """Advance `twin` through `duration` s of `wind` (a WindSource: velocity3(t) -> (…, 3), and
    linear_field for one that varies in space) sampled at rate_hz.

    Wind is sampled at the start of each output interval and held over it (see Twin.advance); a
    sampled field (`WindSource.sampled`) gives the tail fin its own point's value (sim/fin_wind.py).
    `wall_time_s` is the run itself; loading or compiling the kernels is `compile_time_s`.
    """
    t = sample_times(duration, rate_hz)
    tc = time.perf_counter()
    twin.warm_up()
    t0 = time.perf_counter()
    c0 = time.process_time()
    w_all = sample_wind(wind, t, twin)
    first = initial_outputs(twin, w_all[0] if t.size else np.zeros(w_all.shape[1]))
    parts = [first]
    step = max(1, int(chunk_s * rate_hz))
    fin = fin_wind.sampled(wind)
    for i in range(0, t.size, step):
        if fin:  # a sampled field: the fin's wind at its own point (sim/fin_wind.py)
            parts.append(fin_wind.advance(twin, wind, t[i:i + step], 1.0 / rate_hz, w_all[i:i + step]))
        else:
            parts.append(twin.advance(w_all[i:i + step], 1.0 / rate_hz))
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    bad = [p for p in parts if not np.all(np.isfinite(p.data))]
    if bad:
        k = int(np.argmax(~np.all(np.isfinite(bad[0].data), axis=(1, 2))))
        raise ModelError(f"the twin's state became non-finite at t = {bad[0].t[k]:g} s (a parameter or wind outside "
                         "what the model integrates at its step; see docs/reliability.md)")
    out = Outputs(t=np.concatenate([p.t for p in parts]), data=np.concatenate([p.data for p in parts]),
                  wind=np.concatenate([p.wind for p in parts]), wind_z=np.concatenate([p.wind_z for p in parts]))
    if w_all.shape[1] == 12:  # a field: the outputs' wind is its hub point's, held as the field was
        hub = sample_wind(wind, t)[np.r_[0, np.arange(t.size)]]
        out.wind[:] = hub[:, None, :2]
        out.wind_z[:] = hub[:, None, 2]
    outside = Envelope(twin.values).count_outside(out.data)
    return Run(out=out, wall_time_s=wall, rate_hz=rate_hz, physics_dt_s=twin.dt, compile_time_s=t0 - tc,
               envelope_violations=outside, cpu_time_s=cpu)
