"""Baseline sliding-mode control (SMC), the paper's first comparison law (Table 5).

The paper does not write the baselines out. [choice] (paper-model.md section 10):

- surfaces on plain errors, radians and m/s: ``s1 = c1 e1 + e1'``, ``s2 = c2 e2``;
- equivalent control plus switching, so that ``s' = -k sat(s, w)`` on the nominal model;
  with the disturbances the surfaces obey ``s1' = -k1 sat(s1) + d1``, ``s2' = -k2 sat(s2) + c2 d2``.

``reaching_law_command`` holds the equivalent-control algebra for any reaching law
``s' = -rho sat(s) - k s``; SMC is ``k = 0`` with ``rho`` = the paper's k, SMC-RL (``smc_rl``)
uses both terms.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mfv_jsb.control.common import Command, Subsystems, Tracking, check_positive_floats, sat
from mfv_jsb.control.guidance import AltitudeGuidance
from mfv_jsb.control.interface import Controller
from mfv_jsb.jit import block, kernel


def reaching_law_command(
    tr: Tracking,
    sub: Subsystems,
    c1: float,
    c2: float,
    rho1: float,
    k1: float,
    rho2: float,
    k2: float,
    w1: float,
    w2: float,
) -> Command:
    """Equivalent control for ``s1 = c1 e1 + e1'``, ``s2 = c2 e2`` and reaching law ``s' = -rho sat(s, w) - k s``.

    ``s1' = c1 e1' + f1 + g1 delta_e + d1 - theta_d''`` and ``s2' = c2 (f2 + g2 throttle + d2 - V_d')``;
    solving for the inputs with d = 0 gives the returned command, so that on the plant
    ``s1' = -rho1 sat(s1) - k1 s1 + d1`` and ``s2' = -rho2 sat(s2) - k2 s2 + c2 d2``.

    Parameters
    ----------
    tr : Tracking
    sub : Subsystems
    c1, c2 : float
        Surface slopes [1/s], [-].
    rho1, k1, rho2, k2 : float
        Switching and proportional reaching gains per channel (units of s' and 1/s).
    w1, w2 : float
        Boundary layers of sat.

    Returns
    -------
    Command
        eps1 = eps2 = 0.0 and no breach flags: the baselines have no transformation.
    """
    return Command(*reaching_law_kernel(
        float(c1), float(c2), float(rho1), float(k1), float(rho2), float(k2), float(w1), float(w2),
        *(float(v) for v in (*tr[1:], *sub))))


#: The parameter block of a reaching-law controller (SMC and SMC-RL).
FIELDS = ("c1", "c2", "rho1", "k1", "rho2", "k2", "w1", "w2")
C1, C2, RHO1, K1, RHO2, K2, W1, W2 = range(len(FIELDS))


@kernel
def reaching_law_kernel(c1: float, c2: float, rho1: float, k1: float, rho2: float, k2: float,
                        w1: float, w2: float, e1: float, e1_dot: float, theta_d_ddot: float,
                        e2: float, V_d_dot: float, f1: float, g1: float, f2: float, g2: float):
    """:func:`reaching_law_command` on floats: (delta_e, throttle, s1, s2, 0, 0, False, False)."""
    s1 = c1 * e1 + e1_dot
    s2 = c2 * e2
    s1_dot = -rho1 * sat(s1, w1) - k1 * s1
    s2_dot = -rho2 * sat(s2, w2) - k2 * s2
    delta_e = (s1_dot - c1 * e1_dot - f1 + theta_d_ddot) / g1
    throttle = (s2_dot / c2 - f2 + V_d_dot) / g2
    return delta_e, throttle, s1, s2, 0.0, 0.0, False, False


@kernel
def law(p: np.ndarray, o: int, t: float, e1: float, e1_dot: float, theta_d_ddot: float,
        e2: float, V_d_dot: float, f1: float, g1: float, f2: float, g2: float):
    """The reaching law with the FIELDS block at ``p[o:]`` (``t`` unused: time-invariant)."""
    return reaching_law_kernel(p[o + C1], p[o + C2], p[o + RHO1], p[o + K1], p[o + RHO2],
                               p[o + K2], p[o + W1], p[o + W2], e1, e1_dot, theta_d_ddot, e2,
                               V_d_dot, f1, g1, f2, g2)


@kernel
def step_kernel(A, p, o, s, so, e1, e1_dot, theta_d_ddot, e2, V_d_dot, f1, g1, f2, g2):
    """The closed loop's step of a reaching-law controller (:mod:`mfv_jsb.control.interface`)."""
    return reaching_law_kernel(p[o + C1], p[o + C2], p[o + RHO1], p[o + K1], p[o + RHO2],
                               p[o + K2], p[o + W1], p[o + W2], e1, e1_dot, theta_d_ddot, e2,
                               V_d_dot, f1, g1, f2, g2)


class ReachingLaw(Controller):
    """What SMC and SMC-RL share as loop blocks: the FIELDS block and :func:`step_kernel`."""

    fields = FIELDS
    inputs = ("e1", "e1_dot", "theta_d_ddot", "e2", "V_d_dot", "f1", "g1", "f2", "g2")
    outputs = ("de_cmd", "throttle_cmd", "s1", "s2", "eps1", "eps2", "breached1", "breached2")
    kernel = step_kernel
    #: The switching gains of the attitude and velocity channels (names in ``Params``).
    switching: tuple[str, str] = ("k1", "k2")

    @classmethod
    def reaching_conditions(cls, params, d1_max: float, d2_max: float):
        """Switching gain 1 > |d1|max and switching gain 2 > c2 |d2|max (s2 = c2 e2 scales d2 by c2)."""
        g1, g2 = (getattr(params, name) for name in cls.switching)
        return [("attitude", g1, d1_max), ("velocity", g2, params.c2 * d2_max)]


@dataclass(frozen=True, slots=True)
class SmcParams:
    """SMC gains (paper Table 5) and the guidance paired with them.

    Parameters
    ----------
    c1 : float
        Attitude surface slope [1/s].
    c2 : float
        Velocity surface gain [-].
    k1 : float
        Attitude switching gain [rad/s^2] (``s1' = -k1 sat(s1)``).
    k2 : float
        Velocity switching gain [m/s^2 times c2] (``s2' = -k2 sat(s2)``).
    w1, w2 : float
        Boundary layers of sat (Eq. 31) on s1 [rad/s] and on s2.
    guidance : AltitudeGuidance
        The altitude guidance paired with these gains (the paper's presets: k_p = 0.004 rad/m).
    """

    c1: float
    c2: float
    k1: float  # switching gain, rad/s^2
    k2: float  # switching gain on s2 = c2 e2
    w1: float
    w2: float
    guidance: AltitudeGuidance

    __post_init__ = check_positive_floats


def control(params: SmcParams, tr: Tracking, sub: Subsystems) -> Command:
    """SMC command: equivalent control plus ``s' = -k sat(s)`` (see module docstring)."""
    return reaching_law_command(tr, sub, *pack(params))


def pack(params: SmcParams) -> tuple[float, ...]:
    """The FIELDS block of SMC: ``rho`` = the paper's k, no proportional term."""
    p = params
    return block(FIELDS, (p.c1, p.c2, p.k1, 0.0, p.k2, 0.0, p.w1, p.w2))


#: Presets. ``paper-scenario2``: Table 5 (c1 = 0.8, c2 = 10, k1 = 2.5, k2 = 10, w = 0.2,
#: k_p = 0.004, k_i = 1e-5).
PRESETS: dict[str, SmcParams] = {
    "paper-scenario2": SmcParams(
        c1=0.8, c2=10.0, k1=2.5, k2=10.0, w1=0.2, w2=0.2,
        guidance=AltitudeGuidance(k_p=0.004, k_i=1e-5),
    ),
}


class Smc(ReachingLaw):
    """SMC as a loop block: :func:`step_kernel` with ``rho`` = the paper's k and no proportional term."""

    name = "smc"
    description = "sliding-mode control, equivalent control plus s' = -k sat(s) (paper baseline)"
    Params = SmcParams
    presets = PRESETS
    packer = staticmethod(pack)
