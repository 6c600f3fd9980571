"""The recipe of docs/architecture.md, "Recipe: add a vane, wake, rotor-aerodynamics or generator model",
followed for a toy wake model with a parameter of its own.

The test copies the package, makes exactly the recipe's edits (one new component file, one line in
the registry's list) and runs a twin with the new model in a fresh interpreter: the config knows
the model and its field (help, range, refusal under another model), the vane sees the toy's
deficit, and the kernel reads the field from the model's parameter slots.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap

from paths import REPO

TOY = '''\
"""Toy wake: a constant deficit at the vane, whatever the rotor does."""
from numba import njit

from furl_twin.fields import make
from furl_twin.model import params as P
from furl_twin.model.component import Component

NAME = "toy"
CODE = 2
FIELDS = (make("toy_deficit", "wake", "-", "wake_model 'toy': the deficit the vane sees.", 0.25, lo=0.0, hi=0.95),)
DEFICIT = P.WAKE_ARGS  # where the kernel reads toy_deficit
COMPONENT = Component("wake_model", NAME, CODE, "a constant deficit", FIELDS, ("wake_deficit",))


@njit(cache=True, fastmath=True, error_model="numpy")
def wake_deficit(p, vx, vy, vz, rcx, rcy, rcz, lat_x, lat_y, ux, uy, radius, a_ind):
    """The wake contract: the configured deficit."""
    return p[DEFICIT]
'''


def _edit(path, old, new):
    text = path.read_text()
    assert text.count(old) == 1, f"{path.name}: the recipe's anchor {old!r} is not there once"
    path.write_text(text.replace(old, new))


def test_a_toy_wake_model_added_by_the_recipe_runs(tmp_path):
    pkg = tmp_path / "furl_twin"
    shutil.copytree(REPO / "furl_twin", pkg, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(REPO / "config", tmp_path / "config")  # the copy finds its shipped configs beside it
    # 1. one new file
    (pkg / "model" / "wake" / "toy.py").write_text(TOY)
    # 2. one line where the components are listed
    _edit(pkg / "model" / "registry.py", '    "wake.none",\n', '    "wake.none",\n    "wake.toy",\n')
    script = textwrap.dedent(f"""
        import json
        import numpy as np
        import furl_twin
        from furl_twin import schema
        from furl_twin.errors import ConfigError
        from furl_twin.io.config import load_config
        from furl_twin.model import registry
        from furl_twin.sim.twin import OUT_NAMES, Twin
        cfg = {str(tmp_path / "config" / "paper.yaml")!r}
        twin = Twin(load_config(cfg, wake_model="toy", toy_deficit=0.3))
        out = twin.advance(np.full((20, 1, 2), [8.0, 0.0]), 0.05)
        wake = out.data[:, 0, OUT_NAMES.index("wake_deficit")]
        twin.set_params({{"toy_deficit": 0.1}})
        later = twin.advance(np.full((2, 1, 2), [8.0, 0.0]), 0.05).data[:, 0, OUT_NAMES.index("wake_deficit")]
        try:
            load_config(cfg, toy_deficit=0.3)
            refused = ""
        except ConfigError as e:
            refused = str(e)
        print(furl_twin.__file__)
        print(json.dumps({{"wake": wake.tolist(), "later": later.tolist(), "code": registry.code("wake_model", "toy"),
                          "choices": list(schema.BY_NAME["wake_model"].choices),
                          "help": schema.BY_NAME["wake_model"].description, "refused": refused,
                          "finite": bool(np.all(np.isfinite(out.data)))}}))
    """)
    env = {**os.environ, "PYTHONPATH": str(tmp_path), "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    r = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True,
                       timeout=540)
    assert r.returncode == 0, r.stderr[-2000:]
    assert str(tmp_path) in r.stdout.strip().splitlines()[-2]  # the copy ran, not the installed package
    got = json.loads(r.stdout.strip().splitlines()[-1])
    assert got["code"] == 2 and got["finite"]
    assert got["choices"] == ["parabolic", "none", "toy"] and "'toy' (a constant deficit)" in got["help"]
    assert got["wake"] == [0.3] * 20 and got["later"] == [0.1] * 2
    assert got["refused"] == ("wake.toy_deficit: applies only with wake_model 'toy' (wake_model is 'parabolic'); "
                              "remove it or choose that model")
