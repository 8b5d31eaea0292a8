"""The closed loop: one plant-agnostic path from a run description to a :class:`RunResult`.

Each control step (zero-order hold over ``dt_control``, an integer multiple of ``dt_plant``)::

    x = plant.state()                                  # SI, radians
    stop if non-finite, at the ground, alpha outside the tables, speed outside its envelope
    theta_d, theta_d', theta_d'' = guidance(h, h_d)    # Eq. 16 + command filter
    v = controller(Tracking, Subsystems)               # f1 g1 f2 g2 from the reduced model at x
    u = faults(t, v) -> actuator limits                # Eqs. 7-8, limits after the fault
    log; plant.step(u, xi(t), d(t)) for each plant step of the control step

The exogenous signals (xi, d1, d2) are evaluated at every plant step; only the controller is
sampled. The run description holds no run state: a run is a pure function of it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Literal, NamedTuple

import numpy as np

from mfv_jsb import aero as aero_mod
from mfv_jsb.control import CONTROLLERS
from mfv_jsb.control.common import Tracking
from mfv_jsb.control.ppc import PerformanceEnvelope
from mfv_jsb.control.guidance import guidance_step, initial_guidance_state
from mfv_jsb.disturbances import Disturbance, disturbance
from mfv_jsb.faults import ActuatorLimits, FaultSet, apply_faults, fault_events
from mfv_jsb.model import ReducedModel, Trim
from mfv_jsb.morphing import MorphingSchedule, xi_at
from mfv_jsb.references import AltitudeProfile, SpeedReference, altitude_at, speed_at

#: Time-series columns, in order (design.md contract first, then controller internals).
COLUMNS = ("t", "V", "alpha_deg", "theta_deg", "q_dps", "h", "xi", "V_d", "h_d", "theta_d_deg",
           "e1_deg", "e2", "mu1_deg", "mu2", "s1", "s2", "de_cmd_deg", "de_deg",
           "throttle_cmd", "throttle", "eps1", "eps2", "d1", "d2")
#: Run statuses.
OK, DIVERGED, GROUND, ALPHA_RANGE, SPEED_RANGE, FUNNEL_BREACH = (
    "ok", "diverged", "ground", "alpha_out_of_range", "speed_out_of_range", "funnel_breach")


class Event(NamedTuple):
    """Something that happened during a run, at time ``t`` (s)."""

    t: float
    kind: str
    detail: str


@dataclass(frozen=True)
class RunSpec:
    """Everything one closed-loop run needs; no run state.

    Parameters
    ----------
    name
        Run name (a folder name in the outputs).
    plant
        ``"jsbsim"`` or ``"reduced"``.
    controller
        ``"smc_ppc"``, ``"smc"`` or ``"smc_rl"``.
    params
        The controller's parameter set (carries its altitude guidance in ``.guidance``).
    envelopes
        The (attitude [deg], velocity [m/s]) envelopes logged as mu1, mu2 and judged by the
        metrics. For SMC+PPC they are its own; the baselines are judged against the study's.
    breach_rule
        What a funnel breach does: ``"stop"`` ends the run with status ``funnel_breach``;
        ``"saturate"`` keeps flying with the transform evaluated at the clamped error
        (:func:`mfv_jsb.control.ppc.transform`) and records the breach as an event.
    """

    name: str
    plant: Literal["jsbsim", "reduced"]
    controller: str
    params: Any
    envelopes: tuple[PerformanceEnvelope, PerformanceEnvelope]
    faults: FaultSet = field(default_factory=FaultSet)
    limits: ActuatorLimits = field(default_factory=ActuatorLimits)
    disturbance: Disturbance = field(default_factory=Disturbance)
    morphing: MorphingSchedule = field(default_factory=MorphingSchedule)
    speed: SpeedReference = field(default_factory=SpeedReference)
    altitude: AltitudeProfile = field(default_factory=AltitudeProfile)
    duration_s: float = 140.0
    dt_plant_s: float = 0.01
    dt_control_s: float = 0.01
    breach_rule: Literal["stop", "saturate"] = "stop"
    log_every: int = 1
    V_min: float = 20.0
    V_max: float = 90.0


@dataclass(frozen=True)
class RunResult:
    """Outcome of one run: status, events and the logged time series (kept up to a stop)."""

    spec: RunSpec
    status: str
    message: str
    events: tuple[Event, ...]
    series: dict[str, np.ndarray]
    steps: int
    wall_s: float
    trim: Trim

    @property
    def ok(self) -> bool:
        """True when the run flew its whole duration."""
        return self.status == OK


def make_plant(spec: RunSpec, aero: aero_mod.AeroData):
    """The plant a spec asks for, at its plant step."""
    if spec.plant == "jsbsim":
        from mfv_jsb.plants.jsbsim import JSBSimPlant
        return JSBSimPlant(dt=spec.dt_plant_s)
    if spec.plant == "reduced":
        from mfv_jsb.plants.reduced import ReducedPlant
        return ReducedPlant(dt=spec.dt_plant_s, aero=aero)
    raise ValueError(f"unknown plant {spec.plant!r}")


def initial_trim(spec: RunSpec, plant, aero: aero_mod.AeroData) -> Trim:
    """Level trim at the references' initial speed and altitude and xi(0) (paper Table 2 [choice])."""
    V0, _ = speed_at(spec.speed, 0.0)
    h0, _ = altitude_at(spec.altitude, 0.0)
    xi0 = xi_at(spec.morphing, 0.0)
    if spec.plant == "jsbsim":
        from mfv_jsb.plants.jsbsim import trim
        return trim(V0, h0, xi0)
    return ReducedModel(aero, g=plant.model.g).trim(V0, h0, xi0)


def run(spec: RunSpec, aero: aero_mod.AeroData | None = None) -> RunResult:
    """Fly one closed-loop run.

    Returns a :class:`RunResult` whatever happens in flight: a run that diverges, reaches the
    ground, leaves the tables or breaches a funnel (rule ``"stop"``) ends with that status and
    keeps every sample it logged.
    """
    wall0 = time.perf_counter()
    aero = aero or aero_mod.load_aircraft()
    ratio = spec.dt_control_s / spec.dt_plant_s
    n_sub = round(ratio)
    if n_sub < 1 or abs(ratio - n_sub) > 1e-9:
        raise ValueError("dt_control_s must be an integer multiple of dt_plant_s")
    control, _ = CONTROLLERS[spec.controller]
    params, guidance = spec.params, spec.params.guidance
    env1, env2 = spec.envelopes
    design = ReducedModel(aero)                  # the model the controller is designed on
    plant = make_plant(spec, aero)
    tr0 = initial_trim(spec, plant, aero)
    plant.reset(tr0)
    gstate = initial_guidance_state(guidance, tr0.theta)
    u_prev = (tr0.delta_e, tr0.throttle)
    alpha_lo, alpha_hi = aero.alpha_range
    deg = 180.0 / math.pi
    dtc = spec.dt_control_s
    n_steps = round(spec.duration_s / dtc)
    events: list[Event] = [Event(e.t, "fault", f"{e.actuator}: {e.description}")
                           for e in fault_events(spec.faults) if e.t <= spec.duration_s]
    seen: set[str] = set()

    def once(key: str, t: float, kind: str, detail: str) -> None:
        if key not in seen:
            seen.add(key)
            events.append(Event(t, kind, detail))

    rows: list[tuple[float, ...]] = []
    status, message, k = OK, f"flew {spec.duration_s:g} s", 0
    for k in range(n_steps + 1):
        t, V, alpha, theta, q, h = plant.state()
        xi = xi_at(spec.morphing, t)
        if not all(math.isfinite(v) for v in (V, alpha, theta, q, h)):
            status, message = DIVERGED, f"non-finite state at t = {t:.3f} s"
            break
        if plant.height_agl() <= 0.0:
            status, message = GROUND, f"reached the ground at t = {t:.3f} s"
            break
        if not alpha_lo <= alpha <= alpha_hi:
            status, message = ALPHA_RANGE, (f"alpha {alpha * deg:.2f} deg left the tables "
                                            f"[{alpha_lo * deg:g}, {alpha_hi * deg:g}] at t = {t:.3f} s")
            break
        if not spec.V_min <= V <= spec.V_max:
            status, message = SPEED_RANGE, (f"V = {V:.2f} m/s left [{spec.V_min:g}, {spec.V_max:g}] "
                                            f"at t = {t:.3f} s")
            break
        if alpha > aero.linear_range_max(xi):
            once("stall", t, "alpha", f"alpha {alpha * deg:.2f} deg beyond the linear lift range")
        V_d, V_d_dot = speed_at(spec.speed, t)
        h_d, _ = altitude_at(spec.altitude, t)
        th_d, th_d_dot, th_d_ddot, gstate = guidance_step(guidance, gstate, h, h_d, dtc)
        x = (V, alpha, theta, q, h)
        sub = design.subsystems(x, xi, u_prev[0], u_prev[1])
        e1, e2 = theta - th_d, V - V_d
        cmd = control(params, Tracking(t, e1, q - th_d_dot, th_d_ddot, e2, V_d_dot), sub)
        d1, d2 = disturbance(spec.disturbance, t)
        u_e, u_t, sat_e, sat_t = apply_faults(spec.faults, spec.limits, t, cmd.delta_e, cmd.throttle)
        if sat_e:
            once("sat_e", t, "limit", "elevator reached its limit")
        if sat_t:
            once("sat_t", t, "limit", "throttle reached its limit")
        if k % spec.log_every == 0:
            rows.append((t, V, alpha * deg, theta * deg, q * deg, h, xi, V_d, h_d, th_d * deg,
                         e1 * deg, e2, env1.mu(t), env2.mu(t), cmd.s1, cmd.s2,
                         cmd.delta_e * deg, u_e * deg, cmd.throttle, u_t, cmd.eps1, cmd.eps2,
                         d1, d2))
        breach = [ch for ch, b in (("e1", cmd.breached1), ("e2", cmd.breached2)) if b]
        if breach:
            for ch in breach:
                once(f"breach_{ch}", t, "funnel_breach", f"{ch} reached its prescribed bound")
            if spec.breach_rule == "stop":
                status, message = FUNNEL_BREACH, f"{', '.join(breach)} reached the funnel at t = {t:.3f} s"
                break
        if k == n_steps:
            break
        for j in range(n_sub):
            tj = t + j * spec.dt_plant_s
            dj = (d1, d2) if j == 0 else disturbance(spec.disturbance, tj)
            plant.step(u_e, u_t, xi_at(spec.morphing, tj), dj[0], dj[1])
        u_prev = (cmd.delta_e, cmd.throttle)  # [choice] the command, not the (unknown) faulted input
    if status != OK:
        events.append(Event(t, "stop", message))
    series = {c: np.array(col) for c, col in zip(COLUMNS, zip(*rows))} if rows else \
        {c: np.empty(0) for c in COLUMNS}
    events.sort(key=lambda e: e.t)
    return RunResult(spec, status, message, tuple(events), series, k,
                     time.perf_counter() - wall0, tr0)
