import math

import pytest

from mfv_jsb.mission.faults import (
    ActuatorFault,
    ActuatorLimits,
    Bias,
    FaultSet,
    apply_faults,
    classify,
    fault_events,
    paper_case,
)

WIDE = ActuatorLimits(de_min_rad=-10.0, de_max_rad=10.0, throttle_min=-10.0, throttle_max=10.0)


def test_loe_switches_exactly_at_onset():
    f = ActuatorFault(lambda_=0.8, t_loe=30.0)
    assert f.apply(math.nextafter(30.0, 0.0), 0.1) == 0.1
    assert f.apply(30.0, 0.1) == pytest.approx(0.08)
    assert f.apply(100.0, -0.2) == pytest.approx(-0.16)


def test_bias_switches_exactly_at_onset_and_uses_absolute_time():
    f = ActuatorFault(bias=Bias("cos", 0.05, 0.01), t_bias=50.0)
    assert f.apply(math.nextafter(50.0, 0.0), 0.0) == 0.0
    assert f.r_at(49.999) == 0 and f.r_at(50.0) == 1
    # absolute time: 0.05 cos(0.01 * 50), not 0.05 cos(0)
    assert f.apply(50.0, 0.0) == pytest.approx(0.05 * math.cos(0.5))
    assert f.apply(80.0, 0.1) == pytest.approx(0.1 + 0.05 * math.cos(0.8))


@pytest.mark.parametrize(
    "bias, t, expected",
    [
        (Bias("cos", 0.5, 0.01), 100.0, 0.5 * math.cos(1.0)),
        (Bias("sin", 0.5, 0.01), 100.0, 0.5 * math.sin(1.0)),
        (Bias("sin", 2.0, 1.0, phase_rad=math.pi / 2), 0.0, 2.0),
        (Bias("const", -0.3, 5.0), 7.0, -0.3),
    ],
)
def test_bias_shapes(bias, t, expected):
    assert bias.value(t) == pytest.approx(expected)


def test_loe_and_bias_combine():
    fs = FaultSet(elevator=ActuatorFault(0.75, 30.0, Bias("const", 0.01), 50.0))
    u_e, u_t, _, _ = apply_faults(fs, WIDE, 60.0, 0.2, 0.4)
    assert u_e == pytest.approx(0.75 * 0.2 + 0.01)
    assert u_t == 0.4  # healthy throttle untouched


def test_limits_hold_after_fault_and_flag_saturation():
    lim = ActuatorLimits()
    # bias pushes a legal command beyond +20 deg
    fs = FaultSet(
        elevator=ActuatorFault(bias=Bias("const", math.radians(5.0))),
        throttle=ActuatorFault(bias=Bias("const", 0.5)),
    )
    u_e, u_t, sat_e, sat_t = apply_faults(fs, lim, 1.0, math.radians(18.0), 0.7)
    assert u_e == pytest.approx(math.radians(20.0)) and sat_e
    assert u_t == 1.0 and sat_t
    u_e, u_t, sat_e, sat_t = apply_faults(fs, lim, 1.0, math.radians(-30.0), -0.8)
    assert u_e == pytest.approx(math.radians(-20.0)) and sat_e
    assert u_t == 0.0 and sat_t
    # inside the limits: not flagged; exactly at a limit: not flagged
    u_e, u_t, sat_e, sat_t = apply_faults(FaultSet(), lim, 1.0, math.radians(20.0), 0.5)
    assert (sat_e, sat_t) == (False, False) and u_e == math.radians(20.0)


def test_limits_apply_after_loe():
    # LOE scales first: a 24 deg command becomes 19.2 deg, not 20 * 0.8 = 16 deg
    fs = FaultSet(elevator=ActuatorFault(lambda_=0.8))
    u_e, _, sat_e, _ = apply_faults(fs, ActuatorLimits(), 0.0, math.radians(24.0), 0.5)
    assert u_e == pytest.approx(math.radians(19.2)) and not sat_e


def test_nan_passes_through():
    u_e, _, sat_e, _ = apply_faults(FaultSet(), ActuatorLimits(), 0.0, math.nan, 0.5)
    assert math.isnan(u_e) and not sat_e


@pytest.mark.parametrize(
    "lam, r, expected",
    [
        (1.0, 0, "healthy"),
        (0.8, 0, "loss of effectiveness"),
        (0.0, 0, "loss of effectiveness"),
        (1.0, 1, "time-varying bias"),
        (0.75, 1, "loss of effectiveness and bias"),
    ],
)
def test_table1_classification(lam, r, expected):
    assert classify(lam, r) == expected


def test_kind_at_follows_onsets():
    f = paper_case(2).elevator
    assert [f.kind_at(t) for t in (0.0, 30.0, 50.0)] == [
        "healthy", "loss of effectiveness", "loss of effectiveness and bias"]


@pytest.mark.parametrize("lam, r", [(1.1, 0), (-0.1, 0), (0.5, 2)])
def test_classify_rejects_out_of_range(lam, r):
    with pytest.raises(ValueError):
        classify(lam, r)


@pytest.mark.parametrize(
    "n, lam_e, lam_t, a",
    [(1, 1.0, 1.0, 0.0), (2, 0.8, 1.0, 0.5), (3, 0.9, 0.8, 0.6), (4, 0.85, 0.85, 0.7), (5, 0.75, 0.75, 0.5)],
)
def test_paper_cases(n, lam_e, lam_t, a):
    fs = paper_case(n)
    assert fs.elevator.lambda_ == lam_e and fs.throttle.lambda_ == lam_t
    assert fs.elevator.t_loe == 30.0 and fs.elevator.t_bias == 50.0
    if a == 0.0:
        assert fs.elevator.bias is None and fs.throttle.bias is None
    else:
        assert fs.elevator.bias == Bias("cos", a / 10.0, 0.01)
        assert fs.throttle.bias == Bias("cos", a, 0.01)
    # before 30 s every case is healthy
    assert apply_faults(fs, WIDE, 29.99, 0.1, 0.5)[:2] == (0.1, 0.5)


def test_paper_case_2_values_at_60s():
    u_e, u_t, _, _ = apply_faults(paper_case(2), WIDE, 60.0, 0.1, 0.4)
    assert u_e == pytest.approx(0.8 * 0.1 + 0.05 * math.cos(0.6))
    assert u_t == pytest.approx(0.4 + 0.5 * math.cos(0.6))


def test_paper_case_rejects_unknown():
    with pytest.raises(ValueError, match="paper case"):
        paper_case(6)


def test_fault_events_sorted_and_filtered():
    ev = fault_events(paper_case(3))
    assert [(e.t, e.actuator, e.kind) for e in ev] == [
        (30.0, "elevator", "loss of effectiveness"),
        (30.0, "throttle", "loss of effectiveness"),
        (50.0, "elevator", "time-varying bias"),
        (50.0, "throttle", "time-varying bias"),
    ]
    assert "0.06 cos(0.01 t) rad" in ev[2].description
    # case 2: healthy throttle LOE gives no event; case 1: none at all
    assert [(e.t, e.actuator) for e in fault_events(paper_case(2))] == [
        (30.0, "elevator"), (50.0, "elevator"), (50.0, "throttle")]
    assert fault_events(paper_case(1)) == []
    # out-of-order onsets come back sorted; never-onset faults are left out
    fs = FaultSet(ActuatorFault(0.5, 40.0), ActuatorFault(0.5, 5.0, Bias("const", 0.1), math.inf))
    assert [e.t for e in fault_events(fs)] == [5.0, 40.0]


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(lambda_=1.2), "lambda_"),
        (dict(lambda_=-0.1), "lambda_"),
        (dict(lambda_=math.nan), "lambda_"),
        (dict(t_loe=-1.0), "t_loe"),
        (dict(t_bias=math.nan), "t_bias"),
    ],
)
def test_actuator_fault_validation_names_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        ActuatorFault(**kwargs)


@pytest.mark.parametrize(
    "kwargs, field",
    [(dict(shape="square"), "shape"), (dict(amplitude=math.inf), "amplitude"), (dict(omega_rad_s=math.nan), "omega")],
)
def test_bias_validation_names_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        Bias(**kwargs)


def test_limits_validation():
    with pytest.raises(ValueError, match="de_min_rad"):
        ActuatorLimits(de_min_rad=0.5, de_max_rad=0.1)
    with pytest.raises(ValueError, match="throttle_max"):
        ActuatorLimits(throttle_max=math.nan)
    assert ActuatorLimits().de_max_rad == pytest.approx(math.radians(20.0))
