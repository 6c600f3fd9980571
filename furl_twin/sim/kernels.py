"""Whether the numba kernels are compiled and cached, and loading them ahead of time.

The first start after an install or an edit of the physics compiles the kernels (about 45 s on a
2-core machine); numba caches them (furl_twin/model/_kernel_cache.py keeps that cache honest), so
later starts only load them (about 1 s). `scripts/setup.sh` and `furl-twin compile` do the
compiling at install time; a start that still has to compile says so (`COMPILE_NOTICE`).
"""
from __future__ import annotations

import time

COMPILE_NOTICE = ("compiling the numba kernels (first start after an install or a physics change: "
                  "about 45 s; cached for later starts)")


def cached() -> bool:
    """True when numba's cache holds machine code of the integrator's entry points for this CPU (an
    index entry with this machine's codegen: another CPU's, or another NUMBA_CPU_NAME's, compiles)."""
    from furl_twin.sim import integrator

    try:
        for d in (integrator.advance_serial, integrator.derivatives):
            magic = d.targetctx.codegen().magic_tuple()
            if not any(key[1] == magic for key in d._cache._cache_file._load_index()):
                return False
        return True
    except Exception:  # another numba version's internals: assume it must compile
        return False


def cache_dir() -> str:
    """The folder numba caches the integrator's machine code in."""
    from furl_twin.sim import integrator

    return str(integrator.advance_serial._cache.cache_path)


def load(spec, batch: bool = True) -> float:
    """Load (or compile) every kernel a twin of `spec` uses: one turbine, and with `batch` the
    threaded batch kernel the sweeps use. Returns the seconds it took."""
    import numpy as np

    from furl_twin.sim.runner import initial_outputs
    from furl_twin.sim.twin import Twin

    t0 = time.perf_counter()
    one = Twin(spec)
    one.warm_up()
    initial_outputs(one, np.array([8.0, 0.0]))  # the sim node's and the runner's first sample
    if batch:
        many = Twin(spec, n=4)
        many.advance(np.zeros((2, 4, 2)), many.dt, parallel=True)
    return time.perf_counter() - t0
