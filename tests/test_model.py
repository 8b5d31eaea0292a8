"""The reduced model: Eq. 1, subsystems (Eqs. 10-13), trim, linearisation."""

import math

import numpy as np
import pytest

from mfv_jsb.vehicle.model import TrimError


@pytest.mark.parametrize("xi", [0.0, 0.5, 1.0])
def test_trim_is_an_equilibrium(paper_model, xi):
    tr = paper_model.trim(50.0, 3000.0, xi)
    d = paper_model.derivatives(tr.state(), (tr.delta_e, tr.throttle), xi)
    assert np.max(np.abs(d[:4])) < 1e-9
    assert abs(d[4]) < 1e-9


def test_trim_values_in_the_sanity_range(paper_model):
    # aero-data.md hand check: alpha about 3.0 / 1.5 / 0.5 deg, elevator -2.2 / -1.1 / 0 deg.
    got = [paper_model.trim(50.0, 3000.0, xi) for xi in (0.0, 0.5, 1.0)]
    assert [round(math.degrees(t.alpha), 1) for t in got] == pytest.approx([3.0, 1.5, 0.5], abs=0.11)
    assert [math.degrees(t.delta_e) for t in got] == pytest.approx([-2.2, -1.1, 0.0], abs=0.1)


def test_climb_trim_and_infeasible_climb(paper_model):
    climb = paper_model.trim(50.0, 3000.0, 0.0, gamma=math.asin(3.0 / 50.0))
    assert 0.9 < climb.throttle <= 1.0    # the 3 m/s climb needs about 95 % at xi = 0
    assert climb.theta == pytest.approx(climb.alpha + math.asin(0.06))
    with pytest.raises(TrimError, match="throttle"):
        paper_model.trim(50.0, 3000.0, 0.0, gamma=math.radians(8.0))


def test_trim_refuses_bad_conditions(paper_model):
    with pytest.raises(TrimError, match="lift cannot balance"):
        paper_model.trim(15.0, 3000.0, 0.0)       # far below stall speed
    with pytest.raises(TrimError, match="xi"):
        paper_model.trim(50.0, 3000.0, 1.5)


def test_subsystems_reproduce_eq1(paper_model):
    x = (52.0, math.radians(4.0), math.radians(6.0), 0.07, 3100.0)
    de, thr, xi = math.radians(-3.0), 0.7, 0.4
    f1, g1, f2, g2 = paper_model.subsystems(x, xi, de, thr)
    d = paper_model.derivatives(x, (de, thr), xi, (0.01, -0.02))
    assert f1 + g1 * de + 0.01 == pytest.approx(d[3], rel=1e-12)
    assert f2 + g2 * thr - 0.02 == pytest.approx(d[0], rel=1e-12)
    # g1 is the exact slope of theta'' in delta_e (alpha-rate term included).
    d2 = paper_model.derivatives(x, (de + 0.01, thr), xi)
    assert (d2[3] - paper_model.derivatives(x, (de, thr), xi)[3]) / 0.01 == pytest.approx(g1, rel=1e-9)
    assert g1 < 0.0 and g2 > 0.0


def test_linearisation_short_period_and_phugoid(paper_model):
    tr = paper_model.trim(50.0, 3000.0, 0.0)
    A, B = paper_model.linearise(tr)
    ev = np.linalg.eigvals(A[:4, :4])
    osc = sorted((e for e in ev if e.imag > 1e-6), key=lambda e: abs(e))
    assert len(osc) == 2, ev
    phugoid, short = osc
    assert phugoid.real < 0 and short.real < 0
    assert 2.0 < abs(short) < 8.0          # Navion-like short period, rad/s
    assert 0.1 < abs(phugoid) < 0.5        # phugoid ~ sqrt(2) g / V
    # B's elevator column drives q' with C_m_de (nose down for positive delta_e).
    assert B[3, 0] < 0 and B[0, 1] > 0
