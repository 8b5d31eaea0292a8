"""Faults of one wing half's morphing actuator: the span of that half stops following xi(t).

The telescoping panels of the two halves are driven by their own actuators; a fault of one
makes the wing asymmetric (docs/aero-data.md, asymmetric morphing). From its onset
(``t >= t_onset``) the faulty half's deformation ``xi_side``:

    "stuck"    holds the value it had at the onset
    "slow"     follows the command at ``rate_ratio`` times the schedule's rate
               (xi_side' = clip(xi - xi_side, +-rate_ratio * r_max * dt) per plant step,
               r_max the schedule's largest rate), so it reaches the command late
    "runaway"  moves at ``rate_per_s`` towards ``limit`` and stays there, whatever the command

The healthy half follows xi(t). Before the onset both follow it. [choice] One faulty half at a
time: the issue's failure case, and the sign of the resulting roll is then the side's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from mfv_jsb.checks import require_choice, require_positive
from mfv_jsb.jit import block, kernel
from mfv_jsb.mission.morphing import MorphingSchedule, xi_at

__all__ = ["MorphingFault", "FIELDS", "STATE", "pack", "side_kernel", "sides_at", "max_rate"]

SIDES = ("left", "right")
KINDS = ("stuck", "slow", "runaway")


@dataclass(frozen=True, slots=True)
class MorphingFault:
    """A fault of one half's morphing actuator (module docstring).

    Parameters
    ----------
    side : {"left", "right"}
    kind : {"stuck", "slow", "runaway"}
    t_onset : float
        Onset [s] (>= 0; ``inf`` = never).
    rate_ratio : float
        "slow": the half's rate as a fraction of the schedule's, in (0, 1).
    rate_per_s : float
        "runaway": the half's rate [1/s], > 0.
    limit : float
        "runaway": the deformation it runs to, in [0, 1].
    """

    side: Literal["left", "right"] = "left"
    kind: Literal["stuck", "slow", "runaway"] = "stuck"
    t_onset: float = 30.0
    rate_ratio: float = 0.5
    rate_per_s: float = 0.05
    limit: float = 1.0

    def __post_init__(self) -> None:
        require_choice(self, "side", SIDES)
        require_choice(self, "kind", KINDS)
        if not self.t_onset >= 0.0:
            raise ValueError(f"MorphingFault.t_onset must be >= 0 s (inf = never), got {self.t_onset!r}")
        if not 0.0 < self.rate_ratio < 1.0:
            raise ValueError(f"MorphingFault.rate_ratio must be in (0, 1), got {self.rate_ratio!r}")
        require_positive(self, "rate_per_s")
        if not 0.0 <= self.limit <= 1.0:
            raise ValueError(f"MorphingFault.limit must be in [0, 1], got {self.limit!r}")

    def describe(self) -> str:
        """One line for the run's events, e.g. ``"left half stuck"``."""
        what = {"stuck": "stuck", "slow": f"slow ({self.rate_ratio:g} of the commanded rate)",
                "runaway": f"running away to xi = {self.limit:g} at {self.rate_per_s:g}/s"}[self.kind]
        return f"{self.side} half {what}"


#: The block's packed fields: the fault, the plant step, the schedule's largest rate.
FIELDS = ("right", "kind", "t_onset", "rate_ratio", "rate_per_s", "limit", "dt", "r_max")
RIGHT, KIND, T_ONSET, RATIO, RATE, LIMIT, DT, R_MAX = range(len(FIELDS))
#: Run state: the faulty half's deformation.
STATE = ("xi_faulty",)
_STUCK, _SLOW = float(KINDS.index("stuck")), float(KINDS.index("slow"))


def max_rate(schedule: MorphingSchedule) -> float:
    """The schedule's largest |xi'| [1/s] (a smoothstep peaks at 1.5 times the linear rate)."""
    if schedule.kind == "hold":
        return 0.0
    linear = abs(schedule.xi_end - schedule.xi_start) / (schedule.t_end - schedule.t_start)
    return 1.5 * linear if schedule.kind == "smooth" else linear


def pack(fault: MorphingFault, schedule: MorphingSchedule, dt_plant: float) -> tuple[float, ...]:
    """The FIELDS block of ``fault`` on ``schedule`` at plant step ``dt_plant``."""
    f = fault
    return block(FIELDS, (f.side == "right", KINDS.index(f.kind), f.t_onset, f.rate_ratio,
                          f.rate_per_s, f.limit, dt_plant, max_rate(schedule)))


@kernel
def _towards(x: float, target: float, step: float) -> float:
    """x moved towards target by at most step."""
    d = target - x
    return target if abs(d) <= step else x + math.copysign(step, d)


@kernel
def side_kernel(p: np.ndarray, o: int, s: np.ndarray, so: int, t: float, xi: float) -> tuple[float, float]:
    """(xi_left, xi_right) at one plant step; ``s[so]`` holds the faulty half's deformation."""
    if t >= p[o + T_ONSET]:
        kind = p[o + KIND]
        if kind == _SLOW:
            s[so] = _towards(s[so], xi, p[o + RATIO] * p[o + R_MAX] * p[o + DT])
        elif kind != _STUCK:
            s[so] = _towards(s[so], p[o + LIMIT], p[o + RATE] * p[o + DT])
    else:
        s[so] = xi
    if p[o + RIGHT] != 0.0:
        return xi, s[so]
    return s[so], xi


def sides_at(fault: MorphingFault, schedule: MorphingSchedule, times: np.ndarray,
             dt_plant: float) -> np.ndarray:
    """(xi_left, xi_right) over consecutive plant steps ``times`` (rows), from xi(times[0])."""
    p, s = np.array(pack(fault, schedule, dt_plant)), np.array([xi_at(schedule, float(times[0]))])
    return np.array([side_kernel(p, 0, s, 0, float(t), xi_at(schedule, float(t))) for t in times])
