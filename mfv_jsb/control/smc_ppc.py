"""Prescribed performance sliding-mode control (SMC+PPC), the paper's proposed law.

Attitude (Eqs. 23-25, 31), on the transformed pitch error:

    s1 = c1 eps1 + eps1'
    delta_e = 1/(M3 g1) [ -M1 - M2 - M3 (f1 + eta1 sat(s1) - theta_d'') - k1 s1 - c1 eps1' ]
    => s1' = -k1 s1 - M3 eta1 sat(s1) + M3 d1                                   (Eq. 26)

Velocity (Eqs. 39-41), with P = (d_lo mu2 + e2)(d_hi mu2 - e2):

    s2 = c2 eps2
    throttle = 1/g2 [ -f2 - eta2 sat(s2) + V_d' - 2 k2 s2 P / (c2 (d_lo + d_hi) mu2) + mu2' e2 / mu2 ]
    => s2' = -k2 s2 + c2 (d_lo + d_hi) mu2 / (2 P) (d2 - eta2 sat(s2))           (Eq. 42)

Units [choice] (paper-model.md section 7): e1 and mu1 in DEGREES, so f1, g1 (per rad of
elevator), theta_d'' and hence eta1, d1 in the identities are in deg/s^2; delta_e comes out in
radians. e2 and mu2 in m/s. Neither input is limited here.

Funnel breach: see ``ppc.transform``; the command is then computed from the clamped error and
``Command.breached1/2`` is set.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from mfv_jsb.control.common import Command, Subsystems, Tracking, check_positive_floats, sat
from mfv_jsb.control.guidance import AltitudeGuidance
from mfv_jsb.control.interface import Controller
from mfv_jsb.control.ppc import (DELTA_HI, DELTA_LO, ENVELOPE_FIELDS, KAPPA, MU0, MU_INF,
                                 PerformanceEnvelope, mu_derivs_kernel, transform_kernel)
from mfv_jsb.jit import block, kernel

_DEG = 180.0 / math.pi


@dataclass(frozen=True, slots=True)
class SmcPpcParams:
    """SMC+PPC parameters (paper section 4 and Table 5) and the guidance paired with them.

    Parameters
    ----------
    attitude : PerformanceEnvelope
        Envelope of e1 in DEGREES (mu1_0, mu1_inf, kappa1, delta_11, delta_12).
    velocity : PerformanceEnvelope
        Envelope of e2 in m/s (mu2_0, mu2_inf, kappa2, delta_21, delta_22).
    c1, c2 : float
        Surface gains (Eqs. 23, 39).
    k1, k2 : float
        Proportional reaching gains [1/s].
    eta1 : float
        Attitude switching gain [deg/s^2] (Theorem 1 asks eta1 > |d1|max in those units).
    eta2 : float
        Velocity switching gain [m/s^2].
    w1, w2 : float
        Boundary layers of sat (Eq. 31) on the transformed-error surfaces s1 [1/s] and s2 [-].
    guidance : AltitudeGuidance
        The altitude guidance paired with these gains (the paper's presets: k_p = 0.018 rad/m).
    """

    attitude: PerformanceEnvelope
    velocity: PerformanceEnvelope
    c1: float
    c2: float
    k1: float
    k2: float
    eta1: float  # deg/s^2
    eta2: float  # m/s^2
    w1: float
    w2: float
    guidance: AltitudeGuidance

    __post_init__ = check_positive_floats


#: The law's parameter block: the attitude and velocity envelopes, then the gains.
FIELDS = tuple(f"attitude.{n}" for n in ENVELOPE_FIELDS) + \
    tuple(f"velocity.{n}" for n in ENVELOPE_FIELDS) + \
    ("c1", "c2", "k1", "k2", "eta1", "eta2", "w1", "w2")
_ATT, _VEL = 0, len(ENVELOPE_FIELDS)
C1, C2, K1, K2, ETA1, ETA2, W1, W2 = range(2 * len(ENVELOPE_FIELDS), len(FIELDS))


def pack(params: SmcPpcParams) -> tuple[float, ...]:
    """The FIELDS block of ``params`` (its guidance is packed separately)."""
    p = params
    return block(FIELDS, (*p.attitude.pack(), *p.velocity.pack(),
                          p.c1, p.c2, p.k1, p.k2, p.eta1, p.eta2, p.w1, p.w2))


@kernel
def law(p: np.ndarray, o: int, t: float, e1: float, e1_dot: float, theta_d_ddot: float,
        e2: float, V_d_dot: float, f1: float, g1: float, f2: float, g2: float):
    """Eqs. 25 and 41 with the FIELDS block at ``p[o:]``; SI in, see :func:`control`.

    Returns (delta_e, throttle, s1, s2, eps1, eps2, breached1, breached2).
    """
    a, v = o + _ATT, o + _VEL
    c1, c2, k1, k2 = p[o + C1], p[o + C2], p[o + K1], p[o + K2]
    # Attitude channel, degrees [choice].
    mu, mu_dot, mu_ddot = mu_derivs_kernel(p[a + MU0], p[a + MU_INF], p[a + KAPPA], t)
    eps1, eps1_dot, m1, m2, m3, breached1, _ = transform_kernel(
        _DEG * e1, _DEG * e1_dot, mu, mu_dot, mu_ddot, p[a + DELTA_LO], p[a + DELTA_HI])
    s1 = c1 * eps1 + eps1_dot  # Eq. 23
    delta_e = (  # Eq. 25, sign -> sat (Eq. 31)
        -m1 - m2
        - m3 * (_DEG * f1 + p[o + ETA1] * sat(s1, p[o + W1]) - _DEG * theta_d_ddot)
        - k1 * s1
        - c1 * eps1_dot
    ) / (m3 * _DEG * g1)

    # Velocity channel, m/s. Eq. 41 needs eps2 but not eps2', so e2' is passed as 0.
    d_lo, d_hi = p[v + DELTA_LO], p[v + DELTA_HI]
    mu, mu_dot, mu_ddot = mu_derivs_kernel(p[v + MU0], p[v + MU_INF], p[v + KAPPA], t)
    eps2, _, _, _, _, breached2, e2c = transform_kernel(e2, 0.0, mu, mu_dot, mu_ddot, d_lo, d_hi)
    s2 = c2 * eps2  # Eq. 39; e2c is e2 clamped if breached
    big_p = (d_lo * mu + e2c) * (d_hi * mu - e2c)
    throttle = (  # Eq. 41, sign -> sat
        -f2
        - p[o + ETA2] * sat(s2, p[o + W2])
        + V_d_dot
        - 2.0 * k2 * s2 * big_p / (c2 * (d_lo + d_hi) * mu)
        + mu_dot * e2c / mu
    ) / g2
    return delta_e, throttle, s1, s2, eps1, eps2, breached1, breached2


@kernel
def step_kernel(A, p, o, s, so, t, e1, e1_dot, theta_d_ddot, e2, V_d_dot, f1, g1, f2, g2):
    """The closed loop's step of SMC+PPC (:mod:`mfv_jsb.control.interface`): :func:`law`."""
    return law(p, o, t, e1, e1_dot, theta_d_ddot, e2, V_d_dot, f1, g1, f2, g2)


def control(params: SmcPpcParams, tr: Tracking, sub: Subsystems) -> Command:
    """SMC+PPC command (Eqs. 25 and 41 with sat of Eq. 31).

    Parameters
    ----------
    params : SmcPpcParams
    tr : Tracking
        SI tracking signals; e1, e1', theta_d'' are converted to degrees in the law.
    sub : Subsystems
        SI subsystem terms; f1, g1 are converted to degrees in the law.

    Returns
    -------
    Command
        delta_e [rad], throttle [-], s1 (degree-based), s2, eps1, eps2 and breach flags.
    """
    args = (float(v) for v in (*tr, *sub))
    return Command(*law(np.array(pack(params)), 0, *args))


_SCENARIO1 = SmcPpcParams(
    attitude=PerformanceEnvelope(mu0=4.58, mu_inf=0.86, kappa=0.1, delta_lo=100.0, delta_hi=99.95),
    velocity=PerformanceEnvelope(mu0=0.5, mu_inf=0.104, kappa=0.4, delta_lo=100.0, delta_hi=100.1),
    c1=8.0, c2=0.2, k1=15.0, k2=5.0, eta1=0.06, eta2=0.06, w1=0.2, w2=0.2,
    guidance=AltitudeGuidance(k_p=0.018, k_i=1e-5),
)
_SCENARIO2 = replace(
    _SCENARIO1,
    attitude=replace(_SCENARIO1.attitude, mu_inf=0.57),
    velocity=replace(_SCENARIO1.velocity, mu_inf=0.084),
    c1=12.0,
)
#: [choice] delta ~ 1: the guaranteed band equals the plotted band +-mu(t); scenario-2 otherwise.
_STRICT = replace(
    _SCENARIO2,
    attitude=replace(_SCENARIO2.attitude, delta_lo=1.0, delta_hi=0.9995),
    velocity=replace(_SCENARIO2.velocity, delta_lo=1.0, delta_hi=1.001),
)

#: Presets: ``paper-scenario1`` (paper section 4.1), ``paper-scenario2`` (Table 5: c1 = 12,
#: mu1_inf = 0.57 deg, mu2_inf = 0.084 m/s) and ``strict``.
PRESETS: dict[str, SmcPpcParams] = {
    "paper-scenario1": _SCENARIO1,
    "paper-scenario2": _SCENARIO2,
    "strict": _STRICT,
}


class SmcPpc(Controller):
    """SMC+PPC as a loop block (:mod:`mfv_jsb.control.interface`)."""

    name = "smc_ppc"
    description = "prescribed performance sliding-mode control (the paper's law, Eqs. 23-41)"
    Params = SmcPpcParams
    presets = PRESETS
    fields = FIELDS
    inputs = ("t", "e1", "e1_dot", "theta_d_ddot", "e2", "V_d_dot", "f1", "g1", "f2", "g2")
    outputs = ("de_cmd", "throttle_cmd", "s1", "s2", "eps1", "eps2", "breached1", "breached2")
    kernel = step_kernel
    packer = staticmethod(pack)

    @classmethod
    def reaching_conditions(cls, params: SmcPpcParams, d1_max: float, d2_max: float):
        """Theorem 1: eta1 > |d1|max in deg/s^2 (the attitude channel works in degrees), eta2 > |d2|max."""
        return [("attitude", params.eta1, math.degrees(d1_max)), ("velocity", params.eta2, d2_max)]
