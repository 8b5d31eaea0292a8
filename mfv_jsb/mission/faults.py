"""Actuator faults and physical actuator limits (paper Eqs. 7-8, Table 1, Table 4).

The paper's fault model, per actuator i (1 = elevator, 2 = throttle), is

    u_i = lambda_i v_i + r_i u_i*(t)                                   # Eq. 7-8

with v the controller output and u what reaches the plant. ``lambda_i`` in [0, 1]
is the remaining effectiveness (loss of effectiveness, LOE, when < 1) and
``r_i u_i*(t)`` a time-varying bias. Each part has its own onset time: before it
the part is absent (lambda = 1, r = 0), from the onset on (``t >= t_onset``) it acts.

The bias ``u*(t)`` is a function of *absolute* simulation time t, as in the paper
(``0.05 cos(0.01 t)``), not of the time elapsed since the onset.

The physical limits (|delta_e| <= 20 deg, 0 <= throttle <= 1) are applied to u
*after* the fault (paper-model.md section 4, [choice]); `apply_faults` reports
when a limit clipped the signal.

Everything on the per-step path uses plain floats and `math` (docs/conventions.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, NamedTuple

import numpy as np

from mfv_jsb.checks import Range, require_choice, require_finite
from mfv_jsb.jit import block, kernel

__all__ = [
    "ACTUATORS",
    "ActuatorFault",
    "ActuatorLimits",
    "Bias",
    "FaultEvent",
    "FaultSet",
    "apply_faults",
    "classify",
    "fault_events",
    "paper_case",
]

ACTUATORS = ("elevator", "throttle")
_UNITS = {"elevator": "rad", "throttle": "-"}
_SHAPES = ("cos", "sin", "const")

LOE = "loss of effectiveness"
BIAS = "time-varying bias"


def _onset(owner: str, name: str, value: float) -> None:
    # inf is allowed and means "never"; NaN fails the comparison.
    if not value >= 0.0:
        raise ValueError(f"{owner}.{name} must be >= 0 s (inf = never), got {value!r}")


@dataclass(frozen=True, slots=True)
class Bias:
    """Time-varying additive bias ``u*(t)`` of one actuator (Eq. 7).

    Parameters
    ----------
    shape : {"cos", "sin", "const"}
        ``amplitude * cos(omega t + phase)``, ``amplitude * sin(omega t + phase)``
        or the constant ``amplitude``.
    amplitude : float
        In the actuator's unit: rad for the elevator, throttle fraction [-] for the throttle.
    omega_rad_s : float
        Angular frequency [rad/s] (paper: 0.01). Ignored for ``"const"``.
    phase_rad : float
        Phase [rad], default 0.

    Notes
    -----
    t is the absolute simulation time, as in the paper's ``0.05 cos(0.01 t)``.
    """

    shape: Literal["cos", "sin", "const"] = "cos"
    amplitude: float = 0.0
    omega_rad_s: float = 0.0
    phase_rad: float = 0.0

    def __post_init__(self) -> None:
        require_choice(self, "shape", _SHAPES)
        require_finite(self, "amplitude", "omega_rad_s", "phase_rad")

    def value(self, t: float) -> float:
        """Bias ``u*(t)`` at absolute time t [s]."""
        return bias_kernel(float(_SHAPES.index(self.shape)), self.amplitude, self.omega_rad_s,
                           self.phase_rad, float(t))

    def describe(self, unit: str = "") -> str:
        """Human-readable formula, e.g. ``"0.05 cos(0.01 t) rad"``."""
        if self.shape == "const":
            text = f"{self.amplitude:g}"
        else:
            arg = f"{self.omega_rad_s:g} t"
            if self.phase_rad:
                arg += f" + {self.phase_rad:g}"
            text = f"{self.amplitude:g} {self.shape}({arg})"
        return f"{text} {unit}".rstrip()


@dataclass(frozen=True, slots=True)
class ActuatorFault:
    """Fault of one actuator: ``u = lambda v + r u*(t)`` (Eqs. 7-8).

    Parameters
    ----------
    lambda_ : float
        Remaining effectiveness in [0, 1] from ``t_loe`` on (1 = healthy).
    t_loe : float
        Onset of the loss of effectiveness [s]; ``inf`` = never.
    bias : Bias or None
        The bias ``u*(t)``; None = no bias (r = 0).
    t_bias : float
        Onset of the bias [s] (r = 1 for ``t >= t_bias``); ``inf`` = never.

    Notes
    -----
    [choice] Onsets default to 0 s: a fault given without an onset time acts from the
    start, rather than silently never.
    """

    lambda_: float = 1.0
    t_loe: float = 0.0
    bias: Bias | None = None
    t_bias: float = 0.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.lambda_ <= 1.0:
            raise ValueError(f"ActuatorFault.lambda_ must be in [0, 1], got {self.lambda_!r}")
        _onset("ActuatorFault", "t_loe", self.t_loe)
        _onset("ActuatorFault", "t_bias", self.t_bias)
        if self.bias is not None and not isinstance(self.bias, Bias):
            raise ValueError(f"ActuatorFault.bias must be a Bias or None, got {self.bias!r}")

    def lambda_at(self, t: float) -> float:
        """Effectiveness lambda at time t (1 before ``t_loe``)."""
        return self.lambda_ if t >= self.t_loe else 1.0

    def r_at(self, t: float) -> int:
        """Bias indicator r in {0, 1} at time t (Table 1)."""
        return 1 if self.bias is not None and t >= self.t_bias else 0

    def bias_at(self, t: float) -> float:
        """Additive term ``r u*(t)`` at time t."""
        return self.bias.value(t) if self.r_at(t) else 0.0

    def apply(self, t: float, v: float) -> float:
        """Faulty actuator output ``u = lambda v + r u*(t)`` (Eq. 7), before limits."""
        return actuator_kernel(np.array(self.pack()), 0, float(t), float(v))

    def pack(self) -> tuple[float, ...]:
        """The ACTUATOR_FIELDS block of this fault."""
        b = self.bias
        shape, amp, omega, phase = ((_SHAPES.index(b.shape), b.amplitude, b.omega_rad_s, b.phase_rad)
                                    if b is not None else (0, 0.0, 0.0, 0.0))
        return block(ACTUATOR_FIELDS, (self.lambda_, self.t_loe, b is not None, shape, amp, omega,
                                       phase, self.t_bias))

    def kind_at(self, t: float) -> str:
        """Table 1 class of this actuator at time t."""
        return classify(self.lambda_at(t), self.r_at(t))


@dataclass(frozen=True, slots=True)
class FaultSet:
    """Faults of both actuators (default: healthy)."""

    elevator: ActuatorFault = field(default_factory=ActuatorFault)
    throttle: ActuatorFault = field(default_factory=ActuatorFault)

    def __post_init__(self) -> None:
        for name in ACTUATORS:
            if not isinstance(getattr(self, name), ActuatorFault):
                raise ValueError(f"FaultSet.{name} must be an ActuatorFault")


#: A control surface's deflection limits (a scenario's ``limits`` and the realism servos'):
#: docs/realism.md, section 11. [choice] Checked where a file is read; the dataclass takes any
#: finite limits (the kernels' tests use +-10 rad as "no clipping").
SURFACE_RANGE = Range(math.radians(-90.0), math.radians(90.0),
                      "a deflection beyond 90 deg is no longer a surface deflection", "rad")


@dataclass(frozen=True, slots=True)
class ActuatorLimits:
    """Physical actuator limits, applied after the fault (paper-model.md section 4, [choice])."""

    de_min_rad: float = math.radians(-20.0)
    de_max_rad: float = math.radians(20.0)
    throttle_min: float = 0.0
    throttle_max: float = 1.0

    def __post_init__(self) -> None:
        for lo, hi in (("de_min_rad", "de_max_rad"), ("throttle_min", "throttle_max")):
            require_finite(self, lo, hi)
            if not getattr(self, lo) < getattr(self, hi):
                raise ValueError(f"ActuatorLimits.{lo} must be < ActuatorLimits.{hi}")


class FaultEvent(NamedTuple):
    """Onset of one part of an actuator fault."""

    t: float
    actuator: str
    kind: str
    description: str


#: One actuator's fault block; shape indexes ("cos", "sin", "const"), has_bias is 0 or 1.
ACTUATOR_FIELDS = ("lambda", "t_loe", "has_bias", "shape", "amplitude", "omega", "phase", "t_bias")
LAMBDA, T_LOE, HAS_BIAS, SHAPE, AMPLITUDE, OMEGA, PHASE, T_BIAS = range(len(ACTUATOR_FIELDS))
#: The block of a fault set and its limits, as :func:`apply_faults_kernel` reads it.
FIELDS = tuple(f"elevator.{n}" for n in ACTUATOR_FIELDS) + \
    tuple(f"throttle.{n}" for n in ACTUATOR_FIELDS) + \
    ("de_min_rad", "de_max_rad", "throttle_min", "throttle_max")
ELEVATOR, THROTTLE = 0, len(ACTUATOR_FIELDS)
DE_MIN, DE_MAX, THR_MIN, THR_MAX = range(2 * len(ACTUATOR_FIELDS), len(FIELDS))


def pack(faults: FaultSet, limits: ActuatorLimits) -> tuple[float, ...]:
    """The FIELDS block of a fault set and actuator limits."""
    return block(FIELDS, (*faults.elevator.pack(), *faults.throttle.pack(), limits.de_min_rad,
                          limits.de_max_rad, limits.throttle_min, limits.throttle_max))


@kernel
def bias_kernel(shape: float, amplitude: float, omega: float, phase: float, t: float) -> float:
    """``u*(t)``: amplitude cos(omega t + phase) (shape 0), sin (1) or the constant (2)."""
    if shape == 0.0:
        return amplitude * math.cos(omega * t + phase)
    if shape == 1.0:
        return amplitude * math.sin(omega * t + phase)
    return amplitude


@kernel
def actuator_kernel(p: np.ndarray, o: int, t: float, v: float) -> float:
    """``u = lambda v + r u*(t)`` (Eq. 7) for the ACTUATOR_FIELDS block at ``p[o:]``."""
    lam = p[o + LAMBDA] if t >= p[o + T_LOE] else 1.0
    bias = 0.0
    if p[o + HAS_BIAS] != 0.0 and t >= p[o + T_BIAS]:
        bias = bias_kernel(p[o + SHAPE], p[o + AMPLITUDE], p[o + OMEGA], p[o + PHASE], t)
    return lam * v + bias


@kernel
def _clip(u: float, lo: float, hi: float) -> tuple[float, bool]:
    # NaN passes through unflagged, so the loop's non-finite check sees it.
    if u > hi:
        return hi, True
    if u < lo:
        return lo, True
    return u, False


@kernel
def apply_faults_kernel(p: np.ndarray, o: int, t: float, v_e: float, v_t: float):
    """:func:`apply_faults` on the FIELDS block at ``p[o:]``."""
    u_e, sat_e = _clip(actuator_kernel(p, o + ELEVATOR, t, v_e), p[o + DE_MIN], p[o + DE_MAX])
    u_t, sat_t = _clip(actuator_kernel(p, o + THROTTLE, t, v_t), p[o + THR_MIN], p[o + THR_MAX])
    return u_e, u_t, sat_e, sat_t


def apply_faults(
    faults: FaultSet, limits: ActuatorLimits, t: float, v_e: float, v_t: float
) -> tuple[float, float, bool, bool]:
    """Controller outputs -> plant inputs: fault (Eq. 7), then physical limits.

    Parameters
    ----------
    faults, limits : FaultSet, ActuatorLimits
    t : float
        Absolute time [s].
    v_e, v_t : float
        Commanded elevator [rad] and throttle [-].

    Returns
    -------
    u_e, u_t : float
        Elevator [rad] and throttle [-] reaching the plant.
    sat_e, sat_t : bool
        True when the limit clipped that channel at this step (exactly at a limit: False).
    """
    return apply_faults_kernel(np.array(pack(faults, limits)), 0, float(t), float(v_e), float(v_t))


def classify(lambda_: float, r: int) -> str:
    """Table 1: fault class from effectiveness lambda in [0, 1] and bias indicator r in {0, 1}.

    Returns one of "healthy", "loss of effectiveness", "time-varying bias",
    "loss of effectiveness and bias".
    """
    if not 0.0 <= lambda_ <= 1.0:
        raise ValueError(f"lambda_ must be in [0, 1], got {lambda_!r}")
    if r not in (0, 1):
        raise ValueError(f"r must be 0 or 1, got {r!r}")
    loe = lambda_ < 1.0
    if loe and r:
        return f"{LOE} and bias"
    if loe:
        return LOE
    return BIAS if r else "healthy"


def fault_events(faults: FaultSet) -> list[FaultEvent]:
    """Onset events of every fault part that ever acts, sorted by time (elevator first on ties).

    An LOE counts when ``lambda_ < 1`` and ``t_loe`` is finite; a bias when it is given,
    its amplitude is non-zero and ``t_bias`` is finite.
    """
    events: list[FaultEvent] = []
    for name in ACTUATORS:
        f: ActuatorFault = getattr(faults, name)
        if f.lambda_ < 1.0 and math.isfinite(f.t_loe):
            text = f"{name} effectiveness {100.0 * f.lambda_:g} % (lambda = {f.lambda_:g})"
            events.append(FaultEvent(float(f.t_loe), name, LOE, text))
        if f.bias is not None and f.bias.amplitude != 0.0 and math.isfinite(f.t_bias):
            text = f"{name} bias {f.bias.describe(_UNITS[name])}"
            events.append(FaultEvent(float(f.t_bias), name, BIAS, text))
    return sorted(events, key=lambda e: (e.t, ACTUATORS.index(e.actuator), e.kind))


# Table 4 (Scenario 1): (lambda_elevator, lambda_throttle, bias amplitude a);
# the elevator bias is a/10 cos(0.01 t) rad, the throttle bias a cos(0.01 t).
_TABLE4 = {
    1: (1.0, 1.0, 0.0),
    2: (0.8, 1.0, 0.5),
    3: (0.9, 0.8, 0.6),
    4: (0.85, 0.85, 0.7),
    5: (0.75, 0.75, 0.5),
}
PAPER_BIAS_OMEGA_RAD_S = 0.01


def paper_case(n: int, *, t_loe: float = 30.0, t_bias: float = 50.0) -> FaultSet:
    """Faults of the paper's Table 4 case ``n`` (1-5); Scenario 2 uses case 2.

    LOE from ``t_loe`` (30 s), bias ``u1* = a/10 cos(0.01 t)`` [rad] and
    ``u2* = a cos(0.01 t)`` [-] from ``t_bias`` (50 s). Case 1 is healthy.
    """
    if n not in _TABLE4:
        raise ValueError(f"paper case must be one of {sorted(_TABLE4)}, got {n!r}")
    lam_e, lam_t, a = _TABLE4[n]
    bias_e = Bias("cos", a / 10.0, PAPER_BIAS_OMEGA_RAD_S) if a else None
    bias_t = Bias("cos", a, PAPER_BIAS_OMEGA_RAD_S) if a else None
    return FaultSet(
        elevator=ActuatorFault(lam_e, t_loe, bias_e, t_bias),
        throttle=ActuatorFault(lam_t, t_loe, bias_t, t_bias),
    )
