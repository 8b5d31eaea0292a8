"""What the closed loop hands every controller, what every controller hands back,
and the small pieces the three sliding-mode laws share.

All three tuples are in SI units and radians. A controller is a plain function
``control(params, tr: Tracking, sub: Subsystems) -> Command``; it keeps no state.
"""

from __future__ import annotations

from dataclasses import fields
from typing import NamedTuple

from mfv_jsb.checks import require_positive
from mfv_jsb.jit import kernel
from mfv_jsb.vehicle.model import Subsystems  # noqa: F401 - re-exported: paper Eqs. 10-13, defined with the model


class Tracking(NamedTuple):
    """Tracking signals at the current control step (SI, radians).

    Attributes
    ----------
    t : float
        Time since the start of the run [s]; the PPC envelopes are functions of it.
    e1 : float
        Pitch error ``theta - theta_d`` [rad] (paper Eq. 15).
    e1_dot : float
        ``q - theta_d'`` [rad/s].
    theta_d_ddot : float
        Second derivative of the pitch command [rad/s^2].
    e2 : float
        Speed error ``V - V_d`` [m/s] (paper Eq. 32).
    V_d_dot : float
        Derivative of the speed command [m/s^2].
    """

    t: float
    e1: float
    e1_dot: float
    theta_d_ddot: float
    e2: float
    V_d_dot: float


class Command(NamedTuple):
    """Controller output, before actuator faults and limits.

    Attributes
    ----------
    delta_e : float
        Elevator command [rad].
    throttle : float
        Throttle command [-], not limited to [0, 1] here.
    s1, s2 : float
        Sliding variables as the controller defines them (PPC: in transformed
        coordinates, attitude from e1 in degrees; baselines: from plain errors in
        radians and m/s).
    eps1, eps2 : float
        Transformed errors (SMC+PPC only; the baselines have none and report 0.0).
    breached1, breached2 : bool
        PPC funnel breach flags (see ``ppc.transform``); always False for the baselines.
    """

    delta_e: float
    throttle: float
    s1: float
    s2: float
    eps1: float
    eps2: float
    breached1: bool
    breached2: bool


@kernel
def sat(s: float, w: float) -> float:
    """Saturation with boundary layer ``w`` (paper Eq. 31): ``sign(s)`` if ``|s| > w``, else ``s/w``.

    Parameters
    ----------
    s : float
        Sliding variable.
    w : float
        Boundary-layer half-width, ``w > 0``.

    Returns
    -------
    float
        A value in [-1, 1].
    """
    if s > w:
        return 1.0
    if s < -w:
        return -1.0
    return s / w


def check_positive_floats(self: object) -> None:
    """``__post_init__`` for gain dataclasses: every field annotated ``float`` must be finite and > 0.

    Raises ``ValueError`` naming the first offending field.
    """
    require_positive(self, *(f.name for f in fields(self) if f.type in ("float", float)))
