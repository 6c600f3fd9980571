"""The recipe of docs/architecture.md, "Recipe: add a vane, wake, rotor-aerodynamics or generator model",
followed for a toy wake model.

The test copies the package, makes exactly the recipe's edits (a new component file, one line in
the registry, the schema choice, one dispatch branch in the kernel) and runs a twin with the new
model in a fresh interpreter: the vane sees the toy's constant deficit, the registry knows it.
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

from furl_twin.model.component import Component

NAME = "toy"
CODE = 2
FIELDS = ()
COMPONENT = Component("wake_model", NAME, CODE, "a quarter of the wind taken away", FIELDS, ("wake_deficit",))


@njit(cache=True, fastmath=True, error_model="numpy")
def deficit(vx, vy, vz, rcx, rcy, rcz, lat_x, lat_y, ux, uy, radius, a_ind, depth, width):
    """A quarter of the wind taken away at the vane."""
    return 0.25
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
    _edit(pkg / "model" / "registry.py", "    wake_none.COMPONENT,\n", "    wake_none.COMPONENT,\n    toy.COMPONENT,\n")
    _edit(pkg / "model" / "registry.py", "from furl_twin.model.wake import none as wake_none, parabolic\n",
          "from furl_twin.model.wake import none as wake_none, parabolic, toy\n")
    # 3. the kernel's dispatch branch
    _edit(pkg / "model" / "dynamics" / "lagrange.py", "from furl_twin.model.wake import parabolic\n",
          "from furl_twin.model.wake import parabolic, toy\n")
    _edit(pkg / "model" / "dynamics" / "lagrange.py", "    else:  # wake_model 'none' (furl_twin.model.wake.none)\n",
          "    elif p[P.WAKE_MODEL] == toy.CODE:\n"
          "        b = toy.deficit(vx, vy, vz, rcx, rcy, rcz, latx, laty, ux, uy, radius, a_ind,\n"
          "                        p[P.WAKE_DEPTH], p[P.WAKE_WIDTH])\n"
          "    else:  # wake_model 'none' (furl_twin.model.wake.none)\n")
    script = textwrap.dedent(f"""
        import json
        import numpy as np
        from furl_twin.io.config import load_config
        from furl_twin.model import registry
        from furl_twin.sim.twin import OUT_NAMES, Twin
        twin = Twin(load_config({str(tmp_path / "config" / "paper.yaml")!r}, wake_model="toy"))
        out = twin.advance(np.full((20, 1, 2), [8.0, 0.0]), 0.05)
        wake = out.data[:, 0, OUT_NAMES.index("wake_deficit")]
        import furl_twin
        print(furl_twin.__file__)
        print(json.dumps({{"wake": wake.tolist(), "code": registry.code("wake_model", "toy"),
                          "furl_finite": bool(np.all(np.isfinite(out.data)))}}))
    """)
    env = {**os.environ, "PYTHONPATH": str(tmp_path), "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    r = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True,
                       timeout=540)
    assert r.returncode == 0, r.stderr[-2000:]
    assert str(tmp_path) in r.stdout.strip().splitlines()[-2]  # the copy ran, not the installed package
    got = json.loads(r.stdout.strip().splitlines()[-1])
    assert got["code"] == 2 and got["furl_finite"]
    assert got["wake"] == [0.25] * 20
