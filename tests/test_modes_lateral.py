"""Lateral-directional modes: classification, JSBSim's linearisation vs the hand-assembled Navion
matrix, the Navion's book roots, and the `modes` command's lateral output."""

import json
import math

import numpy as np
import pytest

from mfv_jsb.cli import main
from mfv_jsb.studies.lateral_modes import (NELSON_DERIVATIVES, NELSON_ROOTS, NELSON_V, lateral_matrix,
                                           lateral_modes, name_lateral_roots, navion_matrix)
from mfv_jsb.studies.modes import LATERAL_QUANTITIES, navion_book_check, operating_points
from mfv_jsb.vehicle import atmosphere, units

#: Hand-assembled Navion matrix vs FGLinearization, largest entry difference. Measured 7.8e-6 at
#: V = 50 m/s, h = 3000 m, xi = 0 and 1 (the g cos(theta) / V entry: the hand matrix uses
#: g_eff, JSBSim its gravity and the centripetal terms of its rotating Earth), against entries of
#: 0.05 to 10; the legacy frames (aero/mfv/stability-axes-on = 0) move A[1, 0] (L_beta) by 0.49
#: at xi = 0 (alpha 2.93 deg) and 0.074 at xi = 1 (alpha 0.43 deg).
HAND_ATOL = 1e-4


@pytest.fixture(scope="module")
def points():
    return operating_points((0.0, 1.0))


@pytest.fixture(scope="module")
def book():
    return navion_book_check()


def _block_matrix(pair: complex, roll: float, spiral: float) -> np.ndarray:
    A = np.zeros((4, 4))
    A[:2, :2] = [[pair.real, pair.imag], [-pair.imag, pair.real]]
    A[2, 2], A[3, 3] = roll, spiral
    return A


def test_classification_of_a_known_matrix():
    m = lateral_modes(_block_matrix(complex(-0.5, 2.0), -8.0, -0.01))
    dr = m["dutch_roll"]
    assert dr["omega_rad_s"] == pytest.approx(math.hypot(0.5, 2.0))
    assert dr["zeta"] == pytest.approx(0.5 / math.hypot(0.5, 2.0))
    assert dr["period_s"] == pytest.approx(math.pi)
    assert dr["time_to_half_or_double_s"] == pytest.approx(math.log(2) / 0.5) and dr["stable"]
    assert m["roll_subsidence"]["eigenvalue"] == -8.0
    assert m["roll_subsidence"]["time_constant_s"] == pytest.approx(0.125)
    assert m["spiral"]["eigenvalue"] == pytest.approx(-0.01) and m["spiral"]["stable"]
    assert m["spiral"]["time_to_half_or_double_s"] == pytest.approx(100 * math.log(2))


def test_classification_names_by_magnitude_and_flags_a_divergent_spiral():
    # The real roots in either order, the spiral divergent: still named by magnitude.
    m = lateral_modes(_block_matrix(complex(-0.3, 1.5), 0.004, -6.0))
    assert m["roll_subsidence"]["eigenvalue"] == -6.0
    assert m["spiral"]["eigenvalue"] == pytest.approx(0.004) and not m["spiral"]["stable"]
    assert m["spiral"]["time_to_half_or_double_s"] == pytest.approx(math.log(2) / 0.004)


@pytest.mark.parametrize("A", [
    np.block([[np.array([[-0.3, 1.5], [-1.5, -0.3]]), np.zeros((2, 2))],
              [np.zeros((2, 2)), np.array([[-1.0, 0.5], [-0.5, -1.0]])]]),   # roll-spiral pair
    np.diag([-1.0, -2.0, -3.0, -4.0]),
    _block_matrix(complex(-0.3, 1.5), -6.0, 0.0),
], ids=["two-pairs", "all-real", "zero-root"])
def test_classification_refuses_unnamed_modes(A):
    with pytest.raises(ValueError, match="one oscillatory"):
        lateral_modes(A)


def test_book_derivatives_reproduce_the_book_roots():
    """Nelson's dimensional derivatives, assembled in stability axes, give his roots (the book
    rounds them to 3-4 digits: measured differences 1.5e-4 (omega), 4.6e-3 (zeta), 2.7e-4
    (roll), 1.2e-3 (spiral))."""
    m = lateral_modes(lateral_matrix(NELSON_DERIVATIVES, NELSON_V, 32.2 * units.FT_TO_M))
    dr = NELSON_ROOTS["dutch_roll"]
    assert m["dutch_roll"]["eigenvalue_real"] == pytest.approx(dr.real, rel=1e-2)
    assert m["dutch_roll"]["eigenvalue_imag"] == pytest.approx(dr.imag, rel=1e-3)
    assert m["roll_subsidence"]["eigenvalue"] == pytest.approx(NELSON_ROOTS["roll_subsidence"], rel=1e-3)
    assert m["spiral"]["eigenvalue"] == pytest.approx(NELSON_ROOTS["spiral"], rel=1e-2)


def test_jsbsim_linearisation_matches_the_hand_matrix(points):
    for p in points:
        lat = p["lateral"]
        A_jsb, A_hand = (np.array(lat["A"][k]) for k in ("jsbsim", "navion_hand"))
        assert lat["A"]["state"] == ["beta", "p", "r", "phi"]
        assert np.abs(A_jsb - A_hand).max() < HAND_ATOL, (p["xi"], A_jsb - A_hand)
        for mode, qs in LATERAL_QUANTITIES.items():
            for q in qs:
                a, b = lat["modes"]["jsbsim"][mode][q], lat["modes"]["navion_hand"][mode][q]
                assert a == pytest.approx(b, rel=1e-3), (p["xi"], mode, q)
    # The check has something to see: the legacy frames' JSBSim matrix is far from the hand one.
    for p in points:
        A_legacy = np.array(p["lateral"]["A"]["jsbsim_legacy"])
        assert np.abs(A_legacy - np.array(p["lateral"]["A"]["navion_hand"])).max() > 100 * HAND_ATOL, p["xi"]
    # and the frame rotation matters at the trim alpha: the same derivatives unrotated are off.
    p = points[0]
    t = p["trim"]["jsbsim"]
    unrotated = navion_matrix(p["V"], atmosphere.density(p["h"]), p["g_eff"])
    assert np.abs(np.array(p["lateral"]["A"]["jsbsim"])[1:3, :3] - unrotated[1:3, :3]).max() > 100 * HAND_ATOL
    assert t["alpha_deg"] > 2.5


def test_nelsons_frames_make_the_mfv_spiral_stable(points):
    """At the MFV's cruise (50 m/s, 3000 m) the Navion's stability-axis data applied in their frame
    give a stable spiral at every xi (measured -0.00854 at xi = 0, -0.00856 at xi = 1: alpha
    barely matters now); applied in body axes (the legacy frames) it diverged at xi = 0
    (+0.00029 1/s, alpha 2.93 deg) and depended on alpha. The book's model at the same condition
    (stability axes, stability-axis inertia diagonal) gives -0.00856."""
    at0, at1 = (p["lateral"]["modes"] for p in points)
    assert at0["jsbsim"]["spiral"]["eigenvalue"] < -0.008 and at1["jsbsim"]["spiral"]["eigenvalue"] < -0.008
    assert at0["jsbsim"]["spiral"]["eigenvalue"] == pytest.approx(at1["jsbsim"]["spiral"]["eigenvalue"], rel=1e-2)
    assert at0["jsbsim_legacy"]["spiral"]["eigenvalue"] > 0.0          # the finding the frames fix
    p = points[0]
    book_model = lateral_modes(navion_matrix(p["V"], atmosphere.density(p["h"]), p["g_eff"]))
    assert at0["jsbsim"]["spiral"]["eigenvalue"] == pytest.approx(book_model["spiral"]["eigenvalue"], rel=1e-2)


def test_span_rules_and_panel_mass_change_the_modes_only_off_xi_0(points):
    at0, at1 = (p["lateral"]["modes"] for p in points)
    for mode, qs in LATERAL_QUANTITIES.items():
        for q in qs:
            assert at0["jsbsim_span_mass"][mode][q] == pytest.approx(at0["jsbsim"][mode][q], rel=1e-9)
    # At xi = 1 the longer wing damps roll harder (C_l_p grows faster than Ixx; measured
    # -8.34 vs -5.87 1/s) and slows the Dutch roll (1.81 vs 1.94 rad/s).
    span, ideal = at1["jsbsim_span_mass"], at1["jsbsim"]
    assert span["roll_subsidence"]["eigenvalue"] < 1.3 * ideal["roll_subsidence"]["eigenvalue"]
    assert span["dutch_roll"]["omega_rad_s"] < 0.95 * ideal["dutch_roll"]["omega_rad_s"]


def test_jsbsim_at_the_book_condition_reproduces_nelsons_roots(book):
    """The meaningful check: the aircraft's derivatives at Nelson's flight condition.

    Measured JSBSim / book - 1 in Nelson's frames: Dutch roll omega +4.5e-3, zeta -6.9e-3, roll
    -6.9e-4, spiral -7.1e-2 (legacy frames: +6.0e-3, +1.3e-2, -4.7e-4, -5.2e-2). What remains is
    the book's own rounding: its dimensional N_beta and Y_beta are 1.3 % and 2.2 % off its
    non-dimensional values at its condition, and its coefficients in its own model
    (``navion_stability_axes``) give +4.6e-3, -5.3e-3, -7.8e-4, -7.2e-2; JSBSim reproduces that
    model to 1.6e-3 (zeta; the rest 1e-4: at alpha = -0.07 deg the frames turn the small C_n_p by
    1 %). The spiral is a small difference of products: the legacy side force's -C_D had pulled
    it 2 % towards the book's roots. Tolerances tightened from 1e-2 (omega) and 2e-2 (zeta).
    """
    assert abs(book["condition"]["alpha_deg"]) < 0.2          # body axes ~ the book's stability axes
    rel = book["rel_diff"]["jsbsim"]
    assert abs(rel["dutch_roll"]["omega_rad_s"]) < 6e-3, rel
    assert abs(rel["dutch_roll"]["zeta"]) < 1e-2, rel
    assert abs(rel["roll_subsidence"]["eigenvalue"]) < 1e-3, rel
    assert abs(rel["spiral"]["eigenvalue"]) < 8e-2, rel
    # JSBSim is the hand model "as flown", closely, and the book's model to its frames' 1.6e-3.
    flown, model = book["rel_diff"]["navion_as_flown"], book["rel_diff"]["navion_stability_axes"]
    for mode, qs in LATERAL_QUANTITIES.items():
        for q in qs:
            assert rel[mode][q] == pytest.approx(flown[mode][q], abs=1e-4), (mode, q)
            assert rel[mode][q] == pytest.approx(model[mode][q], abs=2e-3), (mode, q)
    # The legacy frames' wind-axis side force overdamped the Dutch roll by 1.3 %.
    legacy = book["rel_diff"]["jsbsim_legacy"]
    assert legacy["dutch_roll"]["zeta"] > 1e-2 and abs(rel["dutch_roll"]["zeta"]) < legacy["dutch_roll"]["zeta"]
    assert book["modes"]["nelson"] == name_lateral_roots(
        [-0.0088, -8.435, complex(-0.487, 2.335), complex(-0.487, -2.335)])


def test_modes_command_reports_the_lateral_modes(tmp_path, capsys):
    assert main(["modes", "--xi", "0", "1", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    for text in ("Longitudinal modes", "Lateral-directional modes", "DR ω [rad/s]", "span + mass",
                 "ideal, legacy frames", "Navion check at the book's condition", "Nelson (book roots)"):
        assert text in printed, text
    assert (tmp_path / "modes.md").read_text() == printed
    doc = json.loads((tmp_path / "modes.json").read_text())
    lat = doc["points"][1]["lateral"]["modes"]["jsbsim"]
    assert set(lat) == {"dutch_roll", "roll_subsidence", "spiral"}
    assert lat["dutch_roll"]["omega_rad_s"] > 0 and doc["lateral_hand_max_abs_diff"] < HAND_ATOL
    assert doc["navion_check"]["modes"]["nelson"]["roll_subsidence"]["eigenvalue"] == -8.435
    assert (tmp_path / "modes-lateral.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_modes_command_bad_input_is_one_line(tmp_path, capsys):
    assert main(["modes", "--V", "15", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "trim" in err
    assert not list(tmp_path.iterdir())
