import math

import pytest

from mfv_jsb.mission.references import AltitudeProfile, SpeedReference, altitude_at, speed_at


@pytest.mark.parametrize(
    "t, h, hdot", [(0.0, 3000.0, 0.0), (10.0, 3000.0, 0.0), (35.0, 3075.0, 3.0), (60.0, 3150.0, 3.0),
                   (100.0, 3150.0, 0.0), (140.0, 3150.0, 0.0)]
)
def test_paper_altitude_profile(t, h, hdot):
    assert altitude_at(AltitudeProfile(), t) == pytest.approx((h, hdot))


def test_altitude_matches_paper_formula_and_is_continuous():
    p = AltitudeProfile()
    for t in (10.5, 22.0, 59.9):
        assert altitude_at(p, t)[0] == pytest.approx(2970.0 + 3.0 * t)
    for tb in (10.0, 60.0):
        a = altitude_at(p, math.nextafter(tb, 0.0))[0]
        b = altitude_at(p, math.nextafter(tb, 100.0))[0]
        assert abs(a - b) < 1e-9


def test_altitude_custom_and_no_climb():
    p = AltitudeProfile(h0=1000.0, t_climb_start=0.0, t_climb_end=20.0, climb_rate=-2.0)
    assert altitude_at(p, 10.0) == pytest.approx((980.0, -2.0))
    assert altitude_at(p, 30.0) == pytest.approx((960.0, 0.0))
    flat = AltitudeProfile(t_climb_start=math.inf, t_climb_end=math.inf)
    assert altitude_at(flat, 50.0) == (3000.0, 0.0)


def test_speed_constant_default():
    r = SpeedReference()
    assert speed_at(r, 0.0) == (50.0, 0.0)
    assert speed_at(r, 1e4) == (50.0, 0.0)


def test_speed_ramp_and_step():
    ramp = SpeedReference(V0=50.0, dV=5.0, t_start=20.0, t_end=30.0)
    assert speed_at(ramp, 20.0) == (50.0, 0.0)
    assert speed_at(ramp, 25.0) == pytest.approx((52.5, 0.5))
    assert speed_at(ramp, 31.0) == (55.0, 0.0)
    step = SpeedReference(dV=-3.0, t_start=20.0, t_end=20.0)
    assert speed_at(step, 20.0) == (50.0, 0.0)
    assert speed_at(step, 20.001) == (47.0, 0.0)


@pytest.mark.parametrize(
    "cls, kwargs, field",
    [
        (SpeedReference, dict(V0=0.0), "V0"),
        (SpeedReference, dict(V0=math.nan), "V0"),
        (SpeedReference, dict(dV=-60.0), "V0 \\+ dV"),
        (SpeedReference, dict(t_start=10.0, t_end=5.0), "end time"),
        (SpeedReference, dict(t_start=10.0), "end time"),
        (AltitudeProfile, dict(h0=math.inf), "h0"),
        (AltitudeProfile, dict(climb_rate=math.nan), "climb_rate"),
        (AltitudeProfile, dict(t_climb_start=-1.0), "start time"),
        (AltitudeProfile, dict(t_climb_end=5.0), "end time"),
    ],
)
def test_validation(cls, kwargs, field):
    with pytest.raises(ValueError, match=field):
        cls(**kwargs)
