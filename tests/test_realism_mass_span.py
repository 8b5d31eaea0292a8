"""Span-dependent mass properties (JSBSim point masses) and span-normalised lateral terms."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mfv_jsb.plants.jsbsim import JSBSimPlant, trim
from mfv_jsb.realism.config import Mass, PROFILES, Realism, Span
from mfv_jsb.vehicle import aerogen, units

INP = aerogen.INPUTS
SLUGFT2 = units.KGM2_TO_SLUGFT2


@pytest.fixture(scope="module")
def trim0():
    return trim(50.0, 3000.0, 0.0)


def _inertia(trim0, realism: Realism, xi: float) -> dict[str, float]:
    plant = JSBSimPlant(realism=realism)
    plant.reset(trim0, xi=xi)
    g = plant.props.get
    return {k: g(f"inertia/{k}") for k in ("ixx-slugs_ft2", "iyy-slugs_ft2", "izz-slugs_ft2",
                                           "weight-lbs", "cg-x-in", "cg-y-in", "cg-z-in")}


def test_panel_mass_moves_outboard_as_the_hand_calculation(trim0):
    m = PROFILES["realistic"].mass.panel_mass_kg
    base = _inertia(trim0, Realism(), 0.0)
    assert base["ixx-slugs_ft2"] == pytest.approx(INP.Ixx.value * SLUGFT2, rel=1e-6)
    # Hand calculation: each 30 kg panel (length 0.2 b0 = 2.036 m) has its centroid at
    # b0 / 2 - 1.018 = 4.072 m stowed and 4.072 + 2.036 xi m deployed; two panels move from
    # y0 to y(xi): dI = 2 m (y(xi)^2 - y0^2) about x and z, none about y (they stay at x = z = 0).
    y0, y1 = 0.5 * 10.18 - 0.2 * 10.18 / 2, 0.5 * 10.18 - 0.2 * 10.18 / 2 + 0.2 * 10.18
    for xi, y in ((0.0, y0), (1.0, y1)):
        got = _inertia(trim0, Realism(mass=Mass(enabled=True)), xi)
        dI = 2.0 * m * (y * y - y0 * y0) * SLUGFT2
        assert got["ixx-slugs_ft2"] - base["ixx-slugs_ft2"] == pytest.approx(dI, rel=1e-6, abs=1e-6)
        assert got["izz-slugs_ft2"] - base["izz-slugs_ft2"] == pytest.approx(dI, rel=1e-6, abs=1e-6)
        assert got["iyy-slugs_ft2"] == base["iyy-slugs_ft2"]
        assert got["weight-lbs"] == pytest.approx(base["weight-lbs"], rel=1e-15)
        assert all(abs(got[f"cg-{a}-in"]) < 1e-9 for a in "xyz")
    # xi = 1: Ixx from 1420.9 to about 2665 kg m^2 (+88 %), Izz from 4786 to about 6030 (+26 %).
    assert 2.0 * m * (y1**2 - y0**2) == pytest.approx(1243.8, abs=0.5)


def test_ideal_profile_keeps_the_base_inertia_at_any_xi(trim0):
    assert _inertia(trim0, Realism(), 1.0) == _inertia(trim0, Realism(), 0.0)


def _chord(y: np.ndarray) -> np.ndarray:
    """Navion chord: linear taper from the root to c_tip at b0 / 2, then the c_tip panel."""
    b0, ct = INP.b0.value, INP.c_tip.value
    cr = 2.0 * INP.S_w.value / b0 - ct
    return np.where(y <= b0 / 2, cr + (ct - cr) * y / (b0 / 2), ct)


def _moments(trim0, realism: Realism, xi: float) -> dict[str, float]:
    plant = JSBSimPlant(realism=realism)
    plant.props.set("ic/p-rad_sec", 0.0)
    plant.set_condition(trim0, xi)
    plant.props.set("ic/p-rad_sec", 0.2)
    plant.props.set("ic/beta-rad", 0.02)
    plant.fdm.run_ic()
    g = plant.props.get
    names = ("l_p", "l_beta", "n_r", "n_beta")
    out = {n: g(f"aero/moment/{n}") for n in names}
    out["span_ft"] = g(aerogen.SPAN_FT)
    out["qbar"], out["vt"] = g("aero/qbar-psf"), g("velocities/vt-fps")
    return out


def test_span_terms_equal_the_navion_terms_at_xi_0(trim0):
    off, on = _moments(trim0, Realism(), 0.0), _moments(trim0, Realism(span=Span(enabled=True)), 0.0)
    for name in ("l_p", "l_beta", "n_beta"):
        assert on[name] == pytest.approx(off[name], rel=1e-9), name


def test_roll_damping_and_dihedral_follow_the_strip_theory_rules(trim0):
    on1 = _moments(trim0, Realism(span=Span(enabled=True)), 1.0)
    off1 = _moments(trim0, Realism(), 1.0)
    b1 = aerogen.geometry(1.0).span_m
    assert on1["span_ft"] == pytest.approx(b1 / units.FT_TO_M, rel=1e-9)   # 1/0.3048 in 10 digits
    # Independent quadrature of the chord moments J_n = int c y^n dy over the half span.
    y0, y1 = np.linspace(0.0, INP.b0.value / 2, 200_001), np.linspace(0.0, b1 / 2, 200_001)
    J = {n: (np.trapezoid(_chord(y1) * y1**n, y1), np.trapezoid(_chord(y0) * y0**n, y0)) for n in (1, 2)}
    lift = aerogen.lift_slope(aerogen.geometry(1.0).aspect_ratio) / aerogen.lift_slope(aerogen.geometry(0.0).aspect_ratio)
    # Dimensional roll damping L_p ~ a_w J2 (strip theory); with the fixed-span Navion constant
    # the moment would not change with xi, so the ratio on / off is a_w J2(1) / (a_w0 J2(0)).
    assert on1["l_p"] / off1["l_p"] == pytest.approx(lift * J[2][0] / J[2][1], rel=1e-6)
    assert on1["l_beta"] / off1["l_beta"] == pytest.approx(lift * J[1][0] / J[1][1], rel=1e-6)
    # Tail terms keep their dimensional moments.
    assert on1["n_beta"] == pytest.approx(off1["n_beta"], rel=1e-5)   # tables carry 7 decimals
    assert on1["l_p"] / off1["l_p"] > 2.0          # +40 % span: roll damping more than doubles


def test_the_trim_flies_the_run_s_panel_masses_and_the_run_starts_in_equilibrium(monkeypatch):
    from mfv_jsb.plants import jsbsim as jsb

    masses = Realism(mass=Mass(enabled=True))
    seen = []

    class Recording(JSBSimPlant):
        def set_condition(self, tr, xi=None):
            super().set_condition(tr, xi)
            seen.append(self.props.get("inertia/ixx-slugs_ft2"))

    monkeypatch.setattr(jsb, "JSBSimPlant", Recording)
    with_masses = jsb.trim(50.0, 3000.0, 1.0, realism=masses)
    monkeypatch.undo()
    # The trim's FDM carries the panels at xi = 1 (JSBSim's Ixx with them, 1965.22 slug ft^2,
    # against 1048.00 without; test above), and the memo keeps it apart from the trim without.
    assert seen and all(v == pytest.approx(1965.2236, abs=1e-3) for v in seen)
    without = trim(50.0, 3000.0, 1.0)
    assert without is not with_masses
    # the realistic profile without its span rules: the same masses, lags and sensors left out
    no_span = dataclasses.replace(PROFILES["realistic"], span=Span())
    assert jsb.trim(50.0, 3000.0, 1.0, realism=no_span) is with_masses
    # The panels' net weight is zero, the CG stays, dIyy = 0 and the trim is wings level (p = r = 0):
    # the longitudinal trim cannot depend on them. [tolerance] 1e-12 for JSBSim's rounding of the
    # inertia inverse; measured here: bitwise equal.
    assert np.allclose(dataclasses.astuple(with_masses), dataclasses.astuple(without), rtol=0, atol=1e-12)
    # A run with the masses starts in equilibrium: u', w', q' ~ 0 at t = 0 on its own FDM.
    plant = JSBSimPlant(realism=masses)
    plant.reset(with_masses)
    g = plant.props.get
    assert g("inertia/ixx-slugs_ft2") == pytest.approx(1965.2236, abs=1e-3)
    for name in ("udot-ft_sec2", "wdot-ft_sec2", "qdot-rad_sec2", "pdot-rad_sec2", "rdot-rad_sec2"):
        assert abs(g(f"accelerations/{name}")) < 1e-9, name
