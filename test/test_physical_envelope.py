"""The physical envelope: values the model cannot integrate at the configured step make the twin take a
smaller stable one or are refused with the reason; live changes (`Twin.set_params`) follow the same rule."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from furl_twin.cli.main import main
from furl_twin.errors import ConfigError, ParameterError
from furl_twin.sim.twin import MIN_DT, Twin
from paths import CONFIG, PAPER_CONFIG
HOSTILE = [{"yaw_viscous": 25000.0}, {"furl_viscous": 1e5}, {"yaw_viscous": 1e5, "furl_viscous": 1e4}]


@pytest.fixture(scope="module", params=["paper", "swrt"])
def spec(request):
    """Each shipped turbine: the session's paper_spec and swrt_spec (conftest)."""
    return request.getfixturevalue(f"{request.param}_spec")


def _physical(twin: Twin, out) -> None:
    """Finite, furl within the stops plus 10 deg of penetration, rates bounded."""
    v = twin.values[0]
    assert np.all(np.isfinite(out.data))
    furl = np.degrees(out.furl[:, 0])
    assert furl.min() > v["furl_lower_deg"] - 10.0 and furl.max() < v["furl_upper_deg"] + 10.0
    assert np.abs(out.yaw_rate).max() < 5.0 and np.abs(out.furl_rate).max() < 20.0


def _gusty(n: int, h: float) -> np.ndarray:
    t = np.arange(n) * h
    return np.column_stack([13.0 + 5.0 * np.sin(2 * np.pi * t / 8.0), 3.0 * np.cos(2 * np.pi * t / 11.0)])


@pytest.mark.parametrize("changes", HOSTILE, ids=lambda c: ",".join(f"{k}={v:g}" for k, v in c.items()))
def test_hostile_damping_runs_offline_to_a_physical_result(spec, changes):
    twin = Twin(spec.with_values(**changes))
    assert MIN_DT <= twin.dt < spec.values["dt"]
    _physical(twin, twin.advance(_gusty(400, 0.05), 0.05))


def test_the_unchanged_configs_keep_their_step(spec):
    assert Twin(spec).dt == pytest.approx(min(spec.values["dt"], Twin(spec).stable_dt(spec.values)))
    assert Twin(spec).dt == spec.values["dt"]


@pytest.mark.parametrize("changes,field", [({"furl_viscous": 1e6}, "friction.furl_viscous"),
                                           ({"yaw_viscous": 1e6}, "friction.yaw_viscous")])
def test_beyond_the_smallest_step_is_refused_with_the_reason(changes, field, paper_spec):
    spec = paper_spec
    with pytest.raises(ConfigError, match=rf"^{field}: .* needs a physics step of .* below the smallest the twin integrates") as e:
        Twin(spec.with_values(**changes))
    assert "\n" not in str(e.value)


def test_live_changes_follow_the_same_rule(spec):
    twin = Twin(spec)
    w = _gusty(100, 0.05)
    twin.advance(w, 0.05)
    before = twin.params.copy()
    for changes in HOSTILE:
        need = Twin(spec.with_values(**changes)).dt
        if need < twin.dt:
            with pytest.raises(ParameterError, match="needs a physics step of"):
                twin.set_params(changes)
            np.testing.assert_array_equal(twin.params, before)
        else:
            twin.set_params(changes)
            twin.set_params({k: spec.values[k] for k in changes})
    fine = Twin(spec.with_values(dt=MIN_DT * 2))
    for changes in HOSTILE:  # a twin already running at a small enough step takes them live
        fine.set_params(changes)
        _physical(fine, fine.advance(w[:20], 0.05))


@pytest.mark.parametrize("name", ["", " ", "MT ", "no_such", "dt"])
def test_empty_unknown_and_fixed_names_are_refused(spec, name):
    twin = Twin(spec)
    with pytest.raises(ParameterError):
        twin.set_params({name: 1.0})


def test_random_live_storm_keeps_the_twin_physical(spec):
    """300 random live changes of every live number, hostile values among them: each is taken or refused
    with one line; each interval runs through `guarded_step`, the sim node's step, so every kept
    state is physical and the twin never holds still in repeated rollbacks; the config's values
    bring it back inside the envelope without any."""
    from furl_twin import schema
    from furl_twin.sim.envelope import Envelope
    from furl_twin.sim.runner import guarded_step

    rng = np.random.default_rng(7)
    twin = Twin(spec)
    env = Envelope(twin.values)
    # by name, so that the draw does not follow the reference's order of the fields; a field of a
    # model not chosen would only be refused (test_config_models.py)
    names = sorted(n for n in schema.LIVE_NAMES if schema.BY_NAME[n].kind == "float"
                   and schema.applies(schema.BY_NAME[n], spec.values["parametrization"]) and schema.field_active(spec.values, n))
    taken = refused = 0
    w = _gusty(2, 0.05)
    for _ in range(300):
        f = schema.BY_NAME[str(rng.choice(names))]
        lo = -1e6 if f.lo is None else f.lo
        hi = 1e6 if f.hi is None else f.hi
        value = float(rng.choice([lo, hi, rng.uniform(lo, hi), math.nan, math.inf, -1.0, 1e300, 25000.0, 1e5]))
        try:
            twin.set_params({f.name: value})
            taken += 1
        except ParameterError as e:
            assert "\n" not in str(e)
            refused += 1
        env.refresh(twin.values)
        for wind in w:
            before = twin.x.copy()
            step = guarded_step(twin, env, wind, 0.05)
            assert np.all(env.inside(step.row)) and np.array_equal(step.row[:, :5], twin.x[:, :5])
            assert step.nonfinite.size or not np.array_equal(before, twin.x)  # the twin moves on
    assert taken > 30 and refused > 30
    twin.reset()
    twin.set_params({n: spec.values[n] for n in names})
    env.refresh(twin.values)
    assert np.all(env.inside(twin.advance(_gusty(40, 0.05), 0.05).data))


def test_a_stop_too_soft_for_the_tail_holds_it_at_the_end_of_its_travel(paper_spec):
    """A lower stop softened live until the tail's weight sinks it far past: each step's result
    leaves the envelope, and `guarded_step` keeps the tail at the end of the stop's travel (10° past
    the stop, no rate out of it) while the yaw goes on, instead of holding the whole twin still."""
    from furl_twin.sim.envelope import PENETRATION_DEG, Envelope
    from furl_twin.sim.runner import guarded_step

    twin = Twin(paper_spec)
    twin.set_params({"k_lower": 1.0, "c_lower": 0.0})
    env = Envelope(twin.values)
    outside, yaw = 0, []
    for _ in range(400):
        step = guarded_step(twin, env, np.array([4.0, 1.0]), 0.02)
        outside += step.outside.size
        yaw.append(twin.x[0, 0])
        assert np.all(env.inside(step.row)) and step.nonfinite.size == 0
    end = math.radians(paper_spec.values["furl_lower_deg"] - PENETRATION_DEG)
    assert outside > 100 and twin.x[0, 1] == pytest.approx(end) and twin.x[0, 3] >= 0.0
    assert np.ptp(yaw) > 0.05 and twin.t == pytest.approx(8.0)


def test_a_non_finite_step_keeps_the_state_before_it(paper_spec):
    from furl_twin.sim.envelope import Envelope
    from furl_twin.sim.runner import guarded_step

    twin = Twin(paper_spec)
    env = Envelope(twin.values)
    twin.set_state(furl_rate=1e200)  # its square overflows
    before = twin.x.copy()
    step = guarded_step(twin, env, np.array([10.0, 0.0]), 0.02)
    assert step.outside.tolist() == [0] == step.nonfinite.tolist()
    assert np.array_equal(twin.x, before)
    assert not np.all(np.isfinite(step.stepped))


def test_cli_run_offline_hostile_values(tmp_path, capsys):
    text = PAPER_CONFIG.read_text()
    (tmp_path / "airfoils").symlink_to(CONFIG / "airfoils")
    ok = tmp_path / "yaw.yaml"
    ok.write_text(text.replace("yaw_viscous: 2.0", "yaw_viscous: 25000"))
    assert main(["run", "--config", str(ok), "--wind", "sine:12,3,10", "--duration", "20", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert math.isfinite(s["final"]["yaw_deg"]) and abs(s["final"]["yaw_deg"]) < 360.0
    bad = tmp_path / "furl.yaml"
    bad.write_text(text.replace("furl_viscous: 2.0", "furl_viscous: 1.0e6"))
    assert main(["run", "--config", str(bad), "--duration", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "friction.furl_viscous" in err and "physics step" in err
