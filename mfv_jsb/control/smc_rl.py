"""Sliding-mode control with an exponential reaching law (SMC-RL), the paper's second baseline.

[choice] (paper-model.md section 10): the same surfaces as ``smc`` (plain errors, radians and
m/s, ``s1 = c1 e1 + e1'``, ``s2 = c2 e2``) with the reaching law ``s' = -rho sat(s, w) - k s``,
so that on the plant ``s1' = -rho1 sat(s1) - k1 s1 + d1`` and
``s2' = -rho2 sat(s2) - k2 s2 + c2 d2``. The algebra is shared with ``smc``.
"""

from __future__ import annotations

from dataclasses import dataclass

from mfv_jsb.control.common import Command, Subsystems, Tracking, check_positive_floats
from mfv_jsb.control.guidance import AltitudeGuidance
from mfv_jsb.control.smc import FIELDS, ReachingLaw, reaching_law_command
from mfv_jsb.jit import block


@dataclass(frozen=True, slots=True)
class SmcRlParams:
    """SMC-RL gains (paper Table 5) and the guidance paired with them.

    Parameters
    ----------
    c1, c2 : float
        Surface slope / gain.
    rho1, rho2 : float
        Switching reaching gains: the paper's epsilon_1, epsilon_2 (renamed so as not to clash
        with the PPC's transformed errors eps1, eps2).
    k1, k2 : float
        Proportional reaching gains [1/s].
    w1, w2 : float
        Boundary layers of sat (Eq. 31).
    guidance : AltitudeGuidance
        The altitude guidance paired with these gains (the paper's presets: k_p = 0.0045 rad/m).
    """

    __post_init__ = check_positive_floats

    c1: float
    c2: float
    rho1: float  # the paper's epsilon_1
    rho2: float  # the paper's epsilon_2
    k1: float
    k2: float
    w1: float
    w2: float
    guidance: AltitudeGuidance


def control(params: SmcRlParams, tr: Tracking, sub: Subsystems) -> Command:
    """SMC-RL command: equivalent control plus ``s' = -rho sat(s) - k s`` (rho = paper's epsilon)."""
    return reaching_law_command(tr, sub, *pack(params))


def pack(params: SmcRlParams) -> tuple[float, ...]:
    """The :data:`mfv_jsb.control.smc.FIELDS` block of SMC-RL."""
    p = params
    return block(FIELDS, (p.c1, p.c2, p.rho1, p.k1, p.rho2, p.k2, p.w1, p.w2))


#: Presets. ``paper-scenario2``: Table 5 (epsilon_1 = 0.1, epsilon_2 = 0.06, c1 = 2, c2 = 8,
#: k1 = 3.5, k2 = 12, w = 0.2, k_p = 0.0045, k_i = 1e-5).
PRESETS: dict[str, SmcRlParams] = {
    "paper-scenario2": SmcRlParams(
        c1=2.0, c2=8.0, rho1=0.1, rho2=0.06, k1=3.5, k2=12.0, w1=0.2, w2=0.2,
        guidance=AltitudeGuidance(k_p=0.0045, k_i=1e-5),
    ),
}


class SmcRl(ReachingLaw):
    """SMC-RL as a loop block: the reaching-law step with both terms."""

    name = "smc_rl"
    description = "sliding-mode control with an exponential reaching law (paper baseline)"
    Params = SmcRlParams
    presets = PRESETS
    packer = staticmethod(pack)
    switching = ("rho1", "rho2")
