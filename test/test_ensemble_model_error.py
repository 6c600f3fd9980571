"""The ensemble's learned model-error term (analysis.model_error): learned, saved, loaded, applied, refused."""
from __future__ import annotations

import json

import numpy as np
import pytest

from furl_twin.analysis import ensemble as E
from furl_twin.analysis.model_error import ModelError, learn
from furl_twin.analysis.trace import CompareError, MeasuredTrace
from furl_twin.cli.main import main
from furl_twin.io.config import load_config
from furl_twin.wind.spec import parse_wind_spec
from paths import PAPER_CONFIG
from test_compare_ensemble import turbulent_bag  # noqa: F401  (the module's fixture)

PAPER = str(PAPER_CONFIG)
TERM = ModelError(2.0, 0.5, 1.5, 2.0, 1.0, learned_from="test")


def test_the_twin_learns_no_error_against_its_own_run_and_some_in_another_wind(turbulent_bag):  # noqa: F811
    m, spec = MeasuredTrace.from_bag(turbulent_bag), load_config(PAPER)
    own = learn(m, spec, None)  # the bag's own /wind: the twin replays its own run
    assert own.furl_furled_rms_deg < 1e-3 and own.yaw_rms_deg < 1e-3
    other = learn(m, spec, parse_wind_spec("turbulent:11,0.18,4"), until_s=30.0)
    assert other.furl_furled_rms_deg > 0.5 and other.yaw_rms_deg > 0.5 and other.furl_tau_s > 0.0
    late = learn(m, spec, parse_wind_spec("turbulent:11,0.18,4"), from_s=30.0)
    assert late != other and late.yaw_rms_deg > 0.5
    with pytest.raises(CompareError, match="fewer than the 200"):
        learn(m, spec, None, from_s=20.0, until_s=21.0)


@pytest.mark.slow
def test_the_term_widens_the_band_reproducibly_and_its_size_is_the_learned_one(turbulent_bag):  # noqa: F811
    m, spec = MeasuredTrace.from_bag(turbulent_bag), load_config(PAPER)
    plain = E.ensemble(m, spec, 8)
    a = E.ensemble(m, spec, 8, model_error=TERM)
    b = E.ensemble(m, spec, 8, model_error=TERM)
    assert np.array_equal(a.members["furl"], b.members["furl"])
    assert a.summary["model_error"]["yaw_rms_deg"] == 1.5 and plain.summary["model_error"] is None
    dy = np.degrees(a.members["yaw"] - plain.members["yaw"])
    assert np.std(dy) == pytest.approx(1.5, rel=0.25)  # the learned RMS, zero mean
    assert abs(dy.mean()) < 0.5 and not np.allclose(dy[0], dy[1])
    assert a.summary["yaw"]["mean_band_width_deg"] > plain.summary["yaw"]["mean_band_width_deg"]
    furled = E.furled_mask(plain.members["furl"], spec)
    df = np.degrees(a.members["furl"] - plain.members["furl"])
    assert np.std(df[furled]) > 2.0 * np.std(df[~furled])  # furled 2°, on the stop 0.5°


@pytest.mark.slow
def test_compare_learns_a_term_and_an_ensemble_uses_it(turbulent_bag, tmp_path, capsys):  # noqa: F811
    term = tmp_path / "err.json"
    assert main(["compare", str(turbulent_bag), "--config", PAPER, "--wind", "turbulent:11,0.18,4", "--learn-model-error",
                 str(term), "--learn-until", "40", "--out", str(tmp_path / "l"), "--no-rrd", "--no-bag", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)["learned_model_error"]
    assert ModelError.load(term).as_dict() == {k: v for k, v in got.items() if k != "file"}
    assert "before 40 s" in got["learned_from"]
    assert main(["compare", str(turbulent_bag), "--config", PAPER, "--ensemble", "3", "--model-error", str(term),
                 "--out", str(tmp_path / "e"), "--no-rrd", "--no-bag", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["ensemble"]["model_error"]["yaw_rms_deg"] == got["yaw_rms_deg"]
    assert "the model-error term learned from " + got["learned_from"] in (tmp_path / "e" / "report.md").read_text()


@pytest.mark.parametrize("content, args, why", [
    ("{not json", ("--ensemble", "3"), "not a readable JSON file"),
    ('{"furl_furled_rms_deg": 1, "furl_on_stop_rms_deg": 1, "yaw_rms_deg": -1, "furl_tau_s": 1, "yaw_tau_s": 1}',
     ("--ensemble", "3"), "yaw_rms_deg must be a finite number >= 0"),
    ('{"furl_furled_rms_deg": 1, "furl_on_stop_rms_deg": 1, "yaw_rms_deg": 1, "furl_tau_s": 0, "yaw_tau_s": 1}',
     ("--ensemble", "3"), "furl_tau_s must be a finite number > 0"),
    ("{}", (), "give --ensemble N too"),
    (" " * 70_000, ("--ensemble", "3"), "more than the 65536 a term file can be"),
])
def test_bad_model_error_files_and_combinations_are_one_line_exit_2(turbulent_bag, tmp_path, capsys, content, args,  # noqa: F811
                                                                    why):
    f = tmp_path / "e.json"
    f.write_text(content)
    assert main(["compare", str(turbulent_bag), "--config", PAPER, "--out", str(tmp_path / "o"), "--model-error", str(f),
                 *args]) == 2
    err = capsys.readouterr().err.strip()
    assert why in err and len(err.splitlines()) == 1 and "Traceback" not in err


@pytest.mark.parametrize("args, why", [(("--learn-model-error", "x.json"), "give it with --wind SPEC"),
                                       (("--learn-until", "5"), "applies only with --learn-model-error"),
                                       (("--learn-from", "5"), "--learn-from: applies only with --learn-model-error"),
                                       (("--model-uncertainty", "prior"), "give --ensemble N too")])
def test_learning_options_without_their_partners_are_refused(turbulent_bag, tmp_path, capsys, args, why):  # noqa: F811
    assert main(["compare", str(turbulent_bag), "--config", PAPER, "--out", str(tmp_path / "o"), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert why in err and len(err.splitlines()) == 1


def test_a_learned_term_is_not_written_over_an_existing_file(turbulent_bag, tmp_path, capsys):  # noqa: F811
    f = tmp_path / "err.json"
    f.write_text("keep")
    assert main(["compare", str(turbulent_bag), "--config", PAPER, "--wind", "constant:10", "--learn-model-error", str(f),
                 "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert "--learn-model-error" in err and len(err.splitlines()) == 1 and f.read_text() == "keep"


def test_the_shipped_ff16a_term_loads_and_is_the_documented_one():
    from paths import REPO

    term = ModelError.load(REPO / "reference" / "swrt" / "openfast_v5_fullfield" / "model_error_ff16a_first_half.json")
    assert "before 62.5 s" in term.learned_from
    got = (term.furl_furled_rms_deg, term.furl_on_stop_rms_deg, term.yaw_rms_deg, term.furl_tau_s, term.yaw_tau_s)
    assert got == pytest.approx((1.57, 0.45, 1.08, 2.51, 2.12), abs=0.006)  # docs/compare.md
