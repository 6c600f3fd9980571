"""Generator torque–speed tables (OpenFAST spd_trq.dat) -> `TableGeneratorParams`.

Format (Kirk Pierce's UserVSCont, as OpenFAST reads it): one free title line, then rows
'rpm torque_Nm' (generator shaft), rpm strictly increasing. Lines starting with ! or # and
blank lines are skipped. rpm is converted to rad/s here.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from furl_twin.errors import FurlTwinError, ModelError
from furl_twin.io.textfile import read_text
from furl_twin.model.generator.table import TableGeneratorParams


class GeneratorTableError(FurlTwinError, ValueError):
    """A generator torque–speed table cannot be read or used."""


def read_speed_torque_table(path) -> TableGeneratorParams:
    """The table at `path` as generator speed (rad/s) and torque (N·m) arrays."""
    path = Path(path)
    lines = read_text(path, GeneratorTableError, "generator table").splitlines()
    rpm, trq = [], []
    for ln, text in enumerate(lines[1:], 2):
        s = text.strip()
        if not s or s.startswith(("!", "#")):
            continue
        toks = s.replace(",", " ").split()
        try:
            vals = [float(t) for t in toks[:2]]
        except ValueError:
            raise GeneratorTableError(f"{path}:{ln}: expected 'rpm torque_Nm' numbers, got {len(toks)} field(s) "
                                     "that are not all numbers") from None
        if len(vals) < 2 or not all(math.isfinite(v) for v in vals):
            raise GeneratorTableError(f"{path}:{ln}: expected two finite numbers 'rpm torque_Nm', got {len(vals)} number(s)"
                                     + ("" if len(vals) < 2 else " not all finite"))
        if rpm and vals[0] <= rpm[-1]:
            raise GeneratorTableError(f"{path}:{ln}: rpm must increase, but {vals[0]:g} follows {rpm[-1]:g}")
        rpm.append(vals[0])
        trq.append(vals[1])
    if len(rpm) < 2:
        raise GeneratorTableError(f"{path}: needs a title line and at least 2 'rpm torque' rows, found {len(rpm)}")
    try:
        return TableGeneratorParams(np.array(rpm) * (math.pi / 30.0), np.array(trq))
    except ModelError as e:
        raise GeneratorTableError(f"{path}: {e}") from None
