"""`furl-twin import-openfast`: the SWRT deck mapped onto the schema, checked value by value against
the deck's own text (read here without weio), plus signs, data files and refusals."""
from __future__ import annotations

import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from furl_twin.io.config import load_config, read_values
from furl_twin.io.openfast import OpenFastError, import_deck
from furl_twin.io.openfast_import import import_openfast
from furl_twin.model import geometry
from furl_twin.sim.twin import Twin
from paths import REPO, SWRT, SWRT_CONFIG

FST = SWRT / "SWRT_YFree_VS_EDG01" / "SWRT_YFree_VS_EDG01.fst"
ED = SWRT / "SWRT_YFree_VS_EDG01" / "SWRT_YFree_VS_EDG01_ElastoDyn.dat"
FURL = SWRT / "SWRT" / "SWRT_ED_Furl.dat"
TFIN = SWRT / "SWRT" / "SWRT_AeroDyn_TFin.dat"
SD = SWRT / "SWRT_YFree_VS_EDG01" / "SWRT_YFree_VS_EDG01_ServoDyn.dat"


def deck(path: Path, key: str) -> list[float]:
    """The numbers before `key` on its line of an OpenFAST 'value(s) Key - text' file."""
    for line in path.read_text(errors="replace").splitlines():
        m = re.match(r"^\s*(.*?)\s+" + re.escape(key) + r"\s", line + " ")
        if m and not line.strip().startswith(("!", "--", "==")):
            try:
                return [float(x) for x in m.group(1).replace(",", " ").split()]
            except ValueError:
                continue
    raise KeyError(f"{key} not in {path}")


def one(path: Path, key: str) -> float:
    return deck(path, key)[0]


@pytest.fixture(scope="module")
def imported(tmp_path_factory):
    """The deck imported as config/swrt.yaml is (`--no-fit`: the deck's physics alone)."""
    from furl_twin.io.openfast_import import import_openfast

    out = tmp_path_factory.mktemp("imp") / "swrt.yaml"
    imp = import_openfast(FST, out, rotor_aero="skewed_bem")
    return imp, out


@pytest.fixture(scope="module")
def imported_spec(imported):
    """The imported config as load_config builds it, once for the module."""
    return load_config(imported[1])


def test_writes_a_loadable_config_with_its_data_folder(imported, imported_spec):
    imp, out = imported
    assert imported_spec.values["parametrization"] == "points"
    assert sorted(p.name for p in (out.parent / "swrt").iterdir()) == sorted(imp.data_files)
    assert (out.parent / "swrt" / "spd_trq.dat").read_bytes() == (FST.parent / "spd_trq.dat").read_bytes()
    assert (out.parent / "swrt" / "TailPlate.dat").read_bytes() == (SWRT / "SWRT" / "Airfoils" / "TailPlate.dat").read_bytes()
    text = out.read_text()
    for line in text.splitlines():
        if line.startswith("    ") and not line.strip().startswith("#"):
            assert "#" in line, f"value without a where-from comment: {line}"


def test_committed_config_is_the_import(imported):
    """config/swrt.yaml and config/swrt/ are what the import command writes today."""
    imp, out = imported
    committed = SWRT_CONFIG
    assert read_values(committed) == read_values(out)
    for name in imp.data_files:
        assert (REPO / "config" / "swrt" / name).read_bytes() == (out.parent / "swrt" / name).read_bytes(), name


def test_geometry_value_by_value(imported):
    v = read_values(imported[1])
    tilt = math.radians(one(ED, "ShftTilt"))
    overhang = one(ED, "OverHang")
    assert v["shaft_tilt_deg"] == one(ED, "ShftTilt") == -8.0
    assert v["rotor_x"] == pytest.approx(overhang * math.cos(tilt), abs=1e-6)
    assert v["rotor_y"] == one(FURL, "Yaw2Shft")
    assert v["rotor_z"] == pytest.approx(one(ED, "Twr2Shft") + overhang * math.sin(tilt), abs=1e-6)
    assert [v["hinge_x"], v["hinge_y"], v["hinge_z"]] == deck(FURL, "TFrlPnt_n")
    assert v["furl_skew_deg"] == one(FURL, "TFrlSkew") and v["furl_tilt_deg"] == one(FURL, "TFrlTilt")
    mb, mf = one(FURL, "BoomMass"), one(FURL, "TFinMass")
    cm = (mb * np.array(deck(FURL, "BoomCM_n")) + mf * np.array(deck(FURL, "TFinCM_n"))) / (mb + mf)
    assert [v["tail_cm_x"], v["tail_cm_y"], v["tail_cm_z"]] == pytest.approx(cm, abs=1e-6)
    assert v["MT"] == mb + mf == 86.8
    assert [v["vane_x"], v["vane_y"], v["vane_z"]] == deck(TFIN, "TFinRefP_n")
    assert v["vane_area"] == one(TFIN, "TFinArea")
    assert v["dL4"] == 0.0


def test_tail_inertia_is_tfrliner_less_the_point_mass(imported, imported_spec):
    v = read_values(imported[1])
    sk, tl = math.radians(one(FURL, "TFrlSkew")), math.radians(one(FURL, "TFrlTilt"))
    k = np.array([math.cos(tl) * math.cos(sk), math.cos(tl) * math.sin(sk), math.sin(tl)])
    d = np.array(deck(FURL, "BoomCM_n")) - np.array(deck(FURL, "TFrlPnt_n"))
    dist2 = float(np.linalg.norm(np.cross(k, d)) ** 2)
    assert v["J_ot"] == pytest.approx(one(FURL, "TFrlIner") - one(FURL, "BoomMass") * dist2, rel=1e-6)
    # the model's tail inertia about the furl axis is TFrlIner again (ElastoDyn's definition)
    twin = Twin(imported_spec)
    j2 = twin.mass_terms(0.0)["furl_inertia"]
    assert j2 == pytest.approx(one(FURL, "TFrlIner"), rel=1e-6)


def test_vane_frame_is_aerodyn_euler_construct_zyx(imported, imported_spec):
    """Chord and span equal AeroDyn's fin axes: EulerConstructZYX(TFinAngles) = (R_z R_y R_x)ᵀ with
    the file's three angles as the x, y, z rotations (AeroDyn.f90 Init_u)."""
    v = read_values(imported[1])
    a1, a2, a3 = np.radians(deck(TFIN, "TFinAngles"))
    active = Rotation.from_euler("ZYX", [a3, a2, a1]).as_matrix()
    g = geometry.from_values(imported_spec.values)
    assert g.vane_chord == pytest.approx(active[:, 0], abs=1e-6)
    assert g.vane_span == pytest.approx(active[:, 2], abs=1e-6)
    # SWRT (0, -8, 8): the chord heads 8° left of x_N and climbs 8° aft; no bank
    assert (v["vane_skew_deg"], v["vane_tilt_deg"], v["vane_bank_deg"]) == pytest.approx((8.0, 8.0, 0.0), abs=1e-9)


def test_rotor_and_masses_value_by_value(imported):
    v = read_values(imported[1])
    assert v["n_blades"] == 3 and v["R"] == one(ED, "TipRad") and v["R_hub"] == one(ED, "HubRad")
    assert v["pitch_deg"] == one(ED, "BlPitch(1)") == 11.44
    assert v["rotor_model"] == "free_speed" and "thrust_direction" not in v  # skewed_bem: the loads are BEM's own
    assert v["gear_ratio"] == one(ED, "GBRatio")
    # blade: 4.192 kg/m to 90 % span, then linear to 3.848 kg/m; r = HubRad + span
    hub, tip = one(ED, "HubRad"), one(ED, "TipRad")
    s = np.linspace(0.0, tip - hub, 20001)
    dens = np.interp(s / (tip - hub), [0.0, 0.9, 0.95, 1.0], [4.192, 4.192, 4.02, 3.848])
    second = np.trapezoid(dens * (hub + s) ** 2, s)
    mass = np.trapezoid(dens, s)
    j_rot = one(ED, "HubIner") + 3 * second + one(ED, "GenIner") * one(ED, "GBRatio") ** 2
    assert v["J_rot"] == pytest.approx(j_rot, rel=2e-3)  # ElastoDyn's 15-element midpoint rule vs exact
    tilt = math.radians(one(ED, "ShftTilt"))
    c1 = np.array([math.cos(tilt), 0.0, math.sin(tilt)])
    apex = np.array([0.0, one(FURL, "Yaw2Shft"), one(ED, "Twr2Shft")]) + one(ED, "OverHang") * c1
    hub_cm = apex + one(ED, "HubCM") * c1
    j_gy = (one(ED, "NacYIner") + one(ED, "HubMass") * (hub_cm[0] ** 2 + hub_cm[1] ** 2)
            + one(ED, "HubIner") * math.sin(tilt) ** 2 + 3 * mass * (apex[0] ** 2 + apex[1] ** 2)
            + 1.5 * second * math.cos(tilt) ** 2 + 3 * second * math.sin(tilt) ** 2)
    assert v["J_gy"] == pytest.approx(j_gy, rel=2e-3)


def test_stops_friction_environment_initial_value_by_value(imported):
    v = read_values(imported[1])
    pairs = {"furl_lower_deg": "TFrlDSSP", "furl_upper_deg": "TFrlUSSP", "k_lower": "TFrlDSSpr", "k_upper": "TFrlUSSpr",
             "c_lower": "TFrlDSDmp", "c_upper": "TFrlUSDmp", "furl_lower_damper_deg": "TFrlDSDP",
             "furl_upper_damper_deg": "TFrlUSDP", "furl_viscous": "TFrlDmp", "furl0_deg": "TailFurl"}
    for name, key in pairs.items():
        assert v[name] == one(FURL, key), name
    assert v["yaw_viscous"] == one(SD, "YawDamp") == 0.0
    assert v["yaw_coulomb"] == 0.0 and one(ED, "YawFrctMod") == 0
    assert v["rho"] == one(FST, "AirDens") == 1.0 and v["g"] == one(FST, "Gravity")
    assert v["yaw0_deg"] == one(ED, "NacYaw") and v["rpm0"] == one(ED, "RotSpeed") == 188.0
    assert v["generator_model"] == "table" and v["wake_model"] == "none"  # TFinIndMod = 0
    assert one(TFIN, "TFinIndMod") == 0


def test_blade_table_is_the_aerodyn_blade(imported):
    from furl_twin.io.airfoil import read_blade_table

    b = read_blade_table(imported[1].parent / "swrt" / "blade.dat", 3, tip_radius=2.9, hub_radius=0.303)
    rows = np.loadtxt([ln for ln in (SWRT / "SWRT" / "SWRT_AeroDyn_blade.dat").read_text().splitlines()[6:] if ln.strip()])
    assert b.r == pytest.approx(0.303 + rows[:, 0], abs=1e-5)
    assert b.chord == pytest.approx(rows[:, 5], abs=1e-5)
    assert b.twist == pytest.approx(np.radians(rows[:, 4]), abs=1e-6)


def test_signs_are_openfasts(imported, imported_spec):
    """Positive TailFurl lifts the tail (towards the up-stop at 85°, gravity brings it back to the
    down-stop at 3°); the rotor left of the yaw axis drives the yaw negative as OpenFAST's −17°."""
    twin = Twin(imported_spec)
    pot = [twin.mass_terms(math.radians(a))["potential"] for a in (3.0, 30.0, 85.0)]
    assert pot[0] < pot[1] < pot[2]
    spec0 = imported_spec.with_values(vane_area=0.01)
    t0 = Twin(spec0)
    dx, _ = t0.derivatives(np.array([[0.0, math.radians(2.7), 0.0, 0.0, 23.0, 0.0]]), np.array([[11.9, 0.0]]))
    assert dx[0, 2] < 0.0


def test_edc01_deck_is_the_same_turbine(tmp_path, imported):
    other = import_deck(SWRT / "SWRT_YFree_VS_EDC01" / "SWRT_YFree_VS_EDC01.fst", "swrt", rotor_aero="skewed_bem").values
    assert other == import_deck(FST, "swrt", rotor_aero="skewed_bem").values


def _copy_deck(tmp_path: Path) -> Path:
    root = tmp_path / "deck"
    shutil.copytree(SWRT, root)
    return root / "SWRT_YFree_VS_EDG01" / "SWRT_YFree_VS_EDG01.fst"


def test_missing_and_bad_files_are_one_line_errors(tmp_path):
    with pytest.raises(OpenFastError, match="no such file"):
        import_deck(tmp_path / "none.fst", "x")
    fst = _copy_deck(tmp_path)
    (fst.parents[1] / "SWRT" / "SWRT_ED_Furl.dat").unlink()
    with pytest.raises(OpenFastError, match=r"FurlFile .*SWRT_ED_Furl.dat.* not found"):
        import_deck(fst, "x")


def test_unsupported_features_are_refused(tmp_path):
    fst = _copy_deck(tmp_path)
    furl = fst.parents[1] / "SWRT" / "SWRT_ED_Furl.dat"
    furl.write_text(furl.read_text().replace("False       RFrlDOF", "True        RFrlDOF"))
    with pytest.raises(OpenFastError, match="RFrlDOF is True"):
        import_deck(fst, "x")
    furl.write_text(furl.read_text().replace("True        RFrlDOF", "False       RFrlDOF").replace(" -45.2802   TFrlSkew", " abc   TFrlSkew"))
    with pytest.raises(OpenFastError, match="TFrlSkew"):
        import_deck(fst, "x")


def test_cli_exit_codes(tmp_path):
    env_cmd = [sys.executable, "-m", "furl_twin", "import-openfast"]
    ok = subprocess.run(env_cmd + [str(FST), "-o", str(tmp_path / "swrt.yaml")], capture_output=True, text=True, cwd=REPO)
    assert ok.returncode == 0, ok.stderr
    assert (tmp_path / "swrt" / "blade.dat").is_file()
    bad = subprocess.run(env_cmd + [str(tmp_path / "missing.fst"), "-o", str(tmp_path / "x.yaml")],
                         capture_output=True, text=True, cwd=REPO)
    assert bad.returncode == 2
    assert len(bad.stderr.strip().splitlines()) == 1 and "missing.fst" in bad.stderr and "Traceback" not in bad.stderr
