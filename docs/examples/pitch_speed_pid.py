"""A controller written outside mfv-jsb, in plain Python: PID on pitch and speed errors.

The pitch and speed channels are each a PID on the tracking error with the design model's
known terms cancelled (the subsystems f1 g1 f2 g2 the loop hands every controller, paper
Eqs. 10-13), so that on the nominal model

    e1'' = -kp1 e1 - kd1 e1' - ki1 int(e1)        e2' = -kp2 e2 - ki2 int(e2)

Nothing here imports numba: the step reads its gains and state by name (``p.kp1``,
``s.int_e1``; the named form of mfv_jsb.control.interface), and gives the same time series as
the same law written in the packed form ``step(A, p, o, s, so, ...)`` with ``p[o]``, ``s[so]``. Fly it beside SMC+PPC with ``scenarios/example-own-controller.yaml``
(``controller: ../docs/examples/pitch_speed_pid.py:PitchSpeedPID``) or register it from a
package of your own under the entry-point group ``mfv_jsb.controllers``.
"""

from __future__ import annotations

from dataclasses import dataclass

from mfv_jsb.control.guidance import AltitudeGuidance
from mfv_jsb.control.interface import Controller


@dataclass(frozen=True)
class PIDParams:
    """Gains (SI, radians) and the altitude guidance paired with them."""

    kp1: float    # [1/s^2]  pitch: e1'' = -kp1 e1 - kd1 e1' - ki1 int e1
    kd1: float    # [1/s]
    ki1: float    # [1/s^3]
    kp2: float    # [1/s]    speed: e2' = -kp2 e2 - ki2 int e2
    ki2: float    # [1/s^2]
    guidance: AltitudeGuidance


def pid(p, s, dt, e1, e1_dot, theta_d_ddot, e2, V_d_dot, f1, g1, f2, g2):
    """One control step in the named form: ``p.kp1`` ... the gains, ``s.int_e1``, ``s.int_e2``
    the error integrals (read, then written for the next step).

    Returns (elevator [rad], throttle [-], integral of e1 [rad s], integral of e2 [m]).
    """
    i1, i2 = s.int_e1, s.int_e2
    # q' = f1 + g1 de (Eq. 10-11): ask for theta_d'' plus the PID's correction.
    de = (theta_d_ddot - p.kp1 * e1 - p.kd1 * e1_dot - p.ki1 * i1 - f1) / g1
    # V' = f2 + g2 throttle (Eq. 12-13).
    throttle = (V_d_dot - p.kp2 * e2 - p.ki2 * i2 - f2) / g2
    s.int_e1 = i1 + e1 * dt
    s.int_e2 = i2 + e2 * dt
    return de, throttle, i1, i2


class PitchSpeedPID(Controller):
    """PID on pitch and speed with the model's terms cancelled (module docstring)."""

    name = "pitch_speed_pid"
    description = "PID on pitch and speed errors, model terms cancelled (docs/examples)"
    Params = PIDParams
    # [choice] pitch loop at 3 rad/s critically damped plus a slow integral; speed at 0.5 1/s;
    # guidance between the SMC and SMC+PPC presets (k_p = 0.01 rad/m).
    presets = {"default": PIDParams(kp1=9.0, kd1=6.0, ki1=1.0, kp2=0.5, ki2=0.05,
                                    guidance=AltitudeGuidance(k_p=0.01, k_i=1e-5))}
    fields = ("kp1", "kd1", "ki1", "kp2", "ki2")
    inputs = ("dt", "e1", "e1_dot", "theta_d_ddot", "e2", "V_d_dot", "f1", "g1", "f2", "g2")
    outputs = ("de_cmd", "throttle_cmd", "int_e1", "int_e2")
    state = ("int_e1", "int_e2")
    named_step = staticmethod(pid)     # read by name; the loop derives the packed step
