"""The twin's own uncertainty in an ensemble: each member's turbine inputs drawn from stated priors.

An ensemble through a hub-point wind (analysis.ensemble) spreads the unmeasured eddies over the
disk; with `model_uncertainty="prior"` each member also draws the turbine inputs a config cannot
know exactly, as a factor on the config's own value, from the ranges of `PRIOR` (each with its
physical reason, docs/compare.md). Only fields that do not feed the start-up tables are drawn, so
every member shares the spec's tables and the batch stays one `Twin(spec, n, overrides)`. A value
of 0 in the config stays 0 (a friction the config says is absent is not invented). A member's
draws come from SeedSequence(seed, (member, PRIOR_STREAM)): the same for every executor and
grouping, and independent of its field's phases (SeedSequence(seed, (member,))).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from furl_twin import schema
from furl_twin.analysis.trace import CompareError

#: the choices of `ensemble(..., model_uncertainty=)` and `compare --model-uncertainty`
MODES = ("none", "prior")
#: the spawn-key entry that separates a member's prior draws from its field's phases
PRIOR_STREAM = 1


@dataclass(frozen=True)
class Prior:
    """One uncertain input: a factor on the config's value in [lo, hi], uniform (or uniform in log)."""

    name: str
    lo: float
    hi: float
    log: bool
    why: str

    def factors(self, u: np.ndarray) -> np.ndarray:
        """The factors of uniform draws `u` in [0, 1)."""
        if self.log:
            return np.exp(math.log(self.lo) + u * (math.log(self.hi) - math.log(self.lo)))
        return self.lo + u * (self.hi - self.lo)


PRIOR = (
    Prior("thrust_scale", 0.9, 1.1, False,
          "BEM thrust and torque of a yawed, furled rotor against AeroDyn's or a rotor's measured: ±10 %"),
    Prior("vane_lift_scale", 0.8, 1.2, False,
          "the fin's force: a low-aspect-ratio plate in the nacelle's and rotor's flow, its lift slope and "
          "effective area known to ±20 %"),
    Prior("furl_viscous", 0.5, 2.0, True, "furl-hinge damping is rarely measured: within a factor 2"),
    Prior("furl_coulomb", 0.5, 2.0, True, "furl-hinge dry friction (bearing preload, wear): within a factor 2"),
    Prior("yaw_viscous", 0.5, 2.0, True, "yaw-bearing damping: within a factor 2"),
    Prior("yaw_coulomb", 0.5, 2.0, True, "yaw-bearing dry friction: within a factor 2"),
    Prior("J_gy", 0.9, 1.1, False, "yaw inertia summed from nacelle, hub and blade estimates: ±10 %"),
    Prior("J_ot", 0.8, 1.2, False, "tail inertia about its centre of mass, from the boom's and fin's mass "
                                   "distribution: ±20 %"),
    Prior("MT", 0.95, 1.05, False, "tail mass, weighable: ±5 %"),
)


def check_mode(mode) -> str:
    if mode not in MODES:
        raise CompareError(f"--model-uncertainty: {mode!r} must be one of {', '.join(MODES)}")
    return mode


def applicable(values: dict) -> list[Prior]:
    """The priors this config's values take: fields it has, that do not feed the tables."""
    return [p for p in PRIOR if p.name in values and not schema.field(p.name).tables]


def draws(values: dict, members: Sequence[int], seed: int) -> list[dict[str, float]]:
    """Each member's drawn values (its overrides of `values`), reproducible by (seed, member)."""
    priors = applicable(values)
    out = []
    for m in members:
        u = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(int(m), PRIOR_STREAM))).random(len(priors))
        out.append({p.name: float(values[p.name]) * float(p.factors(u[k])) for k, p in enumerate(priors)})
    return out


def describe(values: dict, mode: str) -> dict[str, Any]:
    """The JSON of the model uncertainty an ensemble drew: the mode and, for 'prior', each field's range."""
    if mode == "none":
        return {"mode": mode, "fields": []}
    return {"mode": mode, "fields": [
        {"name": p.name, "nominal": float(values[p.name]), "factor": [p.lo, p.hi],
         "distribution": "log-uniform" if p.log else "uniform", "why": p.why} for p in applicable(values)]}
