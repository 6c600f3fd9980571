"""Generator torque–speed table: the SWRT spd_trq.dat, interpolation, ends, power, errors."""
import math

import numpy as np
import pytest

from furl_twin.errors import FurlTwinError, ModelError
from furl_twin.io.generator_table import GeneratorTableError, read_speed_torque_table
from furl_twin.model.generator import none as gen_none
from furl_twin.model.generator import table as gen_table
from furl_twin.model.generator.table import TableGeneratorParams
from paths import SWRT

SPD_TRQ = SWRT / "SWRT_YFree_VS_EDG01" / "spd_trq.dat"
RPM = math.pi / 30.0


def test_swrt_table_reads_and_interpolates():
    p = read_speed_torque_table(SPD_TRQ)
    assert p.speed.size == 53 and p.speed.dtype == np.float64 and p.speed.flags.c_contiguous
    assert p.speed[-2] == pytest.approx(504.75 * RPM) and p.speed[-1] == pytest.approx(1000 * RPM)
    speed, torque = p.arrays()
    q, pw = gen_table.outputs(225.0 * RPM, speed, torque)
    assert q == pytest.approx(0.5 * (239.8 + 254.5))
    assert pw == pytest.approx(q * 225.0 * RPM)  # the shaft power
    assert gen_table.outputs(330.0 * RPM, speed, torque)[0] == pytest.approx(326.2)  # peak
    assert gen_table.outputs(45.0 * RPM, speed, torque)[0] == pytest.approx(0.5 * 4.17)
    assert gen_table.outputs(600.0 * RPM, speed, torque)[0] == 0.0  # past the runaway point
    assert gen_table.outputs(-5.0, speed, torque) == (0.0, 0.0)


def test_ends_and_motoring():
    p = TableGeneratorParams(np.array([10.0, 20.0, 30.0]), np.array([5.0, 10.0, -4.0]))
    s, t = p.arrays()
    assert gen_table.outputs(9.99, s, t) == (0.0, 0.0)  # zero below the first point
    assert gen_table.outputs(10.0, s, t)[0] == pytest.approx(5.0)
    assert gen_table.outputs(15.0, s, t)[0] == pytest.approx(7.5)
    assert gen_table.outputs(45.0, s, t)[0] == pytest.approx(-4.0)  # held above the last point
    q, pw = gen_table.outputs(30.0, s, t)
    assert q < 0.0 and pw == pytest.approx(q * 30.0)  # motoring: negative torque, negative power
    assert gen_table.NAME == "table" and gen_none.NAME == "none"


def test_bad_parameters():
    with pytest.raises(ModelError, match="increase strictly"):
        TableGeneratorParams(np.array([0.0, 2.0, 1.0]), np.zeros(3))


@pytest.mark.parametrize("body, match", [
    ("title\n0 0\n10 5\n5 7\n", "rpm must increase, but 5 follows 10"),
    ("title\n0 0\n10 x\n", "expected 'rpm torque_Nm' numbers"),
    ("title\n0 0\n10\n", "expected two finite numbers"),
    ("title\n0 0\n", "at least 2"),
    ("title\n-10 0\n10 3\n", "start at >= 0"),
])
def test_bad_table_files_give_one_line_errors(tmp_path, body, match):
    f = tmp_path / "spd_trq.dat"
    f.write_text(body)
    with pytest.raises(GeneratorTableError, match=match) as e:
        read_speed_torque_table(f)
    assert isinstance(e.value, FurlTwinError) and "\n" not in str(e.value) and str(f) in str(e.value)


def test_missing_table(tmp_path):
    with pytest.raises(GeneratorTableError, match="cannot read generator table"):
        read_speed_torque_table(tmp_path / "none.dat")


def test_comments_and_title_are_skipped(tmp_path):
    f = tmp_path / "t.dat"
    f.write_text("RPM and torque 1 2 3\n! comment\n\n0 0.0\n100 50.0\n")
    p = read_speed_torque_table(f)
    np.testing.assert_allclose(p.speed, [0.0, 100 * RPM])
    np.testing.assert_allclose(p.torque, [0.0, 50.0])
