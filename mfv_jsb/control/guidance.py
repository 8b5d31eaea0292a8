"""Altitude guidance: altitude error -> pitch command (paper Eq. 16) and a command filter.

    theta_raw = theta_e - k_p e_h - k_i * integral(e_h dt),   e_h = h - h_d      (Eq. 16)

[choice] The attitude law needs theta_d' and theta_d'' (paper-model.md section 6), so theta_raw
goes through a unit-DC-gain second-order filter

    theta_c'' = wn^2 (theta_raw - theta_c) - 2 zeta wn theta_c'

and theta_d = theta_c, theta_d' = theta_c', theta_d'' = theta_c'' (all exact for the filter).

Discretisation [choice]: theta_raw is held constant over each step (zero-order hold) and the
filter state is advanced with the exact ZOH transition (closed-form 2x2 matrix exponential,
cached per (wn, zeta, dt)). The outputs of ``guidance_step`` belong to the *start* of the step
(the sample time of h, h_d): theta_d, theta_d' are the filter state there and theta_d'' is the
filter's right-hand side with the held input. The integral uses the same left-rectangle rule
(integral += e_h dt after the output is formed) and is clamped to ``+-integral_limit``
(anti-windup).

State is explicit per run (``GuidanceState``); the parameters hold none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from mfv_jsb.checks import require_finite, require_non_negative, require_positive
from mfv_jsb.jit import block, kernel


@dataclass(frozen=True, slots=True)
class AltitudeGuidance:
    """Parameters of the altitude-to-pitch guidance.

    Parameters
    ----------
    k_p : float
        Proportional gain [rad/m], >= 0.
    k_i : float
        Integral gain [rad/(m s)], >= 0.
    theta_e : float
        Pitch bias [rad]; the paper's theta_e = 2 deg.
    wn : float
        Command-filter natural frequency [rad/s], > 0. [choice] Default 4 rad/s: about 4x the
        altitude loop's bandwidth (V k_p = 50 * 0.018 = 0.9 rad/s) and below the attitude loop's
        (c1 = 8-12 rad/s), so the filter neither slows the altitude loop nor outruns pitch.
    zeta : float
        Command-filter damping, > 0. [choice] Default 1 (critically damped, no overshoot).
    integral_limit : float
        Anti-windup clamp on the altitude-error integral [m s], > 0. [choice] Default 5000 m s,
        i.e. the integral term contributes at most k_i * 5000 = 0.05 rad (2.9 deg) at k_i = 1e-5.
    """

    k_p: float
    k_i: float
    theta_e: float = math.radians(2.0)
    wn: float = 4.0
    zeta: float = 1.0
    integral_limit: float = 5000.0

    def __post_init__(self) -> None:
        require_positive(self, "wn", "zeta", "integral_limit")
        require_non_negative(self, "k_p", "k_i")
        require_finite(self, "theta_e")


@dataclass(frozen=True, slots=True)
class GuidanceState:
    """Per-run guidance state.

    Attributes
    ----------
    integral : float
        Integral of e_h [m s].
    theta_c : float
        Filter output = theta_d [rad].
    theta_c_dot : float
        Filter rate = theta_d' [rad/s].
    """

    integral: float
    theta_c: float
    theta_c_dot: float


def initial_guidance_state(params: AltitudeGuidance, theta0: float) -> GuidanceState:
    """State at t = 0.

    [choice] The integral starts at 0 (Eq. 16 integrates from 0) and the filter starts at rest
    at the aircraft's initial pitch ``theta0`` [rad], so e1(0) = 0 and theta_d moves smoothly from
    theta0 towards theta_raw (no step in the command at t = 0).

    Parameters
    ----------
    params : AltitudeGuidance
        Unused today; part of the signature so that the rule can depend on the parameters.
    theta0 : float
        Initial pitch attitude [rad].
    """
    del params
    return GuidanceState(0.0, float(theta0), 0.0)


@lru_cache(maxsize=64)
def _zoh(wn: float, zeta: float, dt: float) -> tuple[float, float, float, float, float, float]:
    """:func:`zoh_kernel`, cached per (wn, zeta, dt)."""
    return zoh_kernel(float(wn), float(zeta), float(dt))


@kernel
def zoh_kernel(wn: float, zeta: float, dt: float) -> tuple[float, float, float, float, float, float]:
    """Exact ZOH discretisation of x' = A x + B u, A = [[0, 1], [-wn^2, -2 zeta wn]], B = [0, wn^2].

    Returns (p11, p12, p21, p22, g1, g2) with x[k+1] = Phi x[k] + Gamma u[k].
    For a 2x2 matrix, exp(A t) = e^(s t) [cosh(r t) I + sinh(r t)/r (A - s I)] with s = -zeta wn,
    r = wn sqrt(zeta^2 - 1) (cos/sin when zeta < 1, the limit t when zeta = 1); unit DC gain
    gives Gamma = (I - Phi) [1, 0]^T.
    """
    s = -zeta * wn
    disc = zeta * zeta - 1.0
    if disc > 0.0:
        r = wn * math.sqrt(disc)
        c, sh = math.cosh(r * dt), math.sinh(r * dt) / r
    elif disc < 0.0:
        r = wn * math.sqrt(-disc)
        c, sh = math.cos(r * dt), math.sin(r * dt) / r
    else:
        c, sh = 1.0, dt
    es = math.exp(s * dt)
    p11 = es * (c + sh * zeta * wn)
    p12 = es * sh
    p21 = -es * sh * wn * wn
    p22 = es * (c - sh * zeta * wn)
    return p11, p12, p21, p22, 1.0 - p11, -p21


def guidance_step(
    params: AltitudeGuidance, state: GuidanceState, h: float, h_d: float, dt: float
) -> tuple[float, float, float, GuidanceState]:
    """One guidance step: outputs at the current time and the state one step later.

    Parameters
    ----------
    params : AltitudeGuidance
    state : GuidanceState
        State at the current time t.
    h, h_d : float
        Altitude and altitude command at t [m].
    dt : float
        Step to the next call [s], > 0.

    Returns
    -------
    theta_d, theta_d_dot, theta_d_ddot : float
        Pitch command and its derivatives at t [rad, rad/s, rad/s^2].
    new_state : GuidanceState
        State at t + dt.
    """
    p = np.array(pack(params, dt))
    theta_d, theta_d_dot, theta_d_ddot, integral, x1, x2 = guidance_kernel(
        p, 0, state.integral, state.theta_c, state.theta_c_dot, float(h), float(h_d), float(dt))
    return theta_d, theta_d_dot, theta_d_ddot, GuidanceState(integral, x1, x2)


#: The guidance's parameter block: its parameters and the filter's ZOH transition at its step.
FIELDS = ("k_p", "k_i", "theta_e", "wn", "zeta", "integral_limit",
          "p11", "p12", "p21", "p22", "g1", "g2")
K_P, K_I, THETA_E, WN, ZETA, LIMIT, P11, P12, P21, P22, G1, G2 = range(len(FIELDS))


def pack(params: AltitudeGuidance, dt: float) -> tuple[float, ...]:
    """The FIELDS block of ``params`` stepped every ``dt`` seconds."""
    p = params
    return block(FIELDS, (p.k_p, p.k_i, p.theta_e, p.wn, p.zeta, p.integral_limit,
                          *_zoh(p.wn, p.zeta, dt)))


@kernel
def guidance_kernel(p: np.ndarray, o: int, integral: float, theta_c: float, theta_c_dot: float,
                    h: float, h_d: float, dt: float, theta_hedge: float = 0.0):
    """:func:`guidance_step` on the FIELDS block at ``p[o:]`` (its ZOH transition is for ``dt``).

    ``theta_hedge`` [rad] is subtracted from the raw command (a controller's hedge signal, e.g.
    to keep the altitude loop from asking for what a saturated actuator cannot give; 0: Eq. 16).

    Returns (theta_d, theta_d', theta_d'', integral, theta_c, theta_c') with the last three at t + dt.
    """
    e_h = h - h_d
    theta_raw = p[o + THETA_E] - p[o + K_P] * e_h - p[o + K_I] * integral - theta_hedge  # Eq. 16
    wn, zeta = p[o + WN], p[o + ZETA]
    x1, x2 = theta_c, theta_c_dot
    theta_ddot = wn * wn * (theta_raw - x1) - 2.0 * zeta * wn * x2
    lim = p[o + LIMIT]
    integral = min(max(integral + e_h * dt, -lim), lim)  # left rectangle + anti-windup
    return (x1, x2, theta_ddot, integral,
            p[o + P11] * x1 + p[o + P12] * x2 + p[o + G1] * theta_raw,
            p[o + P21] * x1 + p[o + P22] * x2 + p[o + G2] * theta_raw)
