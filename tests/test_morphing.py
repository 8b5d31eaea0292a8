import math

import pytest

from mfv_jsb.mission.morphing import MorphingSchedule, linear_ramp, xi_at, xi_rate_at


def test_paper_default_linear_ramp():
    s = MorphingSchedule()
    assert (s.kind, s.t_start, s.t_end, s.xi_start, s.xi_end) == ("linear", 10.0, 60.0, 0.0, 1.0)
    assert [xi_at(s, t) for t in (0.0, 10.0, 35.0, 60.0, 100.0)] == pytest.approx([0, 0, 0.5, 1, 1])
    assert xi_rate_at(s, 5.0) == 0.0
    assert xi_rate_at(s, 35.0) == pytest.approx(1 / 50)
    assert xi_rate_at(s, 61.0) == 0.0


@pytest.mark.parametrize("kind", ["linear", "smooth", "retraction"])
def test_ramps_continuous_and_monotone(kind):
    s = MorphingSchedule(kind=kind)
    ts = [i * 0.01 for i in range(8001)]
    xs = [xi_at(s, t) for t in ts]
    assert max(abs(b - a) for a, b in zip(xs, xs[1:])) < 0.01 * 0.04  # no jump
    sign = 1 if s.xi_end > s.xi_start else -1
    assert all(sign * (b - a) >= 0 for a, b in zip(xs, xs[1:]))
    assert xs[0] == s.xi_start and xs[-1] == s.xi_end
    for t in (math.nextafter(10.0, 0), 10.0, math.nextafter(60.0, 100.0)):
        assert 0.0 <= xi_at(s, t) <= 1.0


def test_smooth_is_c1():
    s = MorphingSchedule(kind="smooth")
    assert xi_at(s, 35.0) == pytest.approx(0.5)
    # rate vanishes at both ends: continuous with the constant parts
    assert xi_rate_at(s, 10.0 + 1e-9) == pytest.approx(0.0, abs=1e-9)
    assert xi_rate_at(s, 60.0) == pytest.approx(0.0, abs=1e-12)
    assert xi_rate_at(s, 35.0) == pytest.approx(1.5 / 50)  # smoothstep peak 3/2 slope
    # rate is the derivative of xi, and is continuous
    h = 1e-6
    ts = [10.0 + 0.5 * i for i in range(1, 100)]
    for t in ts:
        assert xi_rate_at(s, t) == pytest.approx((xi_at(s, t + h) - xi_at(s, t - h)) / (2 * h), abs=1e-6)
    rates = [xi_rate_at(s, 9.0 + 0.001 * i) for i in range(52001)]
    assert max(abs(b - a) for a, b in zip(rates, rates[1:])) < 1e-5


def test_linear_ramp_rate_is_not_continuous_but_smooth_is():
    lin, smo = MorphingSchedule(), MorphingSchedule(kind="smooth")
    assert xi_rate_at(lin, 10.001) - xi_rate_at(lin, 9.999) == pytest.approx(0.02)
    assert abs(xi_rate_at(smo, 10.001) - xi_rate_at(smo, 9.999)) < 1e-5


def test_retraction_and_hold():
    r = MorphingSchedule(kind="retraction", t_start=20.0, t_end=40.0)
    assert (r.xi_start, r.xi_end) == (1.0, 0.0)
    assert [xi_at(r, t) for t in (0.0, 30.0, 50.0)] == pytest.approx([1.0, 0.5, 0.0])
    assert xi_rate_at(r, 30.0) == pytest.approx(-0.05)
    h = MorphingSchedule(kind="hold", xi_start=0.4)
    assert h.xi_end == 0.4
    assert {xi_at(h, t) for t in (0.0, 10.0, 35.0, 200.0)} == {0.4}
    assert xi_rate_at(h, 35.0) == 0.0
    assert xi_at(MorphingSchedule(kind="hold"), 35.0) == 0.0


def test_custom_endpoints():
    s = MorphingSchedule(t_start=0.0, t_end=4.0, xi_start=0.2, xi_end=0.6)
    assert xi_at(s, 1.0) == pytest.approx(0.3)
    assert xi_rate_at(s, 1.0) == pytest.approx(0.1)


def test_linear_ramp_step_when_degenerate():
    assert linear_ramp(5.0, 5.0, 5.0) == (0.0, 0.0)
    assert linear_ramp(5.0 + 1e-12, 5.0, 5.0) == (1.0, 0.0)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(kind="flap"), "kind"),
        (dict(xi_end=1.5), "xi_end"),
        (dict(xi_start=-0.1), "xi_start"),
        (dict(xi_start=math.nan), "xi_start"),
        (dict(t_start=60.0, t_end=60.0), "t_end"),
        (dict(t_end=math.inf), "t_end"),
        (dict(kind="retraction", xi_start=0.0, xi_end=1.0), "xi_end"),
        (dict(kind="hold", xi_start=0.2, xi_end=0.3), "xi_end"),
    ],
)
def test_validation_names_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        MorphingSchedule(**kwargs)
