"""Tests of the prescribed-performance envelope and error transformation (mfv_jsb.control.ppc)."""

import math

import pytest

from mfv_jsb.control.ppc import (
    BREACH_MARGIN,
    PerformanceEnvelope,
    S,
    transform,
)

# The two envelope shapes: the paper's delta ~ 100 and the strict delta ~ 1.
PAPER = PerformanceEnvelope(mu0=4.58, mu_inf=0.86, kappa=0.1, delta_lo=100.0, delta_hi=99.95)
STRICT = PerformanceEnvelope(mu0=0.5, mu_inf=0.084, kappa=0.4, delta_lo=1.0, delta_hi=1.001)
ENVELOPES = pytest.mark.parametrize("env", [PAPER, STRICT], ids=["delta100", "delta1"])


def test_mu_values_and_derivatives():
    env = PAPER
    assert env.mu(0.0) == pytest.approx(4.58)
    assert env.mu(1e4) == pytest.approx(0.86)
    h = 1e-4
    for t in (0.0, 3.0, 25.0):
        mu, mu_dot, mu_ddot = env.mu_derivs(t)
        assert (mu, mu_dot, mu_ddot) == pytest.approx((env.mu(t), env.mu_dot(t), env.mu_ddot(t)))
        assert mu_dot == pytest.approx((env.mu(t + h) - env.mu(t - h)) / (2 * h), rel=1e-7)
        assert mu_ddot == pytest.approx((env.mu_dot(t + h) - env.mu_dot(t - h)) / (2 * h), rel=1e-7)


def test_bands():
    lo, hi = PAPER.guaranteed_band(0.0)
    assert (lo, hi) == pytest.approx((-458.0, 99.95 * 4.58))
    assert PAPER.plotted_band(0.0) == pytest.approx((-4.58, 4.58))


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(mu0=1.0, mu_inf=2.0, kappa=0.1, delta_lo=1, delta_hi=1), "mu0"),
        (dict(mu0=1.0, mu_inf=0.0, kappa=0.1, delta_lo=1, delta_hi=1), "mu_inf"),
        (dict(mu0=1.0, mu_inf=0.5, kappa=0.0, delta_lo=1, delta_hi=1), "kappa"),
        (dict(mu0=1.0, mu_inf=0.5, kappa=0.1, delta_lo=-1, delta_hi=1), "delta_lo"),
        (dict(mu0=1.0, mu_inf=0.5, kappa=0.1, delta_lo=1, delta_hi=float("nan")), "delta_hi"),
    ],
)
def test_envelope_validation_names_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        PerformanceEnvelope(**kwargs)


@ENVELOPES
def test_inverse_roundtrip_over_band(env):
    t = 2.0
    mu = env.mu(t)
    lo, hi = env.guaranteed_band(t)
    n = 401
    for i in range(1, n):
        e = lo + (hi - lo) * i / n
        r = transform(env, t, e, 0.0)
        assert not r.breached
        assert mu * S(r.eps, env.delta_lo, env.delta_hi) == pytest.approx(e, rel=1e-9, abs=1e-12 * mu)
    assert transform(env, t, 0.0, 0.0).eps == pytest.approx(
        0.5 * math.log(env.delta_lo / env.delta_hi), abs=1e-15
    )


@ENVELOPES
def test_derivatives_match_finite_differences(env):
    """eps' and eps'' = M1 + M2 + M3 e'' against central differences of eps(t) along a smooth
    e(t) inside the band (sum of sines scaled with mu(t)). Tolerance: 1e-6 relative to the
    largest |eps'| (|eps''|) on the trajectory; the differences' own error is ~1e-8 at h = 1e-4."""

    def e_of(t):  # analytic e, e', e''
        env_t = 0.6 * min(env.delta_lo, env.delta_hi)
        mu, mu_d, mu_dd = env.mu_derivs(t)
        w = 0.6 * math.sin(1.3 * t) + 0.4 * math.sin(3.1 * t + 0.4)
        w_d = 0.6 * 1.3 * math.cos(1.3 * t) + 0.4 * 3.1 * math.cos(3.1 * t + 0.4)
        w_dd = -0.6 * 1.69 * math.sin(1.3 * t) - 0.4 * 9.61 * math.sin(3.1 * t + 0.4)
        return (env_t * mu * w, env_t * (mu_d * w + mu * w_d),
                env_t * (mu_dd * w + 2 * mu_d * w_d + mu * w_dd))

    h = 1e-4
    rows = []
    for k in range(60):
        t = 0.2 * k
        e, e_dot, e_ddot = e_of(t)
        r = transform(env, t, e, e_dot)
        assert not r.breached
        eps_p = transform(env, t + h, e_of(t + h)[0], 0.0).eps
        eps_m = transform(env, t - h, e_of(t - h)[0], 0.0).eps
        rows.append((r.eps_dot, (eps_p - eps_m) / (2 * h),
                     r.M1 + r.M2 + r.M3 * e_ddot, (eps_p - 2 * r.eps + eps_m) / (h * h),
                     r.M3 * e_ddot))
    scale1 = max(abs(row[1]) for row in rows)
    scale2 = max(abs(row[3]) for row in rows)
    assert scale1 > 0 and scale2 > 0
    for a1, fd1, a2, fd2, _ in rows:
        assert abs(a1 - fd1) < 1e-6 * scale1
        assert abs(a2 - fd2) < 1e-5 * scale2
    # The check has teeth: dropping M1 + M2 would fail it.
    assert max(abs(row[4] - row[3]) for row in rows) > 1e-2 * scale2


@ENVELOPES
@pytest.mark.parametrize("side", ["lo", "hi"])
@pytest.mark.parametrize("factor", [1.0, 1.0 - 0.1 * BREACH_MARGIN, 1.5, 1e6])
def test_breach_is_finite_and_flagged(env, side, factor):
    t = 5.0
    lo, hi = env.guaranteed_band(t)
    e = (lo if side == "lo" else hi) * factor
    r = transform(env, t, e, 3.0)
    assert r.breached is True
    values = (r.eps, r.eps_dot, r.M1, r.M2, r.M3, r.e)
    assert all(math.isfinite(v) for v in values)
    bound = lo if side == "lo" else hi
    assert r.e == pytest.approx((1 - BREACH_MARGIN) * bound, rel=1e-12)
    assert (r.eps > 0) == (side == "hi")


@ENVELOPES
def test_inside_not_breached(env):
    t = 5.0
    lo, hi = env.guaranteed_band(t)
    for e in (0.0, 0.999 * lo, 0.999 * hi, (1 - 2 * BREACH_MARGIN) * hi):
        r = transform(env, t, e, 0.0)
        assert r.breached is False
        assert r.e == e


def test_nan_error_is_flagged_not_propagated():
    r = transform(PAPER, 1.0, float("nan"), 0.0)
    assert r.breached and math.isfinite(r.eps)
