"""Dryden field (PSD against MIL-F-8785C's forms), seeds, the 1-cosine gust, the air-relative
kernel, and both plants' wind inputs (JSBSim's gust properties and its own Milspec option)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import welch

from mfv_jsb.plants.jsbsim import JSBSimPlant, trim
from mfv_jsb.realism.config import Gust, Realism, Turbulence
from mfv_jsb.realism.plant import GUST_PROPERTIES, jsbsim_properties, wind_series
from mfv_jsb.realism.turbulence import (air_relative, dryden_params, dryden_psd, dryden_series,
                                         gust_series, one_minus_cosine)
from mfv_jsb.vehicle import units

DT, V, H = 0.01, 50.0, 3000.0
TURB = Turbulence(enabled=True)


@pytest.fixture(scope="module")
def record():
    return dryden_series(11, 2**19, DT, V, H, TURB)       # 87 min of flight


def test_intensity_and_scale_follow_mil_f_8785c():
    d = dryden_params(H, TURB)                           # 9843 ft, light (1e-2): Fig. 7 row 3
    want_fps = 6.7 + (9842.52 - 7500.0) / 7500.0 * (4.6 - 6.7)
    assert d.sigma_w == pytest.approx(want_fps * 0.3048, rel=1e-4)
    assert d.L_u == d.L_w == pytest.approx(1750 * 0.3048)
    low = dryden_params(100.0, TURB)                     # 328 ft: low-altitude model
    h = 100.0 / 0.3048
    assert low.L_w == pytest.approx(100.0)
    assert low.sigma_w == pytest.approx(0.1 * TURB.wind20_mps)
    assert low.sigma_u == pytest.approx(low.sigma_w / (0.177 + 0.000823 * h) ** 0.4)


@pytest.mark.parametrize("j, comp", [(0, "u"), (1, "v"), (2, "w")])
def test_psd_matches_the_dryden_form(record, j, comp):
    d = dryden_params(H, TURB)
    sigma, L = [(d.sigma_u, d.L_u), (d.sigma_v, d.L_v), (d.sigma_w, d.L_w)][j]
    f, P = welch(record[:, j], fs=1.0 / DT, nperseg=2**14)
    want = dryden_psd(f, sigma, L, V, comp)
    # Welch over 63 segments has ~13 % scatter per bin; averaged over decade-wide bands of 12 to
    # 1100 bins it is 1-4 % plus the record's own low-frequency randomness (L / V = 10.7 s).
    # Tolerance 15 % (measured 1-10 %, largest in the lowest band).
    for lo, hi in ((0.03, 0.1), (0.1, 0.3), (0.3, 1.0), (1.0, 3.0), (3.0, 10.0)):
        band = (f >= lo) & (f < hi)
        assert P[band].mean() / want[band].mean() == pytest.approx(1.0, abs=0.15), (comp, lo)
    # The spectrum integrates to sigma^2 (one-sided), and the record's variance agrees.
    omega = np.linspace(0.0, 2000.0, 2_000_001)
    assert np.trapezoid(dryden_psd(omega, sigma, L, V, comp), omega) == pytest.approx(sigma**2, rel=2e-3)
    assert np.std(record[:, j]) == pytest.approx(sigma, rel=0.1)


def test_same_seed_same_series_other_seed_other():
    a = dryden_series(5, 2000, DT, V, H, TURB)
    assert np.array_equal(a, dryden_series(5, 2000, DT, V, H, TURB))
    assert not np.array_equal(a, dryden_series(6, 2000, DT, V, H, TURB))
    assert not np.any(dryden_series(5, 10, DT, V, H, Turbulence()))   # disabled: still air


def test_one_minus_cosine_gust():
    A, d, t0 = 3.0, 50.0, 2.0
    assert one_minus_cosine(t0 - 0.01, t0, A, d, V) == 0.0
    assert one_minus_cosine(t0 + d / V, t0, A, d, V) == pytest.approx(A)          # peak at x = d
    assert one_minus_cosine(t0 + 2 * d / V + 0.01, t0, A, d, V) == 0.0
    g = wind_series(Realism(gust=Gust(enabled=True, t_start_s=t0)), 0, 500, DT, V, H)
    assert g[:, 2].max() == pytest.approx(A) and not np.any(g[:, :2])


@pytest.mark.parametrize("t0, d, v, dt, n, axis", [(60.0, 50.0, 50.0, 0.01, 14001, "w"),
                                                   (0.0, 50.0, 20.0, 0.02, 500, "u"),
                                                   (0.005, 1.0, 90.0, 0.003, 999, "w"),   # the shortest gust its range allows (1 m): 7 steps
                                                   (139.99, 400.0, 50.0, 0.01, 14001, "u"),
                                                   (10.0, 400.0, 1e-3, 0.01, 2000, "w")])
def test_gust_series_is_the_kernel_at_every_step(t0, d, v, dt, n, axis):
    # gust_series evaluates the kernel only around the gust; the rest must be its exact 0.0
    gust = Gust(enabled=True, half_length_m=d, t_start_s=t0, axis=axis)
    col = 0 if axis == "u" else 2
    every = np.zeros((n, 3))
    every[:, col] = [one_minus_cosine(k * dt, t0, gust.amplitude_mps, d, v) for k in range(n)]
    got = gust_series(gust, n, dt, v)
    assert got.tobytes() == every.tobytes() and np.any(got)


def test_the_wind_writer_holds_each_row_as_set_gust_does():
    series = wind_series(Realism(gust=Gust(enabled=True, t_start_s=0.5)), 0, 300, DT, V, H)
    series[40:60] = -0.0                             # a sign of zero is a change of bits too
    a, b = JSBSimPlant(dt=DT), JSBSimPlant(dt=DT)
    write = b.wind_writer(series)
    for k, row in enumerate(series):
        a.set_gust(*row)
        write(k)
        assert [a.props.get(n) for n in GUST_PROPERTIES] == [b.props.get(n) for n in GUST_PROPERTIES]
        assert [math.copysign(1.0, b.props.get(n)) for n in GUST_PROPERTIES] == \
            [math.copysign(1.0, v) for v in row]


def test_air_relative_kernel():
    Vr, a, th = 50.0, 0.05, 0.08
    assert air_relative(Vr, a, th, 0.0, 0.0) == pytest.approx((Vr, a), abs=1e-15)
    # An updraft (wind down < 0) of 1 m/s raises alpha by atan(1 / V) in level flight.
    Va, aa = air_relative(Vr, a, a, 0.0, -1.0)
    assert aa - a == pytest.approx(math.atan2(1.0, Vr), rel=1e-12)
    assert Va == pytest.approx(math.hypot(Vr, 1.0))
    # A 2 m/s headwind (wind north < 0, heading north) adds 2 m/s of airspeed in level flight.
    assert air_relative(Vr, a, a, -2.0, 0.0)[0] == pytest.approx(Vr + 2.0)


def _jsbsim_wind(props: dict[str, float], n: int, inputs=None) -> np.ndarray:
    tr = trim(V, H, 0.0)
    plant = JSBSimPlant(dt=DT)
    plant.reset(tr)
    for name, value in props.items():
        plant.props.set(name, value)
    out = []
    for k in range(n):
        if inputs is not None:
            for name, v in zip(GUST_PROPERTIES, inputs[k]):
                plant.props.set(name, v / units.FT_TO_M)
        plant.step(tr.delta_e, tr.throttle, 0.0, 0.0, 0.0)
        out.append([plant.props.get(f"atmosphere/total-wind-{a}-fps") for a in ("north", "east", "down")])
    return np.array(out) * units.FT_TO_M


def test_jsbsim_flies_the_shared_series_through_its_gust_properties():
    series = dryden_series(2, 300, DT, V, H, TURB)
    got = _jsbsim_wind({}, 300, series)
    assert np.allclose(got, series, rtol=0, atol=1e-12)


def test_jsbsim_milspec_option_is_seeded_and_jsbsim_only():
    props = jsbsim_properties(Realism(turbulence=Turbulence(enabled=True, model="jsbsim_milspec",
                                                            probability_of_exceedance=1e-3)), seed=3)
    a, b = _jsbsim_wind(props, 400), _jsbsim_wind(props, 400)
    assert np.array_equal(a, b) and np.std(a[:, 2]) > 0.1
    other = jsbsim_properties(Realism(turbulence=Turbulence(enabled=True, model="jsbsim_milspec",
                                                            probability_of_exceedance=1e-3)), seed=4)
    assert not np.array_equal(a, _jsbsim_wind(other, 400))
    # the turb-type property reaches JSBSim (it was once lost in a comment)
    assert props["atmosphere/turb-type"] == 3.0


def test_jsbsim_tustin_is_refused_because_it_does_not_fly_in_jsbsim_1_3_3():
    """Measured: with turb-type 4 the run is non-finite at t = 0 (JSBSim's Tustin filter divides
    by the zero time step of its initialisation); the option is refused in one line instead."""
    with pytest.raises(ValueError, match="jsbsim_tustin does not fly in JSBSim 1.3.3"):
        Turbulence(enabled=True, model="jsbsim_tustin")
    # The shared field leaves it out: the reduced plant cannot fly JSBSim's own generator.
    assert not np.any(wind_series(Realism(turbulence=Turbulence(enabled=True, model="jsbsim_milspec")),
                                  0, 10, DT, V, H))
