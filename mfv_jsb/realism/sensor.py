"""Sensor models shared by both plants: lag, noise, bias, transport delay, quantization.

[choice] Kernels rather than JSBSim ``<sensor>`` components: JSBSim draws sensor noise from its
own generator, which the reduced plant cannot reproduce; here the noise is one seeded series per
run (:func:`noise_series`, numpy ``Generator``), fed to the same kernel on either plant, so one
seed gives the same measurement errors on both. The stages and their order are JSBSim's
``FGSensor`` (lag, noise, bias, delay, quantize)::

    lag        y = Tustin 1 / (tau s + 1), as the actuators (skipped when tau = 0)
    noise      y += noise_std * n_k,  n_k ~ N(0, 1) white, one sample per step
    bias       y += bias
    delay      y_k = y_{k - N},  N = round(delay_s / dt) steps (ring buffer in the state)
    quantize   y = quantum * round(y / quantum)   (round half up; skipped when quantum = 0)

Parameters (one block per channel, :data:`FIELDS`): noise_std, bias, lag coefficient 1 / tau
(0: none), delay steps N, quantum, dt. State per channel (:func:`state_size`): initialized,
previous lag input, previous lag output, ring head, then N buffer slots. The buffer is filled
with the first delayed value on the first step [choice: the sensor has been on before t = 0].
"""

from __future__ import annotations

import math

import numpy as np

from mfv_jsb.jit import block, kernel
from mfv_jsb.realism.actuator import tustin_lag
from mfv_jsb.realism.config import SENSOR_CHANNELS, Sensor, Sensors

FIELDS = ("noise_std", "bias", "lag_per_s", "delay_steps", "quantum", "dt")
NOISE, BIAS, LAG, NDELAY, QUANTUM, DT = range(6)
INIT, LAG_IN, LAG_OUT, HEAD, BUF = range(5)
#: Stream number of the sensor noise under the run seed (turbulence uses another).
NOISE_STREAM = 1
#: Stream of the actuator-position sensors' noise (its own: the state sensors' draws stay).
POSITION_STREAM = 3


def delay_steps(sensor: Sensor, dt: float) -> int:
    """Transport delay of ``sensor`` in whole steps of ``dt`` (rounded)."""
    return int(round(sensor.delay_s / dt))


def params(sensor: Sensor, dt: float) -> tuple[float, ...]:
    """The parameter block of one channel stepped at ``dt``."""
    lag = 1.0 / sensor.time_constant_s if sensor.time_constant_s > 0.0 else 0.0
    return block(FIELDS, (sensor.noise_std, sensor.bias, lag, delay_steps(sensor, dt), sensor.quantum, dt))


def state_size(sensor: Sensor, dt: float) -> int:
    """Floats of state one channel needs."""
    return BUF + delay_steps(sensor, dt)


def layout(sensors: Sensors, dt: float, channels: tuple[str, ...] = SENSOR_CHANNELS
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Parameters, fresh state and state offsets of ``channels`` (default the five state
    channels, :data:`SENSOR_CHANNELS`; or :data:`~mfv_jsb.realism.config.POSITION_CHANNELS`);
    perfect sensors (output = input exactly) when ``sensors.enabled`` is false.

    Returns
    -------
    p : ndarray
        ``len(FIELDS)`` floats per channel, channel i at ``i * len(FIELDS)``.
    s : ndarray
        The channels' states back to back (zeros: uninitialised).
    offsets : ndarray of int64
        Where each channel's state starts in ``s``.
    """
    chans = [getattr(sensors, name) if sensors.enabled else Sensor() for name in channels]
    p = np.array([v for c in chans for v in params(c, dt)])
    sizes = [state_size(c, dt) for c in chans]
    offsets = np.cumsum([0] + sizes[:-1]).astype(np.int64)
    return p, np.zeros(sum(sizes)), offsets


def noise_series(seed: int, n_steps: int, n_channels: int = len(SENSOR_CHANNELS),
                 stream: int = NOISE_STREAM) -> np.ndarray:
    """Unit white noise, ``(n_steps, n_channels)``, from the run seed (its own ``stream``)."""
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed, stream])))
    return rng.standard_normal((n_steps, n_channels))


@kernel
def sensor_step(p: np.ndarray, po: int, s: np.ndarray, so: int, x: float, white: float) -> float:
    """One measurement of the true value ``x`` with unit noise sample ``white``.

    ``p[po:po + 6]``: the channel's :data:`FIELDS`; ``s[so:]``: its state (updated).
    """
    init = s[so + INIT] != 0.0
    y = x
    c = p[po + LAG]
    if c != 0.0:
        u = y
        if init:
            y = tustin_lag(c, p[po + DT], u, s[so + LAG_IN], s[so + LAG_OUT])
        s[so + LAG_IN] = u
        s[so + LAG_OUT] = y
    y = y + p[po + NOISE] * white + p[po + BIAS]
    n = int(p[po + NDELAY])
    if n > 0:
        if not init:
            for i in range(n):
                s[so + BUF + i] = y
        head = int(s[so + HEAD])
        out = s[so + BUF + head]
        s[so + BUF + head] = y
        s[so + HEAD] = float((head + 1) % n)
        y = out
    s[so + INIT] = 1.0
    q = p[po + QUANTUM]
    if q > 0.0:
        y = q * math.floor(y / q + 0.5)
    return y


@kernel
def measure(p: np.ndarray, s: np.ndarray, offsets: np.ndarray, truth: np.ndarray,
            white: np.ndarray, out: np.ndarray) -> None:
    """All five channels at once: ``out[i] = sensor_step(channel i, truth[i], white[i])``.

    ``truth`` in SI, order :data:`SENSOR_CHANNELS` (V [m/s], alpha [rad], theta [rad],
    q [rad/s], h [m]); ``white`` one row of :func:`noise_series`.
    """
    nf = len(FIELDS)
    for i in range(truth.shape[0]):
        out[i] = sensor_step(p, i * nf, s, offsets[i], truth[i], white[i])
