"""The recipe of docs/architecture.md, "Recipe: add a model", followed for a toy wake model with a
parameter of its own, and for a toy of every other kind at once.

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

import pytest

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
COMPONENT = Component("wake_model", NAME, CODE, "a constant deficit", FIELDS)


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
                       timeout=1500)
    assert r.returncode == 0, r.stderr[-2000:]
    assert str(tmp_path) in r.stdout.strip().splitlines()[-2]  # the copy ran, not the installed package
    got = json.loads(r.stdout.strip().splitlines()[-1])
    assert got["code"] == 2 and got["finite"]
    assert got["choices"] == ["parabolic", "none", "toy"] and "'toy' (a constant deficit)" in got["help"]
    assert got["wake"] == [0.3] * 20 and got["later"] == [0.1] * 2
    assert got["refused"] == ("wake.toy_deficit: applies only with wake_model 'toy' (wake_model is 'parabolic'); "
                              "remove it or choose that model")


# one toy of every kind that had none: each is one new file (below) and one line in the registry's list
TOY_SPEED = '''"""Toy rotor speed: the rotor held at a set speed, whatever the wind."""
from numba import njit

from furl_twin.fields import make
from furl_twin.model import params as P
from furl_twin.model.component import Component
from furl_twin.model.tables import AIND, CQ, CT, lookup

NAME, CODE = "toy_speed", 2
FIELDS = (make("toy_omega", "rotor", "rad/s", "rotor_model 'toy_speed': the rotor's speed.", 20.0, lo=0.0, hi=200.0),)
OMEGA = P.ROTOR_MODEL_ARGS
COMPONENT = Component("rotor_model", NAME, CODE, "the rotor at a set speed", FIELDS)


@njit(cache=True, fastmath=True, error_model="numpy")
def aligned_loads(speed, v_axial, cos_err, omega, radius, p, gen_torque, T, t0, dt, n):
    lam = p[OMEGA] * radius / max(abs(v_axial), 0.1)
    q = 0.5 * p[P.RHO] * 3.141592653589793 * radius * radius * v_axial * v_axial
    return q * lookup(T, CT, t0, dt, n, lam), q * radius * lookup(T, CQ, t0, dt, n, lam), lookup(T, AIND, t0, dt, n, lam), p[OMEGA], 0.0


@njit(cache=True, fastmath=True, error_model="numpy")
def rotor_speed(p, v_axial, omega, radius):
    return p[OMEGA]


@njit(cache=True, fastmath=True, error_model="numpy")
def speed_rate(p, torque, gen_torque):
    return 0.0


@njit(cache=True, fastmath=True, error_model="numpy")
def disk_tsr(p, omega, vn, radius):
    return p[OMEGA] * radius / vn


@njit(cache=True, fastmath=True, error_model="numpy")
def reaction_torque(gen_torque, torque):
    return torque


@njit(cache=True, fastmath=True, error_model="numpy")
def constrain(x, dx):
    x[4] = dx[5]
'''

TOY_AERO = '''"""Toy rotor aerodynamics: a set thrust along the wind, no torque."""
from numba import njit

from furl_twin.fields import make
from furl_twin.model import params as P
from furl_twin.model.component import Component

NAME, CODE = "toy_aero", 2
FIELDS = (make("toy_thrust", "rotor", "N", "rotor_aero 'toy_aero': the rotor's thrust.", 50.0, lo=0.0, hi=1e4),)
THRUST = P.ROTOR_AERO_ARGS
COMPONENT = Component("rotor_aero", NAME, CODE, "a set thrust", FIELDS)


@njit(cache=True, fastmath=True, error_model="numpy")
def hub_loads(p, T, wnx, wny, wz, speed, ux, uy, v_axial, om, thd, gen, rcx, rcy, ax, ay, az, latx, laty, radius,
              gnx, gny, gnz):
    thrust = p[THRUST]
    fx, fy = thrust * ux, thrust * uy
    return thrust, 0.0, 0.0, om, 0.0, fx, fy, 0.0, rcx * fy - rcy * fx
'''

TOY_BLADES = '''"""Toy blades: the rigid blades' hub loads times a gain (under rotor_aero 'skewed_bem')."""
from numba import njit

from furl_twin.fields import make
from furl_twin.model import params as P
from furl_twin.model.component import Component
from furl_twin.model.rotor import rigid_blades

NAME, CODE = "toy_blades", 2
FIELDS = (make("toy_blade_gain", "rotor", "-", "blade_flap 'toy_blades': gain on the rigid hub loads.", 0.5, lo=0.0, hi=2.0),)
GAIN = P.FLAP_ARGS
COMPONENT = Component("blade_flap", NAME, CODE, "the rigid loads times a gain", FIELDS)


@njit(cache=True, fastmath=True, error_model="numpy")
def blade_loads(p, T, cell, q, radius, sgn, thrust, f1, f2, m1, m2, m1a, m2a, gw, ga, e1, e2, om, yaw_rate, sheared,
                dm1, dm2):
    fx, fy, fz, mx, my, mz = rigid_blades.blade_loads(p, T, cell, q, radius, sgn, thrust, f1, f2, m1, m2, m1a, m2a, gw,
                                                      ga, e1, e2, om, yaw_rate, sheared, dm1, dm2)
    k = p[GAIN]
    return k * fx, k * fy, k * fz, k * mx, k * my, k * mz


@njit(cache=True, fastmath=True, error_model="numpy")
def disk_yaw_rate(thd):
    return thd
'''

TOY_VANE = '''"""Toy vane: no force, a set angle of attack."""
from numba import njit

from furl_twin.fields import make
from furl_twin.model import params as P
from furl_twin.model.component import Component

NAME, CODE = "toy_vane", 1
FIELDS = (make("toy_alpha", "vane", "rad", "vane_model 'toy_vane': the angle of attack it reports.", 0.1, lo=-1.0, hi=1.0),)
ALPHA = P.VANE_ARGS
COMPONENT = Component("vane_model", NAME, CODE, "no force", FIELDS)


@njit(cache=True, fastmath=True, error_model="numpy")
def vane_force(p, T, ux, uy, uz, cx, cy, cz, sx, sy, sz):
    return 0.0, 0.0, 0.0, p[ALPHA]
'''

TOY_GEN = '''"""Toy generator: torque proportional to the rotor speed, with its slope in the physics step's limit."""
from numba import njit

from furl_twin.fields import make
from furl_twin.model import params as P
from furl_twin.model.component import Component

NAME, CODE = "toy_gen", 2
FIELDS = (make("toy_gen_k", "generator", "N·m·s/rad", "generator_model 'toy_gen': torque per rotor speed.", 0.2, lo=0.0, hi=1e4),)
K = P.GEN_ARGS
COMPONENT = Component("generator_model", NAME, CODE, "torque proportional to speed", FIELDS,
                      torque_slope=lambda v, tables: v["toy_gen_k"])


@njit(cache=True, fastmath=True, error_model="numpy")
def generator_torque(p, T, omega):
    return p[K] * omega
'''

TOYS = {"rotor/toy_speed.py": TOY_SPEED, "rotor/toy_aero.py": TOY_AERO, "rotor/toy_blades.py": TOY_BLADES,
        "vane/toy_vane.py": TOY_VANE, "generator/toy_gen.py": TOY_GEN}


@pytest.mark.slow
def test_a_toy_of_every_other_kind_added_by_the_recipe_runs(tmp_path):
    """A rotor-speed, rotor-aerodynamics, blade, vane and generator model, each one new file and one
    line in the registry's list (no other edit), chosen by name in a config and run through Twin: the
    kernel calls each, a model's field is refused under another, and a generator's own torque slope
    sets the physics step's stability limit."""
    pkg = tmp_path / "furl_twin"
    shutil.copytree(REPO / "furl_twin", pkg, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(REPO / "config", tmp_path / "config")
    for rel, text in TOYS.items():
        (pkg / "model" / rel).write_text(text)
        _edit(pkg / "model" / "registry.py", '    "wake.parabolic",\n',
              f'    "{rel[:-3].replace("/", ".")}",\n    "wake.parabolic",\n')
    script = textwrap.dedent(f"""
        import json
        import numpy as np
        import furl_twin
        from furl_twin.errors import ConfigError
        from furl_twin.io.config import load_config
        from furl_twin.sim.twin import OUT_NAMES, Twin
        cfg = {str(tmp_path / "config" / "paper.yaml")!r}
        col = lambda out, name: out.data[:, 0, OUT_NAMES.index(name)].tolist()
        wind = np.full((20, 1, 2), [8.0, 0.0])
        got = {{}}
        tw = Twin(load_config(cfg, rotor_model="toy_speed", toy_omega=25.0, vane_model="toy_vane", toy_alpha=0.2))
        out = tw.advance(wind, 0.05)
        got["speed"], got["alpha"] = col(out, "rotor_speed"), col(out, "vane_alpha")
        tw = Twin(load_config(cfg, rotor_aero="toy_aero", toy_thrust=40.0))
        got["thrust"] = col(tw.advance(wind, 0.05), "thrust")
        spec = load_config(cfg, rotor_model="free_speed", J_rot=0.5, rpm0=200.0, generator_model="toy_gen", toy_gen_k=0.3)
        out = Twin(spec).advance(wind, 0.05)
        got["gen"], got["omega"] = col(out, "generator_torque"), col(out, "rotor_speed")
        got["dt"] = Twin(spec).dt
        got["dt_steep"] = Twin(spec.with_values(toy_gen_k=200.0)).dt
        skew = load_config(cfg, rotor_aero="skewed_bem")
        x = np.array([[0.3, 0.1, 0.0, 0.0, 0.0, 0.0]])
        w = np.array([[9.0, 2.0, 0.0]])
        rigid = Twin(skew).loads(x, w)
        toy = Twin(skew.with_values(blade_flap="toy_blades", toy_blade_gain=0.5)).loads(x, w)
        got["force"] = [float(rigid["force_y"][0]), float(toy["force_y"][0])]
        try:
            load_config(cfg, toy_thrust=40.0)
            got["refused"] = ""
        except ConfigError as e:
            got["refused"] = str(e)
        got["finite"] = bool(np.all(np.isfinite(out.data)))
        print(furl_twin.__file__)
        print(json.dumps(got))
    """)
    env = {**os.environ, "PYTHONPATH": str(tmp_path), "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    r = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True,
                       timeout=1500)
    assert r.returncode == 0, r.stderr[-3000:]
    assert str(tmp_path) in r.stdout.strip().splitlines()[-2]
    got = json.loads(r.stdout.strip().splitlines()[-1])
    assert got["finite"]
    assert got["speed"] == [25.0] * 20 and got["alpha"] == [0.2] * 20
    assert got["thrust"] == [40.0] * 20
    assert got["gen"] == [0.3 * w for w in got["omega"]] and got["omega"][-1] != got["omega"][0]
    # the generator's torque slope against J_rot: RK4's limit 2.785·J/k with a margin of a half
    assert got["dt_steep"] < got["dt"] and got["dt_steep"] <= 0.5 * 2.785 * 0.5 / 200.0
    assert got["force"][1] == pytest.approx(0.5 * got["force"][0], rel=1e-12) and got["force"][0] != 0.0
    assert got["refused"] == ("rotor.toy_thrust: applies only with rotor_aero 'toy_aero' (rotor_aero is 'cos2'); "
                              "remove it or choose that model")
