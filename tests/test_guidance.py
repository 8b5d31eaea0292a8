"""Tests of the altitude guidance and its command filter (mfv_jsb.control.guidance)."""

import math

import numpy as np
import pytest
from scipy.linalg import expm

from mfv_jsb.control.guidance import (
    AltitudeGuidance,
    GuidanceState,
    _zoh,
    guidance_step,
    initial_guidance_state,
)


def run(params, h_of, hd_of, dt, t_end, theta0=0.0):
    """Run the guidance open loop; returns arrays t, theta_d, theta_d', theta_d'' and the last state."""
    state = initial_guidance_state(params, theta0)
    n = round(t_end / dt)
    out = np.empty((n, 4))
    for k in range(n):
        t = k * dt
        th, thd, thdd, state = guidance_step(params, state, h_of(t), hd_of(t), dt)
        out[k] = (t, th, thd, thdd)
    return out[:, 0], out[:, 1], out[:, 2], out[:, 3], state


def test_defaults_and_initial_state():
    g = AltitudeGuidance(k_p=0.018, k_i=1e-5)
    assert g.theta_e == pytest.approx(math.radians(2.0))
    assert (g.wn, g.zeta) == (4.0, 1.0)
    assert initial_guidance_state(g, 0.03) == GuidanceState(0.0, 0.03, 0.0)


@pytest.mark.parametrize("field, kwargs", [
    ("wn", dict(wn=0.0)), ("zeta", dict(zeta=-1.0)), ("integral_limit", dict(integral_limit=0.0)),
    ("k_p", dict(k_p=-0.1)), ("k_i", dict(k_i=float("nan"))),
])
def test_validation_names_field(field, kwargs):
    base = dict(k_p=0.018, k_i=1e-5)
    base.update(kwargs)
    with pytest.raises(ValueError, match=field):
        AltitudeGuidance(**base)


@pytest.mark.parametrize("zeta", [0.5, 1.0, 1.0 + 1e-9, 1.7])
@pytest.mark.parametrize("dt", [0.01, 0.3])
def test_zoh_matches_matrix_exponential(zeta, dt):
    wn = 4.0
    a = np.array([[0.0, 1.0, 0.0], [-wn**2, -2 * zeta * wn, wn**2], [0.0, 0.0, 0.0]])
    e = expm(a * dt)
    p11, p12, p21, p22, g1, g2 = _zoh(wn, zeta, dt)
    np.testing.assert_allclose([[p11, p12, g1], [p21, p22, g2]], e[:2], rtol=1e-10, atol=1e-12)


def test_steady_state_is_theta_e():
    g = AltitudeGuidance(k_p=0.018, k_i=1e-5)
    t, th, thd, thdd, state = run(g, lambda t: 3000.0, lambda t: 3000.0, 0.01, 10.0, theta0=0.1)
    assert th[0] == 0.1  # starts at the aircraft's pitch
    assert th[-1] == pytest.approx(g.theta_e, abs=1e-12)
    assert abs(thd[-1]) < 1e-12 and abs(thdd[-1]) < 1e-12
    assert state.integral == 0.0
    assert np.all(np.diff(th) <= 0.0)  # zeta = 1: monotone, no overshoot


def test_sign_climb_command_pitches_up():
    g = AltitudeGuidance(k_p=0.018, k_i=0.0)
    _, th, _, _, _ = run(g, lambda t: 3000.0, lambda t: 3010.0, 0.01, 5.0, theta0=g.theta_e)
    assert th[-1] == pytest.approx(g.theta_e + 0.018 * 10.0, rel=1e-3)


@pytest.mark.parametrize("zeta", [1.0, 0.7])
def test_ramp_lag(zeta):
    """A ramp in h_d (h held) makes theta_raw a ramp of slope k_p r; a unit-DC-gain second-order
    filter lags it by 2 zeta / wn seconds, plus dt/2 from the zero-order hold."""
    k_p, r, dt = 0.018, 3.0, 0.01
    g = AltitudeGuidance(k_p=k_p, k_i=0.0, zeta=zeta)
    t, th, thd, _, _ = run(g, lambda t: 3000.0, lambda t: 3000.0 + r * t, dt, 20.0, theta0=g.theta_e)
    theta_raw = g.theta_e + k_p * r * t
    lag = theta_raw[-1] - th[-1]
    expected = k_p * r * (2 * zeta / g.wn + dt / 2)
    assert lag == pytest.approx(expected, rel=1e-3)
    # at the sample instants the held staircase input leaves a ~1e-4 relative ripple in theta_d'
    assert thd[-1] == pytest.approx(k_p * r, rel=1e-3)


H_AMP, H_W, HD_AMP, HD_W = 5.0, 0.3, 20.0, 0.8


def sine_case(dt, t_end=20.0):
    g = AltitudeGuidance(k_p=0.018, k_i=1e-5)
    return run(g, lambda t: 3000.0 + H_AMP * math.sin(H_W * t),
               lambda t: 3000.0 + HD_AMP * math.sin(HD_W * t), dt, t_end, theta0=0.05)


def test_outputs_consistent_with_finite_differences():
    """theta_d' and theta_d'' against central differences of theta_d and theta_d'.

    theta_d' is continuous: central differences match it to 1e-3 of its peak. theta_d'' is the
    right-hand limit at t_k (it jumps by wn^2 (u_k - u_{k-1}) where the held input u = theta_raw
    steps), so the central difference of theta_d' must equal the mean of its left and right
    limits, to 5e-3 of the peak of theta_d'' (observed 2.5e-3, in the initial transient)."""
    dt = 0.01
    g = AltitudeGuidance(k_p=0.018, k_i=1e-5)
    t, th, thd, thdd, _ = sine_case(dt)
    e_h = H_AMP * np.sin(H_W * t) - HD_AMP * np.sin(HD_W * t)
    integral = np.concatenate(([0.0], np.cumsum(e_h * dt)[:-1]))
    u = g.theta_e - g.k_p * e_h - g.k_i * integral
    fd1 = (th[2:] - th[:-2]) / (2 * dt)
    fd2 = (thd[2:] - thd[:-2]) / (2 * dt)
    assert np.max(np.abs(fd1 - thd[1:-1])) < 1e-3 * np.max(np.abs(thd))
    mean_limits = thdd[1:-1] - 0.5 * g.wn**2 * (u[1:-1] - u[:-2])
    assert np.max(np.abs(fd2 - mean_limits)) < 5e-3 * np.max(np.abs(thdd))
    # the jump is not negligible here, so the comparison above is not vacuous
    assert np.max(np.abs(fd2 - thdd[1:-1])) > 1e-2 * np.max(np.abs(thdd))


def test_dt_and_half_dt_agree():
    """Same response at dt and dt/2. The filter is exact for a held input, so only the hold of a
    time-varying input differs: halving dt removes dt/4 of hold delay, ~ (dt/4) max|theta_raw'|
    = 7e-4 rad here (a fast, large input: theta_d peaks at 0.46 rad). Tolerance 1.5e-3 rad on
    theta_d and 1.5e-3 rad/s on theta_d' at dt = 0.01 s, and the gap must halve with dt
    (first order, ratio within 1.8-2.2)."""
    runs = {dt: sine_case(dt) for dt in (0.01, 0.005, 0.0025)}
    t1, th1, thd1 = runs[0.01][:3]
    t2, th2, thd2 = runs[0.005][:3]
    th4 = runs[0.0025][1]
    np.testing.assert_allclose(t2[::2], t1, atol=1e-12)
    gap1 = np.max(np.abs(th2[::2] - th1))
    gap2 = np.max(np.abs(th4[::2] - th2))
    assert gap1 < 1.5e-3
    assert np.max(np.abs(thd2[::2] - thd1)) < 1.5e-3
    assert 1.8 < gap1 / gap2 < 2.2


def test_constant_input_is_exact_at_any_dt():
    """With a constant input the ZOH discretisation is exact: dt and dt/2 agree to rounding."""
    g = AltitudeGuidance(k_p=0.018, k_i=0.0, zeta=0.6)
    _, th1, _, _, _ = run(g, lambda t: 3000.0, lambda t: 3005.0, 0.02, 3.0)
    _, th2, _, _, _ = run(g, lambda t: 3000.0, lambda t: 3005.0, 0.01, 3.0)
    np.testing.assert_allclose(th2[::2], th1, rtol=0, atol=1e-13)


def test_integral_rule_and_anti_windup():
    g = AltitudeGuidance(k_p=0.0, k_i=1e-5, integral_limit=100.0)
    state = initial_guidance_state(g, 0.0)
    th, _, thdd, state = guidance_step(g, state, 3010.0, 3000.0, 0.5)
    assert state.integral == pytest.approx(5.0)  # left rectangle: e_h * dt
    assert thdd == pytest.approx(g.wn**2 * g.theta_e)  # integral was 0 when the output was formed
    for _ in range(100):
        _, _, _, state = guidance_step(g, state, 3010.0, 3000.0, 0.5)
    assert state.integral == 100.0
    for _ in range(300):
        _, _, _, state = guidance_step(g, state, 2990.0, 3000.0, 0.5)
    assert state.integral == -100.0
