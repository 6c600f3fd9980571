"""The wind kinds declared once (`furl_twin.wind.spec.KINDS`): the parser, the help, the docs and
the node's description come from it; today's specs parse as before; turbine-derived defaults."""
import json

import numpy as np
import pytest
from paths import REPO, WIND_SPECS

from furl_twin.errors import WindError
from furl_twin.wind.spec import (KINDS, SPEC_SUMMARY, TURBINE_KEYS, WIND_SPEC_HELP, Arg, WindKind,
                                    parse_wind_spec, spec_help, spec_markdown, turbine_defaults)
from furl_twin.wind import ExtremeOperatingGust, Tabulated, iec_v_gust

RECORD = json.loads((WIND_SPECS / "before_issue11.json").read_text())
with np.load(WIND_SPECS / "before_issue11_velocity.npz") as _samples:
    T = _samples["t_s"]
    SAMPLED = {str(s): (v, v2) for s, v, v2 in zip(_samples["spec"], _samples["velocity_mps"],
                                                    _samples["variant2_velocity_mps"])}
# The record's samples were made on one CPU; numpy's SIMD sin/cos/exp (and the turbulence's sums of them)
# differ in the last bit from one CPU to another: 2 ulp of a 10-22 m/s wind (3.6e-15 m/s) seen between
# numpy's AVX-512 and AVX2 kernels. 1e-12 m/s is 300 times that, and a million times below any real
# change (another seed, spectrum, step or gust shape moves the samples by 1e-3 m/s or more).
VELOCITY_ATOL_MPS = 1e-12


def _assert_sampled(got, want, what):
    np.testing.assert_allclose(got, want, rtol=0.0, atol=VELOCITY_ATOL_MPS, err_msg=what)


@pytest.mark.records
@pytest.mark.parametrize("spec", sorted(RECORD["accepted"]))
def test_accepted_specs_parse_to_the_same_source(spec):
    """Every spec recorded before the table parses to the same type, description and samples."""
    src = parse_wind_spec(spec, variant_offset_s=3.0)
    want = RECORD["accepted"][spec]
    assert (type(src).__name__, src.describe(), src.duration) == (want["type"], want["describe"], want["duration"])
    _assert_sampled(src.velocity(T), SAMPLED[spec][0], spec)
    _assert_sampled(src.variant(2).velocity(T), SAMPLED[spec][1], f"{spec}: variant 2")


@pytest.mark.parametrize("spec", sorted(RECORD["refused"]))
def test_refused_specs_give_the_same_one_line_message(spec):
    with pytest.raises(WindError) as e:
        parse_wind_spec(spec)
    assert str(e.value) == RECORD["refused"][spec] and "\n" not in str(e.value)


def _step(a, ctx):
    """The toy kind's constructor: V1 until T_S, then V2 (a two-row table held at its end)."""
    lo = min(float(a["T_S"]), 0.0)
    return Tabulated([lo - 1.0, float(a["T_S"]), float(a["T_S"]) + 1e-9],
                     [float(a["V1"]), float(a["V1"]), float(a["V2"])], [0.0, 0.0, 0.0], label="step")


TOY = WindKind("step", (Arg("V1", "m/s", text="speed before T_S"), Arg("V2", "m/s", text="speed after")),
               (Arg("T_S", "s", 10.0, "when it steps"),), help="a step in speed", example="step:5,9", build=_step)


def test_a_new_kind_is_one_declaration():
    """The recipe of docs/architecture.md: a WindKind in the table gives its grammar, help and docs."""
    kinds = {**KINDS, "step": TOY}
    src = parse_wind_spec("step:5,9,20", kinds=kinds)
    np.testing.assert_allclose(src.speed_direction([0.0, 19.0, 21.0])[0], [5.0, 5.0, 9.0])
    assert parse_wind_spec("STEP: 5 , 9", kinds=kinds).speed_direction(11.0)[0] == pytest.approx(9.0)
    with pytest.raises(WindError, match=r"^wind spec 'step:5': V2 is missing; form step:V1,V2\[,T_S\]$"):
        parse_wind_spec("step:5", kinds=kinds)
    with pytest.raises(WindError, match="unknown option 'x' for step"):
        parse_wind_spec("step:5,9,x=1", kinds=kinds)
    help_text = spec_help(kinds)
    assert "step:V1,V2[,T_S]" in help_text and "a step in speed" in help_text and "step:5,9" in help_text.splitlines()[-1]
    assert "| | `T_S` | s | 10 |" in spec_markdown(kinds)
    with pytest.raises(WindError, match="unknown kind 'step'"):
        parse_wind_spec("step:5,9")  # the shipped table is not changed by a test's own


def _outside(a: Arg):
    """Values just outside the declared range (at an open end, the end itself)."""
    out = []
    if a.lo is not None:
        out.append(a.lo if a.lo_open else a.lo - 1e-6 * max(1.0, abs(a.lo)))
    if a.hi is not None:
        out.append(a.hi if a.hi_open else a.hi + 1e-6 * max(1.0, abs(a.hi)))
    return out


def _with(kind: WindKind, arg: Arg, value) -> str:
    """The kind's example with `arg` set to `value`."""
    fields = kind.example.partition(":")[2].split(",")
    names = [a.name for a in kind.positional + kind.optional]
    if arg in kind.options + kind.common:
        return f"{kind.example},{arg.name}={value!r}"
    i = names.index(arg.name)
    fields += ["0"] * (i + 1 - len(fields))
    fields[i] = repr(value)
    return f"{kind.name}:" + ",".join(fields)


CASES = [(k, a, v) for k in KINDS.values() for a in k.args() for v in _outside(a)]


@pytest.mark.parametrize("kind, arg, value", CASES, ids=[f"{k.name}-{a.name}-{v:g}" for k, a, v in CASES])
def test_declared_bounds_are_the_enforced_ones(kind, arg, value):
    spec = _with(kind, arg, value)
    with pytest.raises(WindError, match=rf"^wind spec '{spec}': {arg.name} must be "):
        parse_wind_spec(spec)


def test_every_kind_parses_its_example_and_is_in_every_help():
    from furl_twin.cli import main as M
    from furl_twin.ros.wind_node import NODE_PARAMS

    for kind in KINDS.values():
        if kind.name != "log":
            parse_wind_spec(kind.example)
        assert kind.usage() + kind.form_tail in WIND_SPEC_HELP
        assert kind.usage(options="...") + kind.form_tail in SPEC_SUMMARY
    assert NODE_PARAMS["spec"].description.startswith(SPEC_SUMMARY)
    parser = M.build_parser()
    sub = next(a for a in parser._actions if a.choices and "run" in a.choices).choices
    for command in ("run", "up", "wind", "sim", "dynamic"):
        wind = next(a for a in sub[command]._actions if "--wind" in a.option_strings)
        assert WIND_SPEC_HELP in wind.help, command


def test_docs_carry_the_generated_table():
    assert spec_markdown() in (REPO / "docs" / "wind_logs.md").read_text()


@pytest.mark.records
def test_gust_defaults_follow_the_turbine(paper_spec, swrt_spec):
    paper = turbine_defaults(paper_spec.values)
    assert paper == {"rotor_diameter_m": 2.2, "hub_height_m": 18.0}  # the former constants: the same samples
    np.testing.assert_array_equal(parse_wind_spec("gust:12", turbine=paper).velocity(T),
                                  parse_wind_spec("gust:12").velocity(T))  # one machine: bit for bit
    for spec in ("gust:12", "gust:12,200", "turbulent:10,0.15,3"):
        src = parse_wind_spec(spec, turbine=paper, variant_offset_s=3.0)
        _assert_sampled(src.velocity(T), SAMPLED[spec][0], spec)
    swrt = turbine_defaults(swrt_spec.values)
    assert swrt == {"rotor_diameter_m": 5.8, "hub_height_m": 34.61888}
    g = parse_wind_spec("gust:12", turbine=swrt)
    assert isinstance(g, ExtremeOperatingGust) and (g.rotor_diameter_m, g.hub_height_m) == (5.8, 34.61888)
    assert g.v_gust_mps == iec_v_gust(12.0, "I", "A", 5.8, 34.61888) != iec_v_gust(12.0)
    assert parse_wind_spec("gust:12,diameter=3,hub=20", turbine=swrt).v_gust_mps == iec_v_gust(12.0, "I", "A", 3.0, 20.0)
    assert parse_wind_spec("turbulent:10,0.15,dt=0.05,window=600", turbine=swrt).hub_height_m == 34.61888
    assert set(TURBINE_KEYS) == {a.turbine for k in KINDS.values() for a in k.args() if a.turbine}


def test_turbine_keys_are_wind_node_parameters():
    from furl_twin.ros.wind_node import NODE_PARAMS

    for key, (unit, default, _) in TURBINE_KEYS.items():
        assert (NODE_PARAMS[key].unit, NODE_PARAMS[key].default) == (unit, default)
