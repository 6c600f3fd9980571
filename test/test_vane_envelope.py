"""The physical envelope includes the vane's aerodynamic damping: a large vane far from the axes on a
light tail gets the smaller step it needs (offline and live), instead of diverging at the configured one."""
from __future__ import annotations

import numpy as np

from furl_twin.sim.twin import Twin

HOSTILE = {"vane_area": 20.0, "dL3": 5.0, "L2": -1.0, "J_ot": 0.0, "furl_preload": 2784.0}


def _gust(n: int = 400) -> np.ndarray:
    t = np.arange(n) * 0.01
    return np.column_stack([13.0 + 6.0 * np.sin(t), 3.0 * np.cos(0.5 * t)])


def test_large_vane_gets_a_smaller_step_and_stays_finite(paper_spec):
    spec = paper_spec
    assert Twin(spec).dt == 0.01
    twin = Twin(spec.with_values(**HOSTILE))
    assert twin.dt < 0.005
    out = twin.advance(_gust(), 0.01)
    assert np.all(np.isfinite(out.data))


def test_the_same_change_live_is_refused_at_the_running_step_or_taken_at_a_small_one(paper_spec):
    """Live, a change that needs a smaller step than the running one is refused (Twin.set_params); a
    twin already at a small enough step takes it and stays finite."""
    from furl_twin.errors import ParameterError

    spec = paper_spec
    twin = Twin(spec)
    try:
        twin.set_params(HOSTILE)
        taken = True
    except ParameterError as e:
        assert "step" in str(e) and "\n" not in str(e)
        taken = False
    small = Twin(spec.with_values(dt=2e-5))
    small.set_params(HOSTILE)
    assert np.all(np.isfinite(small.advance(_gust(100), 0.01).data))
    assert not taken or np.all(np.isfinite(twin.advance(_gust(100), 0.01).data))
