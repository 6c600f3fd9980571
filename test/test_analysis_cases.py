"""Value lists, wind grids and the cases of a study."""
from __future__ import annotations

import numpy as np
import pytest

from furl_twin.analysis import cases as C
from furl_twin.analysis.cases import AnalysisError
from furl_twin.io.config import load_config


def test_ranges_include_the_stop():
    assert C.parse_range("7:14:1", "v").tolist() == [7, 8, 9, 10, 11, 12, 13, 14]
    assert C.parse_range("-0.13:0.05:0.03", "v").tolist() == [-0.13, -0.1, -0.07, -0.04, -0.01, 0.02, 0.05]
    assert C.parse_range("1, 2.5 ,3", "v").tolist() == [1.0, 2.5, 3.0]
    w = C.parse_wind(None)
    assert w.size == 85 and w[0] == 4.0 and w[-1] == 25.0 and np.allclose(np.diff(w), 0.25)
    assert C.parse_wind("4:5:0.3").tolist() == [4.0, 4.3, 4.6, 4.9]


@pytest.mark.parametrize("text", ["", "a,b", "1:2", "1:2:0", "3:1:1", "1:2:-1", "nan,1", "1:inf:1"])
def test_bad_ranges(text):
    with pytest.raises(AnalysisError):
        C.parse_range(text, "--values")


@pytest.mark.parametrize("text", ["4,5,6", "-1:5:1", "4:4:1", "4:100:1"])
def test_bad_wind(text):
    with pytest.raises(AnalysisError, match="--wind"):
        C.parse_wind(text)


def test_cases_share_a_spec_unless_the_tables_change(paper_spec):
    spec = paper_spec
    live = C.make_cases(spec, "MT", [8.0, 9.0])
    assert all(c.spec is spec for c in live) and live[0].overrides == {"MT": 8.0}
    built = []
    table = C.make_cases(spec, "vane_cl_alpha", [2.5, 3.5], lambda ch: built.append(ch) or load_config(None, **ch))
    assert built == [{"vane_cl_alpha": 2.5}, {"vane_cl_alpha": 3.5}]
    assert table[0].spec is not table[1].spec and table[0].overrides == {}
    assert not np.array_equal(table[0].spec.vane_cl, table[1].spec.vane_cl)
    assert len(C.group_by_spec(live + table)) == 3
    with pytest.raises(AnalysisError, match="config file"):
        C.make_cases(spec, "vane_cl_alpha", [2.5])
    with pytest.raises(AnalysisError, match="n_blades"):
        C.make_cases(spec, "n_blades", [2.5], lambda ch: spec)
    with pytest.raises(AnalysisError, match="parametrization"):
        C.make_cases(spec, "hinge_x", [0.1])


def test_common_dt_is_the_smallest_of_the_study(paper_spec):
    cs = C.make_cases(paper_spec, "k_upper", [2.0e4, 2.0e6])
    dt = C.common_dt(cs)
    assert dt < paper_spec.values["dt"]
