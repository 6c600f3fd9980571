"""config/paper.yaml reproduces the paper's headline steady-state results (MODEL_NOTES.md)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from furl_twin.sim.twin import Twin

WINDS = np.arange(8.0, 17.01, 0.25)


def _staircase(spec, mt: float):
    """Wind stepped up then down, 60 s a step, each from the previous state (the paper's procedure)."""
    tw = Twin(spec.with_values(MT=mt))
    rows = {}
    for branch, seq in (("up", WINDS), ("down", WINDS[::-1])):
        r = []
        for v in seq:
            o = tw.advance(np.tile([v, 0.0], (6000, 1)), 0.01)
            r.append((v, math.degrees(o.yaw_error[-1, 0]), math.degrees(o.furl[-1, 0])))
        rows[branch] = np.array(r)
    return rows


def _thresholds(rows, thr=10.0):
    up, down = rows["up"], rows["down"][::-1]
    rest = up[0, 2]
    return up[np.argmax(up[:, 2] > rest + thr), 0], down[np.argmax(down[:, 2] > rest + thr), 0]


@pytest.fixture(scope="module")
def mt8(paper_spec):
    return _staircase(paper_spec, 8.0)


def test_onset_and_return_at_8kg(mt8):
    v_enter, v_exit = _thresholds(mt8)
    assert 10.25 <= v_enter <= 11.25  # paper: ~10.5
    assert 9.25 <= v_exit <= 10.0  # paper: ~9.5
    assert 0.75 <= v_enter - v_exit <= 2.0  # paper: 1-1.8


def test_yaw_jumps_then_creeps_to_the_stop(mt8):
    up = mt8["up"]
    v_enter, _ = _thresholds(mt8)
    i = int(np.searchsorted(up[:, 0], v_enter))
    assert up[i, 1] < -40.0  # a jump of the misalignment to ~45 deg or more
    assert -75.0 < up[-1, 1] < -62.0  # then the stop at ~68 deg


def test_design_point_onset(paper_spec):
    v_enter, v_exit = _thresholds(_staircase(paper_spec, 13.0))
    assert 13.25 <= v_enter <= 14.5  # paper: ~14
    assert v_exit < v_enter
