"""A classical design flown on both plants: an LQR on the reduced model, gain-scheduled over xi.

Designed with python-control (``pip install 'mfv-jsb[control]'``) on the reduced model's
linearisations (``mfv_jsb.linearize``, paper Eq. 1) at the cruise condition V = 50 m/s,
h = 3000 m (paper Table 2), at xi = 0, 0.25, ..., 1. At each point the design state is

    z = (V - V_d, alpha - alpha_trim, theta - theta_d, q - theta_d', int(theta - theta_d), int(V - V_d))

(the short-period and phugoid states (V, alpha, theta, q) in deviations, with the pitch and speed
errors integrated against the faults' biases; the altitude is closed by the built-in guidance,
which gives theta_d), and ``control.lqr`` of the augmented model gives u = u_trim - K z. In
flight the gains and the trim are interpolated linearly in the measured xi, the commands are
clipped to the actuator limits and an integrator stops while its command is clipped
(conditional integration) [choice]. No cancellation of the model's terms, no sliding surface, no
funnel: the errors are whatever the linear design gives.

Fly it beside SMC+PPC under the paper's Scenario 2 faults with ``scenarios/example-lqr.yaml``.
The weights are the parameters (``gains: {q_theta: ...}`` in a scenario, or ``mfv-jsb tune``);
the schedule is redesigned from them when a run is packed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import control
import numpy as np

import mfv_jsb
from mfv_jsb.control.guidance import AltitudeGuidance
from mfv_jsb.control.interface import Controller

#: Design condition (paper Table 2) and the scheduling points in xi [choice].
V_DESIGN, H_DESIGN = 50.0, 3000.0
XI_POINTS = (0.0, 0.25, 0.5, 0.75, 1.0)
#: Design state and inputs, in order.
Z = ("e_V", "e_alpha", "e_theta", "e_q", "int_e_theta", "int_e_V")
U = ("delta_e", "throttle")


@dataclass(frozen=True)
class LQRWeights:
    """Diagonal LQR weights, Bryson's rule: 1 / (the largest acceptable value)^2 in SI."""

    q_V: float           # [1/(m/s)^2]   speed error
    q_alpha: float       # [1/rad^2]     angle of attack off its trim
    q_theta: float       # [1/rad^2]     pitch error e1
    q_q: float           # [1/(rad/s)^2] pitch-rate error
    q_int_theta: float   # [1/(rad s)^2] integral of e1
    q_int_V: float       # [1/m^2]       integral of e2
    r_de: float          # [1/rad^2]     elevator
    r_throttle: float    # [-]           throttle
    guidance: AltitudeGuidance


def design(weights: LQRWeights, xi: float) -> tuple[np.ndarray, tuple[float, float, float]]:
    """K (2 x 6, on :data:`Z`) and the trim (alpha [rad], elevator [rad], throttle) at ``xi``."""
    plant = mfv_jsb.linearize("reduced", V=V_DESIGN, h=H_DESIGN, xi=xi)   # states V alpha theta q h
    A, B = plant.A[:4, :4], plant.B[:4, :]                                # h is the guidance's
    integrate = np.zeros((2, 4))
    integrate[0, 2] = integrate[1, 0] = 1.0                   # int e_theta' = e_theta, int e_V' = e_V
    A_aug = np.block([[A, np.zeros((4, 2))], [integrate, np.zeros((2, 2))]])
    B_aug = np.vstack([B, np.zeros((2, 2))])
    w = weights
    Q = np.diag([w.q_V, w.q_alpha, w.q_theta, w.q_q, w.q_int_theta, w.q_int_V])
    K, _, _ = control.lqr(A_aug, B_aug, Q, np.diag([w.r_de, w.r_throttle]))
    tr = mfv_jsb.trim(V=V_DESIGN, h=H_DESIGN, xi=xi)
    return np.asarray(K), (tr.alpha, tr.delta_e, tr.throttle)


@lru_cache(maxsize=16)
def schedule(weights: LQRWeights) -> tuple[float, ...]:
    """The packed schedule: every point's K (row-major), then every point's trim."""
    points = [design(weights, xi) for xi in XI_POINTS]
    return (*np.concatenate([K.ravel() for K, _ in points]), *(v for _, t in points for v in t))


N = len(XI_POINTS)


def lqr(p, s, dt, xi, V, alpha, e1, e1_dot, e2, de_min, de_max, throttle_min, throttle_max):
    """One step of the scheduled LQR (module docstring), in the named form.

    Returns (elevator [rad], throttle [-], the two integrals [rad s], [m]).
    """
    at = min(max(xi, 0.0), 1.0) * (N - 1)
    i = min(int(at), N - 2)
    w = at - i
    K = p.K.reshape(N, 2, len(Z))
    trim = p.trim.reshape(N, 3)
    gains = (1.0 - w) * K[i] + w * K[i + 1]
    alpha0, de0, thr0 = (1.0 - w) * trim[i] + w * trim[i + 1]
    z = np.array([e2, alpha - alpha0, e1, e1_dot, s.int_e1, s.int_e2])
    de_raw, thr_raw = de0 - gains[0] @ z, thr0 - gains[1] @ z
    de = min(max(de_raw, de_min), de_max)
    throttle = min(max(thr_raw, throttle_min), throttle_max)
    i1, i2 = s.int_e1, s.int_e2
    if de == de_raw and throttle == thr_raw:          # conditional integration [choice]
        s.int_e1 = i1 + e1 * dt
        s.int_e2 = i2 + e2 * dt
    return de, throttle, i1, i2


class ScheduledLQR(Controller):
    """LQR with integral action, gain-scheduled over xi (module docstring)."""

    name = "lqr_schedule"
    description = "LQR on the reduced model's linearisations, scheduled over xi (python-control; docs/examples)"
    Params = LQRWeights
    # [choice] Bryson's rule: 1 m/s of speed, 2 deg of alpha, 0.5 deg of pitch, 3 deg/s of pitch
    # rate, 0.5 deg s and 2 m of the integrals; 5 deg of elevator, 0.3 of throttle. Guidance as
    # the example PID's (k_p = 0.01 rad/m).
    presets = {"default": LQRWeights(
        q_V=1.0, q_alpha=1.0 / math.radians(2.0) ** 2, q_theta=1.0 / math.radians(0.5) ** 2,
        q_q=1.0 / math.radians(3.0) ** 2, q_int_theta=1.0 / math.radians(0.5) ** 2, q_int_V=1.0 / 2.0 ** 2,
        r_de=1.0 / math.radians(5.0) ** 2, r_throttle=1.0 / 0.3 ** 2,
        guidance=AltitudeGuidance(k_p=0.01, k_i=1e-5))}
    fields = (*(f"K[{i}]" for i in range(N * 2 * len(Z))), *(f"trim[{i}]" for i in range(N * 3)))
    packer = staticmethod(schedule)
    inputs = ("dt", "xi", "V", "alpha", "e1", "e1_dot", "e2", "de_min", "de_max", "throttle_min",
              "throttle_max")
    outputs = ("de_cmd", "throttle_cmd", "int_e1", "int_e2")
    state = ("int_e1", "int_e2")
    named_step = staticmethod(lqr)
