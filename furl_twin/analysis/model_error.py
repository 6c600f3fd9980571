"""A structural model-error term for ensembles, learned where the wind is known.

The twin differs from the turbine (or from OpenFAST) even in the wind that made the record: its
structure, not only its inputs, is an approximation. `learn` measures that difference on a record
whose wind is known (`compare --wind SPEC` on a case, or its first part): the residual r = measured
− twin of furl and yaw, its RMS (the mean included: the term says how far, not which way) and its
correlation time (the lag where its autocorrelation falls below 1/e); the furl's RMS separately
while the twin's tail is furled and while it rests on its stop, where it is much smaller. An
ensemble given it (`ensemble(..., model_error=)`, `compare --ensemble N --model-error FILE`) adds
to each member's furl and yaw an independent zero-mean Gaussian AR(1) of that RMS and correlation
time (the furl's RMS chosen sample by sample by the member's own state), seeded by
SeedSequence(seed, (member, ERROR_STREAM)). Learned on one record and used on another, it is only
as good as the two are alike; the band it makes is scored out of sample (docs/compare.md).
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from furl_twin.analysis.trace import CompareError, MeasuredTrace
from furl_twin.sim.twin import TurbineSpec

#: the spawn-key entry that separates a member's error draws from its field's phases and its prior's
ERROR_STREAM = 2
#: the fewest residual samples (in each furl state used) a term is learned from
MIN_SAMPLES = 200
#: the largest term file read (bytes): a term is a few numbers
MAX_FILE_BYTES = 64 * 1024
KEYS = ("furl_furled_rms_deg", "furl_on_stop_rms_deg", "yaw_rms_deg", "furl_tau_s", "yaw_tau_s")


class ModelErrorError(CompareError):
    """A model-error term cannot be learned from this record, or its file is not one."""


@dataclass(frozen=True)
class ModelError:
    """The twin's error against a record in known wind: RMS (deg) and correlation times (s)."""

    furl_furled_rms_deg: float
    furl_on_stop_rms_deg: float
    yaw_rms_deg: float
    furl_tau_s: float
    yaw_tau_s: float
    learned_from: str = ""

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.as_dict(), indent=1) + "\n")

    @classmethod
    def load(cls, path: str | Path) -> "ModelError":
        """A term from its JSON file (written by `save`), every number checked: one line if not."""
        try:
            size = Path(path).stat().st_size
            if size > MAX_FILE_BYTES:
                raise ModelErrorError(f"--model-error {path}: {size} bytes, more than the {MAX_FILE_BYTES} a term file "
                                      "can be (a few numbers)")
            d = json.loads(Path(path).read_text())
        except (OSError, ValueError) as e:
            raise ModelErrorError(f"--model-error {path}: not a readable JSON file ({e})") from None
        if not isinstance(d, dict):
            raise ModelErrorError(f"--model-error {path}: not a JSON object")
        for k in KEYS:
            v = d.get(k)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0.0 or \
                    (k.endswith("_tau_s") and v <= 0.0):
                raise ModelErrorError(f"--model-error {path}: {k} must be a finite number "
                                      f"{'> 0' if k.endswith('_tau_s') else '>= 0'}, not {v!r}")
        return cls(*(float(d[k]) for k in KEYS), learned_from=str(d.get("learned_from", "")))

    def perturbed(self, t: np.ndarray, furl: np.ndarray, yaw: np.ndarray, members, spec: TurbineSpec,
                  seed: int) -> tuple[np.ndarray, np.ndarray]:
        """Members' (k, samples) furl and yaw (rad) at times `t` with their error processes added."""
        from furl_twin.analysis.ensemble import furled_mask

        xi = np.stack([np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(int(m), ERROR_STREAM)))
                       .standard_normal((2, t.size)) for m in members])
        z_f, z_y = _ar1(t, xi[:, 0], self.furl_tau_s), _ar1(t, xi[:, 1], self.yaw_tau_s)
        sf = np.where(furled_mask(furl, spec), self.furl_furled_rms_deg, self.furl_on_stop_rms_deg)
        return furl + np.radians(sf) * z_f, yaw + math.radians(self.yaw_rms_deg) * z_y


def _ar1(t: np.ndarray, xi: np.ndarray, tau: float) -> np.ndarray:
    """Unit-variance Gaussian AR(1) processes at times `t` of correlation time `tau` from white draws
    `xi` (k, samples): each row one process."""
    phi = np.exp(-np.diff(t) / tau)
    gain = np.sqrt(1.0 - phi * phi)
    z = np.empty_like(xi)
    z[:, 0] = xi[:, 0]
    for k in range(1, t.size):
        z[:, k] = phi[k - 1] * z[:, k - 1] + gain[k - 1] * xi[:, k]
    return z


def _tau(t: np.ndarray, r: np.ndarray) -> float:
    """The lag (s) where the residual's autocorrelation first falls below 1/e."""
    x = r - r.mean()
    n = x.size
    f = np.fft.rfft(x, 2 * n)
    ac = np.fft.irfft(f * np.conj(f))[:n]
    below = np.flatnonzero(ac < ac[0] / math.e)
    dt = float(np.median(np.diff(t)))
    return dt * float(below[0] if below.size else n)


def learn(m: MeasuredTrace, spec: TurbineSpec, wind, *, from_s: float | None = None, until_s: float | None = None,
          label: str = "") -> ModelError:
    """The twin's error against record `m` driven by `wind` (a WindSource: the wind that made it; None:
    the record's own /wind), from the samples in [`from_s`, `until_s`) (s, the record's time; None: open)."""
    from furl_twin.analysis.ensemble import furled_mask
    from furl_twin.analysis.replay import replay

    rp = replay(spec, m, wind=wind)
    s = rp.samples()
    idx = rp.run.idx
    t = m.t[idx]
    keep = (t >= (-math.inf if from_s is None else from_s)) & (t < (math.inf if until_s is None else until_s))
    if keep.sum() < MIN_SAMPLES:
        raise ModelErrorError(f"{m.label}: {int(keep.sum())} compared samples from {from_s or 0:g} s before "
                              f"{'the end' if until_s is None else f'{until_s:g} s'}, fewer than the {MIN_SAMPLES} "
                              "a model-error term is learned from")
    t = t[keep]
    twin_f = s["furl"][keep]
    r_f = np.degrees(m.furl[idx][keep] - twin_f)
    r_y = np.degrees(np.unwrap(m.yaw)[idx][keep] - np.unwrap(s["yaw"])[keep])
    furled = furled_mask(twin_f, spec)

    def rms(x):
        return float(np.sqrt(np.mean(x ** 2))) if x.size >= MIN_SAMPLES else float(np.sqrt(np.mean(r_f ** 2)))

    return ModelError(rms(r_f[furled]), rms(r_f[~furled]), float(np.sqrt(np.mean(r_y ** 2))), _tau(t, r_f),
                      _tau(t, r_y), learned_from=label or m.label)
