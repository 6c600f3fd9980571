"""A model's own fields are refused while another model is chosen: in a file, as an override, as a
live change and as a ROS parameter; switching the model itself stays possible."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from furl_twin import schema
from furl_twin.errors import ConfigError, ParameterError
from furl_twin.io.config import load_config
from furl_twin.model import registry
from furl_twin.sim.twin import Twin

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "config" / "paper.yaml"
SWRT = ROOT / "config" / "swrt.yaml"


def _copy(tmp_path: Path, src: Path, old: str, new: str) -> Path:
    text = src.read_text()
    assert old in text
    p = tmp_path / src.name
    p.write_text(text.replace(old, new, 1))
    for d in ("airfoils", "swrt"):
        (tmp_path / d).symlink_to(ROOT / "config" / d)
    return p


@pytest.mark.parametrize("src,old,new,msg", [
    (PAPER, "    wake_model: parabolic", "    wake_model: none",
     r"^wake\.wake_depth: applies only with wake_model 'parabolic' \(wake_model is 'none'\); remove it or choose that model$"),
    (PAPER, "    rotor_model: fixed_tsr", "    rotor_model: free_speed", r"^rotor\.tsr: applies only with rotor_model 'fixed_tsr'"),
    (PAPER, "    thrust_scale: 1.0", "    thrust_scale: 1.0\n    blade_flap: spring_hinge",
     r"^rotor\.blade_flap: applies only with rotor_aero 'skewed_bem' \(rotor_aero is 'cos2'\)"),
    (SWRT, "    thrust_scale: 1.0", "    thrust_scale: 1.0\n    a_shift: 0.1", r"^rotor\.a_shift: applies only with rotor_aero 'cos2'"),
    (SWRT, "    blade_flap: spring_hinge", "    blade_flap: rigid", r"^rotor\.blade_flap_inertia: applies only with blade_flap 'spring_hinge'"),
    (SWRT, "    generator_model: table", "    generator_model: none", r"^generator\.generator_table: applies only with generator_model 'table'"),
])
def test_a_file_with_another_models_field_is_refused(tmp_path, src, old, new, msg):
    with pytest.raises(ConfigError, match=msg):
        load_config(_copy(tmp_path, src, old, new))


def test_the_shipped_configs_set_only_fields_of_their_models(paper_spec, swrt_spec):
    for v in (paper_spec.values, swrt_spec.values):
        for name, owners in registry.OWNERS.items():
            assert schema.field_active(v, name) == any(v[c] == m and schema.field_active(v, c) for c, m in owners)


def test_an_override_may_switch_the_model_but_not_set_an_unchosen_models_field(swrt_spec):
    rigid = load_config(SWRT, blade_flap="rigid")  # the file's flap fields no longer apply: kept, unused
    assert rigid.values["blade_flap"] == "rigid"
    with pytest.raises(ConfigError, match=r"rotor\.blade_flap_inertia: applies only with blade_flap 'spring_hinge'"):
        load_config(SWRT, blade_flap="rigid", blade_flap_inertia=30.0)
    with pytest.raises(ConfigError, match=r"wake\.wake_width: applies only with wake_model 'parabolic'"):
        load_config(PAPER, wake_model="none", wake_width=1.5)
    assert swrt_spec.with_values(blade_flap="rigid").values["blade_flap"] == "rigid"
    with pytest.raises(ConfigError, match=r"rotor\.a_shift: applies only with rotor_aero 'cos2'"):
        swrt_spec.with_values(a_shift=0.2)


def test_a_live_change_of_an_unchosen_models_field_is_refused_and_nothing_changes(swrt_spec):
    twin = Twin(swrt_spec)
    before = twin.params.copy()
    with pytest.raises(ParameterError, match=r"rotor\.a_shift: applies only with rotor_aero 'cos2'"):
        twin.set_params({"a_shift": 0.2})
    with pytest.raises(ParameterError, match=r"wake\.wake_depth: applies only with wake_model 'parabolic'"):
        twin.set_params({"MT": 80.0, "wake_depth": 0.5})
    assert (twin.params == before).all() and twin.values[0]["MT"] == 86.8
    twin.set_params({"blade_flap_inertia": 30.0})  # a field of the chosen model: taken
    assert twin.values[0]["blade_flap_inertia"] == 30.0


def test_ros_parameters_follow_the_same_rule():
    from furl_twin.ros.params import initial_values

    v, _ = initial_values(str(SWRT), {"blade_flap": "rigid"})
    assert v["blade_flap"] == "rigid"
    with pytest.raises(ConfigError, match=r"wake\.wake_depth: applies only with wake_model 'parabolic'"):
        initial_values(str(SWRT), {"wake_depth": 0.5})


def test_the_cli_says_it_in_one_line_with_exit_2(tmp_path):
    p = _copy(tmp_path, SWRT, "    thrust_scale: 1.0", "    thrust_scale: 1.0\n    a_shift: 0.1")
    r = subprocess.run([sys.executable, "-m", "furl_twin", "run", "--config", str(p), "--wind", "constant:8", "--duration", "1"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines()[-1].endswith("rotor.a_shift: applies only with rotor_aero 'cos2' "
                                                      "(rotor_aero is 'skewed_bem'); remove it or choose that model")


def test_the_config_reference_says_which_model_a_field_belongs_to():
    from furl_twin.cli.cmd_config_docs import render

    text = render()
    assert "| `wake_depth` |" in text and "(only with wake_model `parabolic`)" in text
    assert "(only with blade_flap `spring_hinge`)" in text
