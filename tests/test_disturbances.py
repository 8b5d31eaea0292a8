import math

import numpy as np
import pytest

from mfv_jsb.mission.disturbances import Disturbance, disturbance, max_abs


def test_paper_values():
    d = Disturbance()
    for t in (0.0, 7.0, 33.3, 140.0):
        d1, d2 = disturbance(d, t)
        assert d1 == pytest.approx(0.05 * math.exp(-0.01 * t) * math.cos(0.1 * t))
        assert d2 == pytest.approx(0.05 * math.exp(-0.02 * t) * math.sin(0.1 * t))
    assert disturbance(d, 0.0) == (0.05, 0.0)


def test_none_and_scale():
    assert disturbance(Disturbance(kind="none"), 12.0) == (0.0, 0.0)
    assert max_abs(Disturbance(kind="none")) == (0.0, 0.0)
    d1, d2 = disturbance(Disturbance(scale=2.0), 12.0)
    r1, r2 = disturbance(Disturbance(), 12.0)
    assert (d1, d2) == pytest.approx((2 * r1, 2 * r2))


@pytest.mark.parametrize(
    "dist",
    [Disturbance(), Disturbance(d2_decay_per_s=0.0), Disturbance(scale=3.0, d2_decay_per_s=0.5, d2_omega_rad_s=2.0),
     Disturbance(d1_decay_per_s=0.2, d2_amplitude=-0.1)],
)
def test_bound_matches_dense_sampling(dist):
    t = np.linspace(0.0, 400.0, 400001)
    d = np.array([disturbance(dist, float(x)) for x in t[::10]])
    b1, b2 = max_abs(dist)
    # the bound holds and is tight
    assert np.max(np.abs(d[:, 0])) <= b1 + 1e-12
    assert np.max(np.abs(d[:, 1])) <= b2 + 1e-12
    assert np.max(np.abs(d[:, 0])) == pytest.approx(b1, rel=1e-3)
    assert np.max(np.abs(d[:, 1])) == pytest.approx(b2, rel=1e-3)


def test_paper_bound_satisfies_theorem1_gains():
    b1, b2 = max_abs(Disturbance())
    assert b1 == pytest.approx(0.05)
    assert b2 == pytest.approx(0.03726, abs=1e-4)
    assert 0.06 > b1 and 0.06 > b2  # eta1 = eta2 = 0.06 (paper section 10)


@pytest.mark.parametrize(
    "kwargs, field",
    [(dict(kind="gust"), "kind"), (dict(scale=-1.0), "scale"), (dict(d1_amplitude=math.nan), "d1_amplitude"),
     (dict(d2_decay_per_s=-0.01), "d2_decay_per_s")],
)
def test_validation_names_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        Disturbance(**kwargs)
