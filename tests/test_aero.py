"""The tables: Navion derivatives at xi = 0, morphing trends, regeneration reproduces the files."""

import math
from pathlib import Path

import pytest

from mfv_jsb.vehicle import aero
from mfv_jsb.vehicle import aerogen
from mfv_jsb.vehicle import atmosphere

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("path", sorted(aerogen.generated_files(ROOT)))
def test_committed_files_equal_regenerated(path):
    expected = aerogen.generated_files(ROOT)[path]
    assert path.read_text() == expected, f"{path} drifted: run `python -m mfv_jsb.vehicle.aerogen`"


@pytest.mark.parametrize("name, table, value", [
    ("C_L_alpha", "CL", 4.44), ("C_m_alpha", "Cm", -0.683),
])
def test_navion_slopes_at_xi0(aero_data, name, table, value):
    # Table resolution: breakpoints every 0.5 deg, printed to 7 decimals -> slope to ~1e-5.
    assert aero.derivative_at(aero_data, table, 0.0) == pytest.approx(value, abs=1e-4), name


@pytest.mark.parametrize("index, value", [(3, 0.355), (7, -0.923), (8, -9.96), (9, -4.36)])
def test_navion_linear_terms_at_xi0(aero_data, index, value):
    # coefficients(): CL, CD, Cm, CL_de, CL_q, CL_ad, CD_de, Cm_de, Cm_q, Cm_ad
    assert aero_data.coefficients(0.02, 0.0)[index] == pytest.approx(value, abs=1e-6)


def test_navion_reference_point(aero_data):
    CL, CD, Cm = aero_data.coefficients(0.0, 0.0)[:3]
    assert CL == pytest.approx(0.41, abs=1e-6)
    assert CD == pytest.approx(0.05, abs=1e-6)   # the polar passes through (C_L_ref, C_D_ref)
    assert Cm == pytest.approx(0.0, abs=1e-9)


def test_morphing_trends(aero_data):
    cla = [aero.derivative_at(aero_data, "CL", x) for x in (0.0, 0.5, 1.0)]
    cma = [aero.derivative_at(aero_data, "Cm", x) for x in (0.0, 0.5, 1.0)]
    assert cla[0] < cla[1] < cla[2]
    assert cla[2] == pytest.approx(6.2, abs=0.1)    # aero-data.md hand check: about 6.2
    assert cma[0] > cma[1] > cma[2]
    assert cma[2] == pytest.approx(-0.90, abs=0.03)  # about -0.90
    assert aero_data.coefficients(0.0, 1.0)[0] > aero_data.coefficients(0.0, 0.0)[0]


def test_stall_rolloff(aero_data):
    alphas = [math.radians(a) for a in aerogen.ALPHA_GRID_DEG]
    cl = [aero_data.coefficients(a, 0.0)[0] for a in alphas]
    assert max(cl) == pytest.approx(1.5, abs=0.01)
    peak = alphas[cl.index(max(cl))]
    assert 14.0 < math.degrees(peak) < 18.0
    assert aero_data.linear_range_max(0.0) == pytest.approx(math.radians(11.48), abs=1e-3)


def test_xml_mass_and_geometry_read_back(aero_data):
    assert aero_data.mass == pytest.approx(1247.0, rel=1e-9)
    assert aero_data.Iyy == pytest.approx(4067.5, rel=1e-9)
    assert aero_data.S_w == pytest.approx(17.09, rel=1e-9)
    assert aero_data.c_A == pytest.approx(1.74, rel=1e-8)
    assert aero_data.thrust_max == pytest.approx(2130.0, rel=1e-9)


def test_interpolation_clamps_like_jsbsim(aero_data):
    lo, hi = aero_data.alpha_range
    assert aero_data.coefficients(lo - 0.5, 0.0) == aero_data.coefficients(lo, 0.0)
    assert aero_data.coefficients(0.0, 1.5) == aero_data.coefficients(0.0, 1.0)


def test_density_standard_values():
    assert atmosphere.density(0.0) == pytest.approx(1.2250, abs=1e-4)
    assert atmosphere.density(3000.0) == pytest.approx(0.9093, abs=1e-4)
    assert atmosphere.density(11000.0) == pytest.approx(0.3648, abs=1e-4)


def test_data_sheet_lists_sources():
    sheet = (ROOT / "docs" / "aero-data.md").read_text()
    for f in ("CL_alpha", "oswald_e0", "span_gain", "cg_aft_of_ac"):
        assert f"| {f} |" in sheet
    assert sheet.count("| assumption |") >= 8
