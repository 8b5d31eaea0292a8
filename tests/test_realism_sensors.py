"""Sensor kernels: noise statistics, bias, lag, delay and quantization match their settings."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mfv_jsb.realism import sensor
from mfv_jsb.realism.config import PROFILES, SENSOR_CHANNELS, Sensor, Sensors

DT = 0.01


def _run(s: Sensor, truth: np.ndarray, white: np.ndarray) -> np.ndarray:
    p = np.array(sensor.params(s, DT))
    st = np.zeros(sensor.state_size(s, DT))
    return np.array([sensor.sensor_step(p, 0, st, 0, x, w) for x, w in zip(truth, white)])


def test_noise_and_bias_statistics_match_the_settings():
    n = 200_000
    s = Sensor(noise_std=0.3, bias=1.0)
    y = _run(s, np.full(n, 10.0), sensor.noise_series(7, n, 1)[:, 0])
    # Sample mean and std of n normal draws: 5-sigma bounds 5 sd / sqrt(n), 5 sd / sqrt(2 n).
    assert np.mean(y) - 11.0 == pytest.approx(0.0, abs=5 * 0.3 / math.sqrt(n))
    assert np.std(y) == pytest.approx(0.3, abs=5 * 0.3 / math.sqrt(2 * n))
    # White: the lag-1 autocorrelation is zero within 5 / sqrt(n).
    e = y - y.mean()
    assert abs(np.dot(e[1:], e[:-1]) / np.dot(e, e)) < 5 / math.sqrt(n)


def test_transport_delay_is_whole_steps_of_the_setting():
    s = Sensor(delay_s=0.05)
    truth = np.sin(np.arange(300) * 0.1)
    y = _run(s, truth, np.zeros(300))
    assert np.array_equal(y[5:], truth[:-5])
    assert np.all(y[:5] == truth[0])            # buffer filled with the first value


def test_quantization_gives_multiples_of_the_quantum_nearest_the_value():
    q = 0.1
    truth = np.linspace(-3.0, 3.0, 1001)
    y = _run(Sensor(quantum=q), truth, np.zeros_like(truth))
    assert np.allclose(y / q, np.round(y / q), atol=1e-9)
    assert np.max(np.abs(y - truth)) <= q / 2 + 1e-12


def test_lag_is_the_tustin_first_order_lag():
    tau = 0.1
    y = _run(Sensor(time_constant_s=tau), np.r_[0.0, np.ones(100)], np.zeros(101))
    t = DT * np.arange(1, 101) - DT / 2          # Tustin's half-step shift (see the actuator tests)
    assert np.max(np.abs(y[1:] - (1.0 - np.exp(-t / tau)))) < 2e-3   # measured 1.15e-3 (dt / tau = 0.1)


def test_same_seed_same_noise_other_seed_other_noise():
    a, b, c = sensor.noise_series(3, 1000), sensor.noise_series(3, 1000), sensor.noise_series(4, 1000)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert a.shape == (1000, len(SENSOR_CHANNELS))


def test_measure_applies_each_channel_with_its_own_settings():
    sensors = PROFILES["realistic"].sensors
    p, s, offsets = sensor.layout(sensors, DT)
    truth = np.array([50.0, 0.05, 0.05, 0.0, 3000.0])
    white = np.zeros(5)
    out = np.empty(5)
    for _ in range(200):                        # past every delay and lag: bias and quantum only
        sensor.measure(p, s, offsets, truth, white, out)
    for i, name in enumerate(SENSOR_CHANNELS):
        ch = getattr(sensors, name)
        assert out[i] == pytest.approx(truth[i] + ch.bias, abs=ch.quantum / 2 + 1e-12), name


def test_ideal_sensors_are_exact():
    p, s, offsets = sensor.layout(Sensors(), DT)
    truth = np.array([50.123456789, 0.0512, -0.0333, 0.0101, 3000.5])
    out = np.empty(5)
    sensor.measure(p, s, offsets, truth, np.ones(5), out)
    assert np.array_equal(out, truth)
