"""Both plants at their operating points: trims, JSBSim's own linearisation, longitudinal modes."""

import dataclasses
import json

import numpy as np
import pytest

from mfv_jsb.studies import modes
from mfv_jsb.studies.modes import MODES, longitudinal_modes, modes_main, operating_point, operating_points
from mfv_jsb.plants.jsbsim import JSBSimPlant, longitudinal_rates, trim

XIS = (0.0, 0.25, 0.5, 0.75, 1.0)
#: Relative tolerance on the modes' frequency and damping. Measured at V = 50 m/s, h = 3000 m,
#: xi in XIS: at most 4.0e-5 (phugoid omega and zeta; the V^2/r terms of JSBSim's curved Earth
#: in dV'/dtheta and dalpha'/dV) and 2.2e-7 (short period). A 1 % scale of the C_m table moves
#: the short period by 3.6e-3, so this tolerance catches it; the first guess of 5 % would not
#: even catch a 5 % scale (1.8e-2).
MODE_RTOL = 1e-3


@pytest.fixture(scope="module")
def points():
    return operating_points(XIS)


def test_trims_agree_at_every_xi(points):
    assert [p["xi"] for p in points] == list(XIS)
    for p in points:
        for key in ("reduced_g_paper_minus_jsbsim", "reduced_g_eff_minus_jsbsim"):
            d = p["trim_diff"][key]
            assert abs(d["alpha_deg"]) < 0.05, (p["xi"], key, d)
            assert abs(d["throttle"]) < 0.005, (p["xi"], key, d)
        # With JSBSim's effective gravity the trims agree much closer (measured 3.4e-4 deg,
        # 2.1e-5 throttle); with g = 9.8 alpha differs by 0.018-0.025 deg.
        d = p["trim_diff"]["reduced_g_eff_minus_jsbsim"]
        assert abs(d["alpha_deg"]) < 1e-3 and abs(d["throttle"]) < 1e-4, d
        assert 0.01 < p["trim_diff"]["reduced_g_paper_minus_jsbsim"]["alpha_deg"] < 0.05


def test_effective_gravity_is_below_the_papers(points):
    for p in points:
        assert p["g_eff"] == pytest.approx(9.7706, abs=1e-4)


def test_mode_frequencies_and_damping_agree(points):
    for p in points:
        for mode in MODES:
            for q, rel in p["modes_rel_diff"][mode].items():
                assert abs(rel) < MODE_RTOL, (p["xi"], mode, q, rel)
    # The modes are the expected ones and do change with xi (the check has something to see).
    sp = [p["modes"]["jsbsim"]["short_period"]["omega_rad_s"] for p in points]
    ph = [p["modes"]["jsbsim"]["phugoid"]["omega_rad_s"] for p in points]
    assert all(2.5 < w < 3.5 for w in sp) and sp == sorted(sp)
    assert all(0.2 < w < 0.3 for w in ph)


def test_longitudinal_blocks_agree_entry_by_entry(points):
    for p in points:
        A_red, A_jsb = (np.array(p["A"][k])[:4, :4] for k in ("reduced", "jsbsim"))
        # Largest difference: dV'/dtheta = -(g - Omega^2 r) in JSBSim vs -g_eff: V^2/r = 3.9e-4.
        assert np.abs(A_red - A_jsb).max() < 1e-3
        assert np.abs(A_red - A_jsb).max() == pytest.approx(2500.0 / 6.38e6, rel=0.05)


def test_a_reduced_model_drifted_from_the_xml_fails_the_check(aero_data):
    """Scaling the C_m table by 2 % (as if the reduced model read stale tables) is detected."""
    drifted = dataclasses.replace(aero_data, Cm=tuple(tuple(1.02 * v for v in row)
                                                     for row in aero_data.Cm))
    p = operating_point(0.5, aero=drifted)
    rel = abs(p["modes_rel_diff"]["short_period"]["omega_rad_s"])
    assert rel > 5 * MODE_RTOL, rel
    # ... while its trim alone still passes the trim tolerances (measured 0.022 deg, 0.0012).
    d = p["trim_diff"]["reduced_g_paper_minus_jsbsim"]
    assert abs(d["alpha_deg"]) < 0.05 and abs(d["throttle"]) < 0.005


def test_inert_engine_copy_flies_like_the_aircraft(tmp_path):
    """The copy FGLinearization needs (one inert engine) has the same accelerations."""
    t = trim(50.0, 3000.0, 0.5)
    xml = modes.paths.aircraft_file().read_text()
    root = modes._inert_engine_root(tmp_path, xml)
    perturbed = dataclasses.replace(t, alpha=t.alpha + 0.02, delta_e=t.delta_e - 0.01)
    rates = []
    for r in (None, root):
        plant = JSBSimPlant(root=r)
        plant.set_condition(perturbed)
        rates.append(longitudinal_rates(plant))
    assert np.abs(np.subtract(*rates)).max() < 1e-12
    assert abs(rates[0][2]) > 0.01  # the state is off trim: the equality is not 0 == 0


def test_longitudinal_modes_of_a_known_matrix():
    # Block diagonal: pairs -1 +- 2j (short period) and -0.01 +- 0.2j (phugoid).
    A = np.zeros((4, 4))
    A[:2, :2] = [[-0.01, 0.2], [-0.2, -0.01]]
    A[2:, 2:] = [[-1.0, 2.0], [-2.0, -1.0]]
    m = longitudinal_modes(A)
    assert m["short_period"]["omega_rad_s"] == pytest.approx(np.hypot(1, 2))
    assert m["short_period"]["zeta"] == pytest.approx(1 / np.hypot(1, 2))
    assert m["phugoid"]["omega_rad_s"] == pytest.approx(np.hypot(0.01, 0.2))
    with pytest.raises(ValueError, match="two oscillatory"):
        longitudinal_modes(np.diag([-1.0, -2.0, -3.0, -4.0]))


def test_modes_main_writes_its_files(tmp_path, capsys):
    assert modes_main(tmp_path, (0.0, 1.0), 50.0, 3000.0) == 0
    printed = capsys.readouterr().out
    assert "Longitudinal modes" in printed
    assert (tmp_path / "modes.md").read_text() == printed
    doc = json.loads((tmp_path / "modes.json").read_text())
    assert doc["xis"] == [0.0, 1.0]
    assert doc["max_abs_modes_rel_diff"]["phugoid"]["omega_rad_s"] < MODE_RTOL
    assert (tmp_path / "modes.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "modes.pdf").read_bytes()[:5] == b"%PDF-"          # its vector copy
    assert not list(tmp_path.glob(".*.tmp"))


def test_modes_main_reports_a_condition_without_trim(tmp_path, capsys):
    assert modes_main(tmp_path, (0.5,), 15.0, 3000.0) == 2      # bad input, like `trim` without one
    assert "trim" in capsys.readouterr().err
    assert not (tmp_path / "modes.md").exists()
