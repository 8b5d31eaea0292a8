"""Speed and altitude references (paper section 5).

    V_d = 50 m/s,  V_d' = 0
    h_d = 3000 (t <= 10),  2970 + 3 t (10 < t <= 60),  3150 (60 < t)   [m]

The altitude profile is parametrised as (h0, t_climb_start, t_climb_end, climb_rate).
The speed reference may change by ``dV`` as a linear ramp over (t_start, t_end], or a
step at t_start when t_end == t_start (not in the paper; default: constant).
Ramps share morphing.linear_ramp, so all schedules use the interval (t_start, t_end].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mfv_jsb.jit import block, kernel
from mfv_jsb.mission.morphing import linear_ramp

__all__ = ["AltitudeProfile", "SpeedReference", "altitude_at", "speed_at"]


def _check_times(owner: str, t_start: float, t_end: float) -> None:
    if not t_start >= 0.0:
        raise ValueError(f"{owner} start time must be >= 0 s (inf = never), got {t_start!r}")
    if not t_end >= t_start:
        raise ValueError(f"{owner} end time ({t_end!r}) must be >= its start time ({t_start!r})")
    if math.isfinite(t_start) and not math.isfinite(t_end):
        raise ValueError(f"{owner} end time must be finite when its start time is")


@dataclass(frozen=True, slots=True)
class SpeedReference:
    """Airspeed reference V_d [m/s]: ``V0`` then a ramp (or step) of ``dV`` over (t_start, t_end].

    Parameters
    ----------
    V0 : float
        Initial reference [m/s] (paper 50).
    dV : float
        Change of the reference [m/s] (default 0: constant).
    t_start, t_end : float
        Ramp start and end [s]; equal values give a step; inf = never.
    """

    V0: float = 50.0
    dV: float = 0.0
    t_start: float = math.inf
    t_end: float = math.inf

    def __post_init__(self) -> None:
        for name in ("V0", "dV"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"SpeedReference.{name} must be a finite number, got {getattr(self, name)!r}")
        if not (self.V0 > 0.0 and self.V0 + self.dV > 0.0):
            raise ValueError("SpeedReference.V0 and V0 + dV must be > 0 m/s")
        _check_times("SpeedReference", self.t_start, self.t_end)


@dataclass(frozen=True, slots=True)
class AltitudeProfile:
    """Altitude reference h_d [m]: hold ``h0``, climb at ``climb_rate`` over (t_climb_start, t_climb_end], hold.

    Defaults are the paper's: 3000 m, climb 3 m/s from 10 s to 60 s, 3150 m after.
    """

    h0: float = 3000.0
    t_climb_start: float = 10.0
    t_climb_end: float = 60.0
    climb_rate: float = 3.0

    def __post_init__(self) -> None:
        for name in ("h0", "climb_rate"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"AltitudeProfile.{name} must be a finite number, got {getattr(self, name)!r}")
        _check_times("AltitudeProfile climb", self.t_climb_start, self.t_climb_end)


#: The references' parameter block: speed (V0, dV, ramp) then altitude profile.
FIELDS = ("V0", "dV", "t_start", "t_end", "h0", "t_climb_start", "t_climb_end", "climb_rate")
V0, DV, T_START, T_END, H0, T_CLIMB_START, T_CLIMB_END, CLIMB_RATE = range(len(FIELDS))


def pack(speed: SpeedReference, altitude: AltitudeProfile) -> tuple[float, ...]:
    """The FIELDS block of a speed reference and an altitude profile."""
    a = altitude
    return block(FIELDS, (speed.V0, speed.dV, speed.t_start, speed.t_end,
                          a.h0, a.t_climb_start, a.t_climb_end, a.climb_rate))


@kernel
def speed_kernel(p: np.ndarray, o: int, t: float) -> tuple[float, float]:
    """(V_d, V_d') at t from the FIELDS block at ``p[o:]``."""
    f, df = linear_ramp(t, p[o + T_START], p[o + T_END])
    return p[o + V0] + p[o + DV] * f, p[o + DV] * df


@kernel
def altitude_kernel(p: np.ndarray, o: int, t: float) -> tuple[float, float]:
    """(h_d, h_d') at t from the FIELDS block at ``p[o:]`` (paper section 5)."""
    t0, t1 = p[o + T_CLIMB_START], p[o + T_CLIMB_END]
    if not math.isfinite(t0):
        return p[o + H0], 0.0
    f, df = linear_ramp(t, t0, t1)
    total = p[o + CLIMB_RATE] * (t1 - t0)
    return p[o + H0] + total * f, total * df


def speed_at(ref: SpeedReference, t: float) -> tuple[float, float]:
    """``(V_d [m/s], V_d' [m/s^2])`` at time t [s]."""
    return speed_kernel(np.array(pack(ref, AltitudeProfile())), 0, float(t))


def altitude_at(profile: AltitudeProfile, t: float) -> tuple[float, float]:
    """``(h_d [m], h_d' [m/s])`` at time t [s] (paper section 5)."""
    return altitude_kernel(np.array(pack(SpeedReference(), profile)), 0, float(t))
