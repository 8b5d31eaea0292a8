"""Tests of the three control laws (SMC+PPC, SMC, SMC-RL), their presets and the registry.

Each law is checked against its closed-loop sliding dynamics on a synthetic plant
``theta'' = f1 + g1 delta_e + d1``, ``V' = f2 + g2 throttle + d2``:

* SMC+PPC: s1' = -k1 s1 - M3 eta1 sat(s1) + M3 d1 (Eq. 26, e1 and d1 in degrees) and
  s2' = -k2 s2 + c2 (d_lo + d_hi) mu2 / (2 P) (d2 - eta2 sat(s2)) (Eq. 42);
* SMC: s1' = -k1 sat(s1) + d1, s2' = -k2 sat(s2) + c2 d2;
* SMC-RL: s1' = -rho1 sat(s1) - k1 s1 + d1, s2' = -rho2 sat(s2) - k2 s2 + c2 d2.
"""

import math
import random

import pytest

from mfv_jsb.control import CONTROLLERS, preset, smc, smc_ppc, smc_rl
from mfv_jsb.control.common import Command, Subsystems, Tracking, sat
from mfv_jsb.control.guidance import AltitudeGuidance
from mfv_jsb.control.ppc import transform

DEG = 180.0 / math.pi

ALL_CASES = [
    ("smc_ppc", "paper-scenario1"),
    ("smc_ppc", "paper-scenario2"),
    ("smc_ppc", "strict"),
    ("smc", "paper-scenario2"),
    ("smc_rl", "paper-scenario2"),
]


def sliding_rates(name, p, tr, sub, cmd, d1, d2):
    """(s1', s2') computed from the plant (analytic), and (s1', s2') the law promises."""
    e1_ddot = sub.f1 + sub.g1 * cmd.delta_e + d1 - tr.theta_d_ddot
    e2_dot = sub.f2 + sub.g2 * cmd.throttle + d2 - tr.V_d_dot
    s1, s2 = cmd.s1, cmd.s2
    if name == "smc_ppc":
        x = transform(p.attitude, tr.t, DEG * tr.e1, DEG * tr.e1_dot)
        y = transform(p.velocity, tr.t, tr.e2, e2_dot)
        plant = (p.c1 * x.eps_dot + x.M1 + x.M2 + x.M3 * DEG * e1_ddot, p.c2 * y.eps_dot)
        v, mu = p.velocity, p.velocity.mu(tr.t)
        big_p = (v.delta_lo * mu + tr.e2) * (v.delta_hi * mu - tr.e2)
        law = (
            -p.k1 * s1 - x.M3 * p.eta1 * sat(s1, p.w1) + x.M3 * DEG * d1,  # Eq. 26
            -p.k2 * s2
            + p.c2 * (v.delta_lo + v.delta_hi) * mu / (2 * big_p) * (d2 - p.eta2 * sat(s2, p.w2)),
        )
        scale = (abs(p.c1 * x.eps_dot) + abs(x.M1) + abs(x.M2) + abs(x.M3 * DEG * e1_ddot),
                 abs(p.c2 * y.eps_dot) + abs(law[1]))
    else:
        plant = (p.c1 * tr.e1_dot + e1_ddot, p.c2 * e2_dot)
        if name == "smc":
            law = (-p.k1 * sat(s1, p.w1) + d1, -p.k2 * sat(s2, p.w2) + p.c2 * d2)
        else:
            law = (-p.rho1 * sat(s1, p.w1) - p.k1 * s1 + d1,
                   -p.rho2 * sat(s2, p.w2) - p.k2 * s2 + p.c2 * d2)
        scale = (abs(p.c1 * tr.e1_dot) + abs(e1_ddot), abs(plant[1]) + abs(law[1]))
    return plant, law, scale


def random_case(rng, name, p):
    t = rng.uniform(0.0, 40.0)
    if name == "smc_ppc":
        a, v = p.attitude, p.velocity
        wide = rng.random() < 0.5  # half inside +-mu, half anywhere in the guaranteed band
        f_a = 0.95 * (min(a.delta_lo, a.delta_hi) if wide else 1.0)
        f_v = 0.95 * (min(v.delta_lo, v.delta_hi) if wide else 1.0)
        e1 = rng.uniform(-f_a, f_a) * a.mu(t) / DEG
        e2 = rng.uniform(-f_v, f_v) * v.mu(t)
    else:
        e1 = rng.uniform(-0.2, 0.2)
        e2 = rng.uniform(-1.0, 1.0)
    tr = Tracking(t, e1, rng.uniform(-0.3, 0.3), rng.uniform(-0.5, 0.5), e2, rng.uniform(-0.5, 0.5))
    sub = Subsystems(rng.uniform(-5, 5), rng.uniform(-30, -5), rng.uniform(-3, 3), rng.uniform(1, 2))
    return tr, sub, rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05)


@pytest.mark.parametrize("name, preset_name", ALL_CASES)
def test_sliding_identity_at_random_states(name, preset_name):
    """The plant's s1', s2' under the command equal the promised reaching dynamics, to 1e-9
    relative to the terms summed. Samples cover |s| inside and outside the boundary layer."""
    control, _ = CONTROLLERS[name]
    p = preset(name, preset_name)
    rng = random.Random(1234)
    in_layer = [0, 0]
    for _ in range(400):
        tr, sub, d1, d2 = random_case(rng, name, p)
        cmd = control(p, tr, sub)
        assert isinstance(cmd, Command)
        assert not cmd.breached1 and not cmd.breached2
        plant, law, scale = sliding_rates(name, p, tr, sub, cmd, d1, d2)
        for i in range(2):
            assert abs(plant[i] - law[i]) <= 1e-9 * max(scale[i], 1e-12), (i, tr, sub)
        in_layer[0] += abs(cmd.s1) <= p.w1
        in_layer[1] += abs(cmd.s2) <= p.w2
        if name != "smc_ppc":
            assert (cmd.eps1, cmd.eps2) == (0.0, 0.0)
    assert 0 < in_layer[0] < 400 or name == "smc_ppc"  # both sat regimes seen (baselines)
    assert in_layer[1] < 400  # s2 outside the layer at least once


def test_ppc_identity_fails_if_degrees_are_dropped():
    """Teeth: the same check with e1 in radians (no conversion) does not hold."""
    p = smc_ppc.PRESETS["paper-scenario2"]
    tr = Tracking(2.0, math.radians(1.0), 0.05, 0.1, 0.02, 0.0)
    sub = Subsystems(1.0, -20.0, 0.5, 1.7)
    cmd = smc_ppc.control(p, tr, sub)
    e1_ddot = sub.f1 + sub.g1 * cmd.delta_e - tr.theta_d_ddot
    x = transform(p.attitude, tr.t, tr.e1, tr.e1_dot)  # radians: wrong units
    s1 = p.c1 * x.eps + x.eps_dot
    s1_dot = p.c1 * x.eps_dot + x.M1 + x.M2 + x.M3 * e1_ddot
    assert abs(s1_dot - (-p.k1 * s1 - x.M3 * p.eta1 * sat(s1, p.w1))) > 1e-3


# ----------------------------------------------------------------------------- time simulation


def theta_d(t):
    return 0.05 + 0.02 * math.sin(0.5 * t), 0.01 * math.cos(0.5 * t), -0.005 * math.sin(0.5 * t)


def v_d(t):
    return 50.0 + 0.2 * math.sin(0.3 * t), 0.06 * math.cos(0.3 * t)


def disturbances(t):  # the paper's d1 [rad/s^2], d2 [m/s^2]
    return 0.05 * math.exp(-0.01 * t) * math.cos(0.1 * t), 0.05 * math.exp(-0.02 * t) * math.sin(0.1 * t)


def closed_loop(control, p, x, t):
    """Synthetic plant with the law in the loop; returns (x', command, tracking)."""
    theta, q, v = x
    th, th_dot, th_ddot = theta_d(t)
    vd, vd_dot = v_d(t)
    tr = Tracking(t, theta - th, q - th_dot, th_ddot, v - vd, vd_dot)
    sub = Subsystems(-2.0 * q - 4.0 * (theta - 0.03), -15.0, -0.1 * (v - 50.0) - 0.5, 1.7)
    cmd = control(p, tr, sub)
    d1, d2 = disturbances(t)
    return (q, sub.f1 + sub.g1 * cmd.delta_e + d1, sub.f2 + sub.g2 * cmd.throttle + d2), cmd, tr, sub


@pytest.mark.parametrize("name, preset_name", ALL_CASES)
def test_time_simulation_sliding_variables(name, preset_name):
    """RK4 (dt = 1 ms, law evaluated at every stage, i.e. continuous-time control) for 5 s from
    e1 = 3 deg, e2 = 0.3 m/s. Checks: 4th-order central differences of logged s1, s2 (the
    baselines' boundary layers have poles near 50 rad/s) match the promised
    reaching dynamics to 1e-6 of their peak (skipping the steps where |s| crosses the boundary
    layer, where s'' jumps); |s| ends below 25 % of |s(0)|; no breach."""
    control, _ = CONTROLLERS[name]
    p = preset(name, preset_name)
    dt, n = 1e-3, 5000
    x = (theta_d(0.0)[0] + math.radians(3.0), theta_d(0.0)[1], v_d(0.0)[0] + 0.3)
    log = []
    for k in range(n + 1):
        t = k * dt
        k1, cmd, tr, sub = closed_loop(control, p, x, t)
        d1, d2 = disturbances(t)
        _, law, _ = sliding_rates(name, p, tr, sub, cmd, d1, d2)
        log.append((cmd.s1, cmd.s2, law[0], law[1], cmd.breached1 or cmd.breached2))
        k2 = closed_loop(control, p, tuple(a + 0.5 * dt * b for a, b in zip(x, k1)), t + 0.5 * dt)[0]
        k3 = closed_loop(control, p, tuple(a + 0.5 * dt * b for a, b in zip(x, k2)), t + 0.5 * dt)[0]
        k4 = closed_loop(control, p, tuple(a + dt * b for a, b in zip(x, k3)), t + dt)[0]
        x = tuple(a + dt / 6 * (b1 + 2 * b2 + 2 * b3 + b4) for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4))
    assert not any(row[4] for row in log)
    for i in range(2):
        s = [row[i] for row in log]
        law = [row[2 + i] for row in log]
        peak = max(abs(v) for v in law)
        w = (p.w1, p.w2)[i]
        smooth = [k for k in range(2, n - 1) if (abs(s[k - 2]) - w) * (abs(s[k + 2]) - w) > 0]
        assert len(smooth) >= n - 10
        err = max(abs((s[k - 2] - 8 * s[k - 1] + 8 * s[k + 1] - s[k + 2]) / (12 * dt) - law[k])
                  for k in smooth)
        assert err < 1e-6 * peak, (i, err, peak)  # observed 1e-11 to 2e-7
        assert abs(s[-1]) < 0.25 * abs(s[0]), (i, s[0], s[-1])


# ----------------------------------------------------------------------------- breach, presets


def test_ppc_breach_gives_finite_command_and_flags():
    p = smc_ppc.PRESETS["strict"]
    sub = Subsystems(1.0, -20.0, 0.5, 1.7)
    mu1_rad = p.attitude.mu(0.0) / DEG
    for e1, e2 in ((2 * mu1_rad, 0.0), (0.0, -p.velocity.mu(0.0)), (-mu1_rad, 10.0)):
        cmd = smc_ppc.control(p, Tracking(0.0, e1, 0.0, 0.0, e2, 0.0), sub)
        assert all(math.isfinite(v) for v in cmd[:6])
        assert cmd.breached1 == (abs(e1) >= 0.999 * mu1_rad)
        assert cmd.breached2 == (abs(e2) >= 0.999 * p.velocity.mu(0.0))
    inside = smc_ppc.control(p, Tracking(0.0, 0.5 * mu1_rad, 0.0, 0.0, 0.0, 0.0), sub)
    assert not inside.breached1 and not inside.breached2


def test_smc_ppc_presets_carry_paper_values():
    s1 = smc_ppc.PRESETS["paper-scenario1"]
    assert (s1.c1, s1.c2, s1.k1, s1.k2, s1.eta1, s1.eta2, s1.w1, s1.w2) == (8, 0.2, 15, 5, 0.06, 0.06, 0.2, 0.2)
    assert (s1.attitude.mu0, s1.attitude.mu_inf, s1.attitude.kappa) == (4.58, 0.86, 0.1)
    assert (s1.attitude.delta_lo, s1.attitude.delta_hi) == (100, 99.95)
    assert (s1.velocity.mu0, s1.velocity.mu_inf, s1.velocity.kappa) == (0.5, 0.104, 0.4)
    assert (s1.velocity.delta_lo, s1.velocity.delta_hi) == (100, 100.1)
    assert (s1.guidance.k_p, s1.guidance.k_i) == (0.018, 1e-5)
    s2 = smc_ppc.PRESETS["paper-scenario2"]
    assert (s2.c1, s2.attitude.mu_inf, s2.velocity.mu_inf) == (12, 0.57, 0.084)
    assert (s2.c2, s2.k1, s2.k2, s2.eta1, s2.attitude.mu0, s2.velocity.kappa) == (0.2, 15, 5, 0.06, 4.58, 0.4)
    st = smc_ppc.PRESETS["strict"]
    assert (st.attitude.delta_lo, st.attitude.delta_hi) == (1.0, 0.9995)
    assert (st.velocity.delta_lo, st.velocity.delta_hi) == (1.0, 1.001)
    assert (st.c1, st.attitude.mu_inf, st.velocity.mu_inf) == (12, 0.57, 0.084)


def test_baseline_presets_carry_paper_values():
    s = smc.PRESETS["paper-scenario2"]
    assert (s.c1, s.c2, s.k1, s.k2, s.w1, s.w2) == (0.8, 10, 2.5, 10, 0.2, 0.2)
    assert (s.guidance.k_p, s.guidance.k_i) == (0.004, 1e-5)
    r = smc_rl.PRESETS["paper-scenario2"]
    assert (r.rho1, r.rho2, r.c1, r.c2, r.k1, r.k2, r.w1, r.w2) == (0.1, 0.06, 2, 8, 3.5, 12, 0.2, 0.2)
    assert (r.guidance.k_p, r.guidance.k_i) == (0.0045, 1e-5)
    for params in (s, r, smc_ppc.PRESETS["paper-scenario1"]):
        assert params.guidance.theta_e == pytest.approx(math.radians(2.0))


def test_registry_and_preset_lookup():
    assert set(CONTROLLERS) == {"smc_ppc", "smc", "smc_rl"}
    assert preset("smc_rl", "paper-scenario2") is smc_rl.PRESETS["paper-scenario2"]
    with pytest.raises(KeyError, match="smc_ppc"):
        preset("pid", "paper-scenario2")
    with pytest.raises(KeyError, match="paper-scenario1.*strict"):
        preset("smc_ppc", "nope")


@pytest.mark.parametrize("factory, field", [
    (lambda: smc.SmcParams(0.8, 10, 0.0, 10, 0.2, 0.2, AltitudeGuidance(0.004, 1e-5)), "k1"),
    (lambda: smc_rl.SmcRlParams(2, 8, 0.1, -0.06, 3.5, 12, 0.2, 0.2, AltitudeGuidance(0.0045, 1e-5)), "rho2"),
    (lambda: smc_ppc.SmcPpcParams(
        smc_ppc.PRESETS["strict"].attitude, smc_ppc.PRESETS["strict"].velocity,
        12, 0.2, 15, 5, 0.06, 0.06, float("nan"), 0.2, AltitudeGuidance(0.018, 1e-5)), "w1"),
])
def test_param_validation_names_field(factory, field):
    with pytest.raises(ValueError, match=field):
        factory()


def test_presets_are_frozen():
    with pytest.raises(AttributeError):
        smc_ppc.PRESETS["strict"].c1 = 1.0  # type: ignore[misc]
