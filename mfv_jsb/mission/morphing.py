"""Morphing schedules xi(t) (paper section 5, Fig. 3).

The paper: xi = 0 before 10 s, rises to 1 between 10 s and 60 s, 1 after. Fig. 3's
shape was lost in extraction: [choice] a linear ramp by default, a C1 smoothstep
``3p^2 - 2p^3`` as an option (paper-model.md section 5).

Kinds:
    "linear"      xi_start -> xi_end linearly over (t_start, t_end]   (default 0 -> 1, 10 -> 60 s)
    "smooth"      the same endpoints, smoothstep in between (xi and xi' continuous)
    "retraction"  a linear ramp down, default 1 -> 0
    "hold"        constant xi_start (t_start, t_end unused)

Convention (shared with references.py): the ramp acts on the half-open interval
(t_start, t_end], so the rate at t_start is 0 and at t_end it is the ramp's slope,
as in the paper's altitude profile ``h_d = 3000 (t <= 10), 2970 + 3 t (10 < t <= 60)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from mfv_jsb.checks import require_choice
from mfv_jsb.jit import block, kernel

__all__ = ["MorphingSchedule", "linear_ramp", "xi_at", "xi_rate_at"]

_KINDS = ("linear", "smooth", "hold", "retraction")
# Default (xi_start, xi_end) per kind, used when a field is left as None.
_DEFAULT_XI = {"linear": (0.0, 1.0), "smooth": (0.0, 1.0), "retraction": (1.0, 0.0), "hold": (0.0, None)}


@kernel
def linear_ramp(t: float, t_start: float, t_end: float) -> tuple[float, float]:
    """Fraction p of a ramp and its rate dp/dt at time t.

    p = 0 for t <= t_start, (t - t_start)/(t_end - t_start) on (t_start, t_end], 1 after;
    dp/dt = 1/(t_end - t_start) on (t_start, t_end], else 0. With t_end == t_start it is a
    step at t_start (p = 1 for t > t_start) with rate 0.
    """
    if t <= t_start:
        return 0.0, 0.0
    if t > t_end:
        return 1.0, 0.0
    span = t_end - t_start
    return (t - t_start) / span, 1.0 / span


@dataclass(frozen=True, slots=True)
class MorphingSchedule:
    """Morphing parameter schedule xi(t), xi in [0, 1] (0 = retracted wing, 1 = extended).

    Parameters
    ----------
    kind : {"linear", "smooth", "hold", "retraction"}
    t_start, t_end : float
        Ramp start and end [s]; ``t_end > t_start`` for ramps (paper 10 s and 60 s).
    xi_start, xi_end : float or None
        Values before and after the ramp. None takes the kind's default
        (linear, smooth: 0 -> 1; retraction: 1 -> 0; hold: xi_end = xi_start = 0).
    """

    kind: Literal["linear", "smooth", "hold", "retraction"] = "linear"
    t_start: float = 10.0
    t_end: float = 60.0
    xi_start: float | None = None
    xi_end: float | None = None

    def __post_init__(self) -> None:
        require_choice(self, "kind", _KINDS)
        x0, x1 = _DEFAULT_XI[self.kind]
        if self.xi_start is not None:
            x0 = self.xi_start
        if self.kind == "hold":
            if self.xi_end is not None and self.xi_end != x0:
                raise ValueError("MorphingSchedule.xi_end must equal xi_start (or be omitted) for kind 'hold'")
            x1 = x0
        elif self.xi_end is not None:
            x1 = self.xi_end
        object.__setattr__(self, "xi_start", x0)
        object.__setattr__(self, "xi_end", x1)
        for name in ("xi_start", "xi_end"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"MorphingSchedule.{name} must be in [0, 1], got {value!r}")
        if self.kind == "retraction" and not x1 < x0:
            raise ValueError("MorphingSchedule.xi_end must be < xi_start for kind 'retraction'")
        if self.kind != "hold":
            if not (math.isfinite(self.t_start) and math.isfinite(self.t_end)):
                raise ValueError("MorphingSchedule.t_start and t_end must be finite for a ramp")
            if not self.t_end > self.t_start:
                raise ValueError(
                    f"MorphingSchedule.t_end ({self.t_end!r}) must be > t_start ({self.t_start!r}) for a ramp"
                )


#: A schedule's parameter block; kind indexes ("linear", "smooth", "hold", "retraction").
FIELDS = ("kind", "t_start", "t_end", "xi_start", "xi_end")
KIND, T_START, T_END, XI_START, XI_END = range(len(FIELDS))
_SMOOTH, _HOLD = float(_KINDS.index("smooth")), float(_KINDS.index("hold"))


def pack(schedule: MorphingSchedule) -> tuple[float, ...]:
    """The FIELDS block of a schedule."""
    s = schedule
    return block(FIELDS, (_KINDS.index(s.kind), s.t_start, s.t_end, s.xi_start, s.xi_end))


@kernel
def fraction_kernel(p: np.ndarray, o: int, t: float) -> tuple[float, float]:
    """Fraction of the way from xi_start to xi_end, and its rate, at t (FIELDS block at ``p[o:]``)."""
    kind = p[o + KIND]
    if kind == _HOLD:
        return 0.0, 0.0
    f, df = linear_ramp(t, p[o + T_START], p[o + T_END])
    if kind == _SMOOTH:
        # [choice] smoothstep: C1, xi' = 0 at both ends.
        return f * f * (3.0 - 2.0 * f), 6.0 * f * (1.0 - f) * df
    return f, df


@kernel
def xi_kernel(p: np.ndarray, o: int, t: float) -> float:
    """xi(t) of the FIELDS block at ``p[o:]``."""
    f, _ = fraction_kernel(p, o, t)
    return p[o + XI_START] + (p[o + XI_END] - p[o + XI_START]) * f


def xi_at(schedule: MorphingSchedule, t: float) -> float:
    """Morphing parameter xi at time t [s]."""
    return xi_kernel(np.array(pack(schedule)), 0, float(t))


def xi_rate_at(schedule: MorphingSchedule, t: float) -> float:
    """xi' [1/s] at time t (on the ramp's (t_start, t_end], see the module note)."""
    _, df = fraction_kernel(np.array(pack(schedule)), 0, float(t))
    return (schedule.xi_end - schedule.xi_start) * df
