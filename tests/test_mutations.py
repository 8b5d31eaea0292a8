"""Known answers from the paper's equations for two terms the rest of the suite let change sign
or vanish (issue 10, part 7): the integral term of the altitude guidance (Eq. 16) and the
cos(alpha) of g2 (Eqs. 12-13). Each test was checked to fail with the mutation applied by hand."""

import math

import numpy as np
import pytest
from scipy.linalg import expm

from mfv_jsb.control.guidance import AltitudeGuidance, guidance_step, initial_guidance_state


def test_eq16_integral_term_known_answer():
    """theta_raw = theta_e - k_p e_h - k_i * integral(e_h dt) (Eq. 16), held over each step and
    filtered by theta_c'' = wn^2 (theta_raw - theta_c) - 2 zeta wn theta_c' (the module's command
    filter), integrated here independently with scipy's matrix exponential. With k_p = 0 only
    the integral term moves the command: an aircraft held 10 m above its command is pitched
    down ever more (flipping the sign of k_i pitches it up and fails this test)."""
    k_i, e_h, dt, n = 2e-3, 10.0, 0.05, 200
    g = AltitudeGuidance(k_p=0.0, k_i=k_i, wn=4.0, zeta=1.0, integral_limit=1e9)
    a = np.array([[0.0, 1.0], [-g.wn ** 2, -2.0 * g.zeta * g.wn]])
    b = np.array([0.0, g.wn ** 2])
    m = expm(np.block([[a, b[:, None]], [np.zeros((1, 3))]]) * dt)      # exact ZOH of (A, B)
    phi, gam = m[:2, :2], m[:2, 2]
    x = np.array([g.theta_e, 0.0])          # at rest at theta_e: only the integral acts
    state = initial_guidance_state(g, g.theta_e)
    for k in range(n):
        raw = g.theta_e - k_i * (e_h * k * dt)      # integral of e_h from 0 to t_k (left rectangle)
        th, th_dot, th_ddot, state = guidance_step(g, state, 3010.0, 3000.0, dt)
        assert (th, th_dot) == pytest.approx((x[0], x[1]), abs=1e-12), k
        assert th_ddot == pytest.approx(g.wn ** 2 * (raw - x[0]) - 2 * g.zeta * g.wn * x[1], abs=1e-12)
        x = phi @ x + gam * raw
    assert state.integral == pytest.approx(e_h * n * dt)
    # 10 s above the command: theta_raw = theta_e - 2e-3 * 100 = theta_e - 0.2 rad; the
    # critically damped filter (wn = 4) lags a ramp by 2 zeta / wn = 0.5 s, 0.01 rad
    assert th == pytest.approx(g.theta_e - k_i * e_h * (n * dt - 0.5 - dt), abs=2e-3)
    assert th < g.theta_e - 0.15


@pytest.mark.parametrize("alpha_deg", [-4.0, 8.0, 14.0])
def test_g2_is_thrust_cos_alpha_over_mass(paper_model, aero_data, alpha_deg):
    """g2 = cos(alpha) T_dt / m (Eqs. 12-13): the throttle's full-thrust force along the velocity.

    Two known answers: the formula itself, and the exact slope of V' (Eq. 1) in throttle, which
    V' = (T cos(alpha) - D) / m - g sin(gamma) makes T_max cos(alpha) / m because neither the
    drag nor gravity depends on the throttle. At alpha = 8 deg, cos(alpha) = 0.990: dropping it
    moves g2 by 1 %, far outside the 1e-12 / 1e-9 tolerances (rounding only)."""
    alpha = math.radians(alpha_deg)
    x = (52.0, alpha, alpha + math.radians(2.0), 0.03, 3100.0)
    de, thr, xi = math.radians(-2.0), 0.6, 0.3
    _, _, f2, g2 = paper_model.subsystems(x, xi, de, thr)
    assert g2 == pytest.approx(aero_data.thrust_max * math.cos(alpha) / aero_data.mass, rel=1e-12)
    v_dot = [paper_model.derivatives(x, (de, u), xi)[0] for u in (0.2, 0.9)]
    assert (v_dot[1] - v_dot[0]) / 0.7 == pytest.approx(g2, rel=1e-9)
    assert f2 == pytest.approx(v_dot[0] - g2 * 0.2, rel=1e-9)
