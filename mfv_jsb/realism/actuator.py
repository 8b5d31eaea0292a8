"""Actuator and engine dynamics, the discrete form of JSBSim's ``FGActuator`` (lag, rate limit,
clip), as a kernel with explicit state so the reduced plant moves exactly like JSBSim's.

JSBSim 1.3 (``src/models/flight_control/FGActuator.cpp``, read, not copied) runs, each FCS frame
of length dt (the channel's dt when the component was built):

* lag, Tustin's rule for 1 / (tau s + 1), with c = 1 / tau::

      ca = dt c / (2 + dt c),  cb = (2 - dt c) / (2 + dt c)
      y_k = ca (x_k + x_{k-1}) + cb y_{k-1}

* rate limit on the lag output: y_k = y_{k-1} +- r dt when |y_k - y_{k-1}| > r dt;
* clip to [min, max] *after* the rate limiter's memory is written (the lag and rate states are
  unclipped, as in JSBSim);
* the first frame (``initialized = 0``) passes the input through and fills the states with it;
  ``run_ic`` runs two frames at the initial command (:func:`actuator_start`).

Parameters (one block per actuator, :data:`FIELDS`): lag coefficient c = 1 / tau [1/s] (0: no
lag), rate limit [unit/s] (0: none), min, max (min >= max: no clip), dt [s]. State
(:data:`STATE`, 4 floats): initialized, previous lag input, previous lag output, previous
rate-limit output.
"""

from __future__ import annotations

import numpy as np

from mfv_jsb.jit import block, kernel

#: Parameter block of one actuator.
FIELDS = ("lag_per_s", "rate_limit", "min", "max", "dt")
LAG, RATE, LO, HI, DT = range(5)
#: State block of one actuator.
STATE = ("initialized", "lag_in", "lag_out", "rate_out")
INIT, LAG_IN, LAG_OUT, RATE_OUT = range(4)


def params(time_constant_s: float, rate_limit: float, lo: float, hi: float, dt: float) -> tuple[float, ...]:
    """The parameter block of an actuator with lag ``time_constant_s`` (0: none), ``rate_limit``
    (0: none) and position limits [lo, hi] (lo >= hi: none), stepped at ``dt``."""
    lag = 1.0 / time_constant_s if time_constant_s > 0.0 else 0.0
    return block(FIELDS, (lag, rate_limit, lo, hi, dt))


def new_state(n: int = 1) -> np.ndarray:
    """Zeroed (uninitialised) state for ``n`` actuators, ``n * len(STATE)`` floats."""
    return np.zeros(n * len(STATE))


@kernel
def tustin_lag(c: float, dt: float, x: float, x_prev: float, y_prev: float) -> float:
    """One step of JSBSim's lag 1 / (s / c + 1) by Tustin's rule (FGActuator / FGSensor / FGFilter)."""
    denom = 2.0 + dt * c
    ca = dt * c / denom
    cb = (2.0 - dt * c) / denom
    return ca * (x + x_prev) + y_prev * cb


@kernel
def actuator_step(p: np.ndarray, po: int, s: np.ndarray, so: int, u: float) -> float:
    """Advance one actuator by one frame: command ``u`` -> position (updates ``s[so:so + 4]``).

    ``p[po:po + 5]`` is its :data:`FIELDS` block. Same operations, in the same order, as
    JSBSim's FGActuator::Run with lag, rate_limit and clipto, so the results agree bitwise.
    """
    dt = p[po + DT]
    y = u
    init = s[so + INIT] != 0.0
    c = p[po + LAG]
    if c != 0.0:
        x = y
        if init:
            y = tustin_lag(c, dt, x, s[so + LAG_IN], s[so + LAG_OUT])
        s[so + LAG_IN] = x
        s[so + LAG_OUT] = y
    r = p[po + RATE]
    if r != 0.0:
        x = y
        if init:
            prev = s[so + RATE_OUT]
            delta = x - prev
            if delta > dt * r:
                y = prev + r * dt
            if delta < dt * -r:
                y = prev + -r * dt
        s[so + RATE_OUT] = y
    s[so + INIT] = 1.0
    lo, hi = p[po + LO], p[po + HI]
    if hi > lo:
        y = min(max(y, lo), hi)
    return y


@kernel
def actuator_start(p: np.ndarray, po: int, s: np.ndarray, so: int, u0: float) -> float:
    """Start an actuator at rest at command ``u0`` as JSBSim's ``run_ic`` does.

    ``FGFDMExec::RunIC`` runs the models twice (``Initialize`` runs once, then ``RunIC`` again),
    so the FCS takes an initialising frame and one lag frame at ``u0`` before the first step; the
    lag frame can move the output by an ulp. Two frames here keep the kernel bitwise on JSBSim.
    """
    actuator_step(p, po, s, so, u0)
    return actuator_step(p, po, s, so, u0)
