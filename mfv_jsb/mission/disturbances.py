"""Composite disturbances of the two control channels (paper section 5, Eqs. 10-13).

    d1 = 0.05 exp(-0.01 t) cos(0.1 t)   [rad/s^2, added to theta'']
    d2 = 0.05 exp(-0.02 t) sin(0.1 t)   [m/s^2, added to V']

In JSBSim they enter as a pitching moment I_y d1 and a body-x force m d2
(paper-model.md section 5); that conversion belongs to the plant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from mfv_jsb.checks import require_choice, require_finite, require_non_negative
from mfv_jsb.jit import block, kernel

__all__ = ["Disturbance", "disturbance", "max_abs"]

_KINDS = ("paper", "none")


@dataclass(frozen=True, slots=True)
class Disturbance:
    """Damped-harmonic disturbances ``d1 = s A1 e^(-a1 t) cos(w1 t)``, ``d2 = s A2 e^(-a2 t) sin(w2 t)``.

    Parameters
    ----------
    kind : {"paper", "none"}
        ``"none"`` gives d1 = d2 = 0 whatever the other fields.
    scale : float
        Factor ``s`` >= 0 on both channels (1 = the paper's values).
    d1_amplitude : float
        A1 [rad/s^2] (paper 0.05).
    d1_decay_per_s, d1_omega_rad_s : float
        a1 [1/s] (paper 0.01) and w1 [rad/s] (paper 0.1).
    d2_amplitude : float
        A2 [m/s^2] (paper 0.05).
    d2_decay_per_s, d2_omega_rad_s : float
        a2 [1/s] (paper 0.02) and w2 [rad/s] (paper 0.1).
    """

    kind: Literal["paper", "none"] = "paper"
    scale: float = 1.0
    d1_amplitude: float = 0.05
    d1_decay_per_s: float = 0.01
    d1_omega_rad_s: float = 0.1
    d2_amplitude: float = 0.05
    d2_decay_per_s: float = 0.02
    d2_omega_rad_s: float = 0.1

    def __post_init__(self) -> None:
        require_choice(self, "kind", _KINDS)
        require_finite(self, "d1_amplitude", "d1_omega_rad_s", "d2_amplitude", "d2_omega_rad_s")
        # A negative decay would grow without bound; Theorem 1 needs a bound.
        require_non_negative(self, "scale", "d1_decay_per_s", "d2_decay_per_s")


#: A disturbance's parameter block (enabled: 0 for kind "none", else 1).
FIELDS = ("enabled", "scale", "d1_amplitude", "d1_decay_per_s", "d1_omega_rad_s",
          "d2_amplitude", "d2_decay_per_s", "d2_omega_rad_s")
ENABLED, SCALE, A1, DECAY1, OMEGA1, A2, DECAY2, OMEGA2 = range(len(FIELDS))


def pack(dist: Disturbance) -> tuple[float, ...]:
    """The FIELDS block of a disturbance."""
    d = dist
    return block(FIELDS, (d.kind != "none", d.scale, d.d1_amplitude, d.d1_decay_per_s,
                          d.d1_omega_rad_s, d.d2_amplitude, d.d2_decay_per_s, d.d2_omega_rad_s))


@kernel
def disturbance_kernel(p: np.ndarray, o: int, t: float) -> tuple[float, float]:
    """(d1, d2) at t from the FIELDS block at ``p[o:]``."""
    if p[o + ENABLED] == 0.0:
        return 0.0, 0.0
    s = p[o + SCALE]
    d1 = s * p[o + A1] * math.exp(-p[o + DECAY1] * t) * math.cos(p[o + OMEGA1] * t)
    d2 = s * p[o + A2] * math.exp(-p[o + DECAY2] * t) * math.sin(p[o + OMEGA2] * t)
    return d1, d2


def disturbance(dist: Disturbance, t: float) -> tuple[float, float]:
    """Disturbances at time t [s] (paper section 5).

    Returns
    -------
    d1 : float
        On theta'' [rad/s^2].
    d2 : float
        On V' [m/s^2].
    """
    return disturbance_kernel(np.array(pack(dist)), 0, float(t))


def _sup_damped_sin(decay: float, omega: float) -> float:
    """sup over t >= 0 of |exp(-a t) sin(w t)|, a >= 0.

    The first stationary point, tan(w t*) = w / a, is the largest peak (later peaks
    repeat |sin| with a smaller exponential).
    """
    w = abs(omega)
    if w == 0.0:
        return 0.0
    if decay == 0.0:
        return 1.0
    wt = math.atan(w / decay)
    return math.exp(-decay * wt / w) * math.sin(wt)


def max_abs(dist: Disturbance) -> tuple[float, float]:
    """Bounds ``(sup |d1|, sup |d2|)`` over t >= 0, for Theorem 1's ``eta_i > |d_i|max``.

    ``|d1|`` peaks at t = 0 (cosine, decaying envelope); ``|d2|`` at the first
    stationary point of the damped sine. Paper values: (0.05, 0.0373).
    """
    if dist.kind == "none":
        return 0.0, 0.0
    s = dist.scale
    return (
        s * abs(dist.d1_amplitude),
        s * abs(dist.d2_amplitude) * _sup_damped_sin(dist.d2_decay_per_s, dist.d2_omega_rad_s),
    )
