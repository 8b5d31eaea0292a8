"""The closed loop: one plant-agnostic path from a run description to a :class:`RunResult`.

Each control step (zero-order hold over ``dt_control``, an integer multiple of ``dt_plant``)::

    x = plant.state()                                  # SI, radians
    stop if non-finite, at the ground, alpha outside the tables, speed outside its envelope
    theta_d, theta_d', theta_d'' = guidance(h, h_d)    # Eq. 16 + command filter
    v = controller(Tracking, Subsystems)               # f1 g1 f2 g2 from the reduced model at x
    u = faults(t, v) -> actuator limits                # Eqs. 7-8, limits after the fault
    log; plant.step(u, xi(t), d(t)) for each plant step of the control step

The exogenous signals (xi, d1, d2) are evaluated at every plant step; only the controller is
sampled. The run description holds no run state: a run is a pure function of it. Each part of
the step is a block (:mod:`mfv_jsb.loop.chain`); the packed layout, the run state and the
columns are derived from their declarations and the loop is generated from them
(:mod:`mfv_jsb.loop.compose`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Any, Literal, NamedTuple

import numpy as np

from mfv_jsb import jit
from mfv_jsb.control.interface import Controller
from mfv_jsb.control.registry import is_plugin, resolve
from mfv_jsb.control.ppc import PerformanceEnvelope
from mfv_jsb.loop.blocks import Layout
from mfv_jsb.loop.chain import COLUMNS as CHAIN_COLUMNS, HEADER, RunContext, layout_for
from mfv_jsb.loop.compose import loop_module, plain_lists, plugin_kernel
from mfv_jsb.loop.jsbsim_loop import fly_jsbsim
from mfv_jsb.loop.compiled_marks import mark_compiled
from mfv_jsb.loop.status import (ALPHA_RANGE, BREACHED, CODES, DIVERGED, FUNNEL_BREACH,  # noqa: F401
                                 GROUND, OK, SPEED_RANGE, STATUSES, flown_status)              # re-exported
from mfv_jsb.loop.status import CONTROLLER_ERROR  # noqa: F401 - re-exported
from mfv_jsb.loop.controller_guard import controller_fault
from mfv_jsb.results.breaches import breach_message
from mfv_jsb.mission.disturbances import Disturbance
from mfv_jsb.control.lateral import LateralParams
from mfv_jsb.mission.faults import ActuatorLimits, FaultSet, fault_events
from mfv_jsb.mission.morph_faults import MorphingFault
from mfv_jsb.mission.morphing import MorphingSchedule, xi_at
from mfv_jsb.mission.references import AltitudeProfile, SpeedReference, altitude_at, speed_at
from mfv_jsb.vehicle import aero as aero_mod
from mfv_jsb.vehicle import model as model_mod
from mfv_jsb.vehicle.model import ReducedModel, Trim, TrimError
from mfv_jsb.realism.blocks import wanted
from mfv_jsb.realism.config import Realism

C_OK, C_DIVERGED, C_GROUND, C_ALPHA, C_SPEED, C_BREACH = (
    CODES[s] for s in (OK, DIVERGED, GROUND, ALPHA_RANGE, SPEED_RANGE, FUNNEL_BREACH))
C_CONTROLLER = CODES[CONTROLLER_ERROR]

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
        A registered controller name (``"smc_ppc"``, ``"smc"``, ``"smc_rl"``, entry points of
        ``mfv_jsb.controllers``) or an import path ``module:Class`` (:mod:`mfv_jsb.control.registry`).
    params
        The controller's parameter set (carries its altitude guidance in ``.guidance``).
    envelopes
        The (attitude [deg], velocity [m/s]) envelopes logged as mu1, mu2 and judged by the
        metrics. For SMC+PPC they are its own; the baselines are judged against the study's.
    breach_rule
        What a funnel breach does: ``"stop"`` ends the run with status ``funnel_breach``;
        ``"saturate"`` keeps flying with the transform evaluated at the clamped error
        (:func:`mfv_jsb.control.ppc.transform`) and records the breach as an event.
    plant_scales
        Uncertainty factors of the plant's aerodynamic terms as ``(name, factor)`` pairs,
        names from :data:`mfv_jsb.vehicle.model.SCALE_NAMES` (default: none, the nominal aircraft).
        Both plants honour them; the controller's design model stays nominal.
    V0_offset, h0_offset
        Offsets (m/s, m) of the initial trim from the references' initial speed and altitude
        (default 0: the run starts on its references).
    search_path
        Folders made importable before ``controller`` is resolved (a scenario naming its
        controller by import path ``module:Class``: the scenario file's folder). Not compared:
        where a module was found is not part of what the run is.
    realism
        Actuator, engine, sensor, turbulence, gust, mass and span effects (default: ideal, the
        paper's plant; :mod:`mfv_jsb.realism`). Present in the chain only where a run asks for it.
    seed
        Seed of the run's randomness (sensor noise, turbulence): the study's ``seed``, a
        campaign sample's seed.
    morphing_fault
        A fault of one half's morphing actuator (:mod:`mfv_jsb.mission.morph_faults`); None
        (default): both halves follow the schedule. A run with one is asymmetric (JSBSim only).
    lateral
        The lateral-directional law (:mod:`mfv_jsb.control.lateral`) or None (ailerons and
        rudder at 0). Present in the chain only when set or when the run is asymmetric
        (:attr:`lateral_axes`); a symmetric run without it flies the paper's chain.
    lateral_frames
        The frames of the JSBSim plant's lateral-directional data
        (:data:`mfv_jsb.vehicle.aerogen.LATERAL_FRAMES`): ``"nelson"`` (default) or ``"legacy"``.
        The reduced model has no lateral states and ignores it.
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
    plant_scales: tuple[tuple[str, float], ...] = ()
    V0_offset: float = 0.0
    h0_offset: float = 0.0
    search_path: tuple[str, ...] = field(default=(), compare=False)
    realism: Realism = field(default_factory=Realism)
    seed: int = 0
    morphing_fault: MorphingFault | None = None
    lateral: LateralParams | None = None
    lateral_frames: Literal["nelson", "legacy"] = "nelson"

    def __post_init__(self) -> None:
        unknown = [name for name, _ in self.plant_scales if name not in model_mod.SCALE_NAMES]
        if unknown:
            raise ValueError(f"unknown plant scale(s) {unknown}; valid: {', '.join(model_mod.SCALE_NAMES)}")
        # One canonical form (SCALE_NAMES order, factors of 1 left out), so equal plants compare equal.
        given = dict(self.plant_scales)
        canonical = tuple((n, float(given[n])) for n in model_mod.SCALE_NAMES
                          if n in given and given[n] != 1.0)
        object.__setattr__(self, "plant_scales", canonical)

    @property
    def asymmetric(self) -> bool:
        """True when one half's span may differ from the other's (a morphing fault)."""
        return self.morphing_fault is not None

    @property
    def lateral_axes(self) -> str:
        """The lateral blocks of the chain (:func:`mfv_jsb.loop.chain.with_lateral`): ``""``
        none (symmetric, no lateral law), ``"control"`` the law, ``"free"`` surfaces at 0."""
        if self.lateral is not None:
            return "control"
        return "free" if self.asymmetric else ""

    @property
    def scales(self) -> dict[str, float]:
        """The plant's uncertainty factors as a mapping (empty: nominal)."""
        return dict(self.plant_scales)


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
        """True when the run flew its whole duration without a funnel breach."""
        return self.status == OK


def make_plant(spec: RunSpec, aero: aero_mod.AeroData):
    """The plant a spec asks for, at its plant step."""
    if spec.plant == "jsbsim":
        from mfv_jsb.plants.jsbsim import JSBSimPlant
        return JSBSimPlant(dt=spec.dt_plant_s, scales=spec.scales, realism=spec.realism, seed=spec.seed,
                           asymmetric=spec.asymmetric, lateral_frames=spec.lateral_frames)
    if spec.plant == "reduced":
        if spec.lateral_axes:
            raise ValueError("the reduced model is longitudinal: it cannot fly a lateral or asymmetric run")
        from mfv_jsb.plants.reduced import ReducedPlant
        return ReducedPlant(dt=spec.dt_plant_s, aero=aero, scales=spec.scales)
    raise ValueError(f"unknown plant {spec.plant!r}")


def start_point(spec: RunSpec) -> tuple[float, float, float]:
    """(V0 [m/s], h0 [m], xi0): the references' initial speed and altitude plus the spec's
    offsets, and xi(0) (paper Table 2 [choice])."""
    return (speed_at(spec.speed, 0.0)[0] + spec.V0_offset,
            altitude_at(spec.altitude, 0.0)[0] + spec.h0_offset, xi_at(spec.morphing, 0.0))


def initial_trim(spec: RunSpec, plant, aero: aero_mod.AeroData) -> Trim:
    """Level trim at the spec's :func:`start_point`."""
    V0, h0, xi0 = start_point(spec)
    if spec.plant == "jsbsim":
        from mfv_jsb.plants.jsbsim import trim
        return trim(V0, h0, xi0, scales=spec.scales, realism=spec.realism)
    return plant.model.trim(V0, h0, xi0)      # the plant's own model (gravity, uncertainty)


def start_problem(spec: RunSpec, aero: aero_mod.AeroData | None = None) -> str | None:
    """Why ``spec`` cannot start (no trim, or a start that already fails a stop check), or None.

    Checked before anything is flown or written, so that such a scenario is refused as bad input.
    """
    aero = aero or aero_mod.aircraft_data()   # parsed once per process
    V0, h0, _ = start_point(spec)
    if not spec.V_min <= V0 <= spec.V_max:
        return f"starts at V = {V0:g} m/s, outside its speed limits [{spec.V_min:g}, {spec.V_max:g}]"
    if h0 <= 0.0:
        return f"starts at h = {h0:g} m, at or below the ground"
    try:
        # JSBSim trims on its own FDM (memoised, so the run reuses it); no plant needed here.
        tr = initial_trim(spec, make_plant(spec, aero) if spec.plant == "reduced" else None, aero)
    except TrimError as exc:
        return f"no initial trim: {exc}"
    lo, hi = aero.alpha_range
    if not lo <= tr.alpha <= hi:
        return f"its trim alpha {math.degrees(tr.alpha):.2f} deg is outside the tables"
    return None


def controller_problem(spec: RunSpec, aero: aero_mod.AeroData | None = None) -> str | None:
    """What a plugin controller does wrong in a probe step at ``spec``'s trim point, or None.

    The run's first control step on the Python path (a 0 s run: the trim, each block once, no
    plant step), so the controller's outputs are checked for number, type and finiteness
    (:mod:`mfv_jsb.loop.controller_guard`) before anything flies. The package's own
    controllers are not probed.
    """
    if not is_plugin(controller_of(spec)):
        return None
    with jit.python_path():               # [choice] nothing compiled for a probe (validate on a cold cache)
        result = run(replace(spec, duration_s=0.0), aero, python=True)
    return result.message if result.status == CONTROLLER_ERROR else None


# ----------------------------------------------------------------------------- layout and packing
#
# A run is packed once, at its start, into one flat float64 array (the header, then each block's
# fields) and a run state (kept signals, block states, event times); both layouts are derived
# from the blocks' declarations (mfv_jsb.loop.chain, mfv_jsb.loop.blocks).

#: Time-series columns, in order (design.md contract first, then controller internals).
COLUMNS = tuple(c.name for c in CHAIN_COLUMNS)
N_COLUMNS = len(COLUMNS)
#: Header indices (the same in every layout).
(N_STEPS, N_SUB, DT_CONTROL, DT_PLANT, BREACH_STOP, LOG_EVERY,
 V_MIN, V_MAX, ALPHA_LO, ALPHA_HI) = range(len(HEADER))


def controller_of(spec: RunSpec) -> type[Controller]:
    """The controller declaration ``spec`` names (KeyError naming the valid names)."""
    return resolve(spec.controller, spec.search_path)


def layout_of(spec: RunSpec) -> Layout:
    """The layout of ``spec``'s packed parameters, run state and columns."""
    return layout_for(controller_of(spec), wanted(spec.realism, spec.plant), spec.lateral_axes)


#: Every entry of a packed SMC+PPC run, as "block.field" (header fields bare); any
#: controller's: ``layout_of(spec).param_names``.
PARAM_NAMES = layout_for(resolve("smc_ppc")).param_names
PARAM_SIZE = len(PARAM_NAMES)


def pack_run(spec: RunSpec, aero: aero_mod.AeroData, plant_model: ReducedModel | None = None
             ) -> np.ndarray:
    """The packed parameters of ``spec`` (see :func:`layout_of`).

    ``plant_model`` fills the plant block (the reduced plant's own model, with its gravity and
    uncertainty factors); default: the nominal model at the paper's g.
    """
    ratio = spec.dt_control_s / spec.dt_plant_s
    n_sub = round(ratio)
    if n_sub < 1 or abs(ratio - n_sub) > 1e-9:
        raise ValueError("dt_control_s must be an integer multiple of dt_plant_s")
    layout = layout_of(spec)
    alpha_lo, alpha_hi = aero.alpha_range
    header = (round(spec.duration_s / spec.dt_control_s), n_sub, spec.dt_control_s,
              spec.dt_plant_s, spec.breach_rule == "stop", spec.log_every, spec.V_min, spec.V_max,
              alpha_lo, alpha_hi)
    ctx = RunContext(spec, aero, plant_model or ReducedModel(aero), layout)
    values = list(header)
    for b in layout.blocks:
        part = tuple(float(v) for v in b.pack(ctx))
        if len(part) != len(b.fields):
            raise ValueError(f"block {b.name!r} packed {len(part)} values for {len(b.fields)} fields")
        values += part
    at = len(layout.state_names)
    for b in layout.blocks:                      # where each block's tail starts (Block.tail)
        if b.tail is not None:
            values[layout.p(f"{b.name}.tail")] = at
            at += len(b.tail(ctx))
    return np.array([float(v) for v in values])


def initial_state(spec: RunSpec, trim: Trim, aero: aero_mod.AeroData | None = None) -> np.ndarray:
    """The run state at the start of a run from its trim (state names: ``layout_of(spec)``).

    Kept signals start at the trim (state, and inputs as the previous command and applied
    input), other kept signals at 0, block states from their ``init``, event times NaN.
    """
    layout = layout_of(spec)
    s = np.zeros(len(layout.state_names))
    at_trim = {"t": 0.0, **dict(zip(("V", "alpha", "theta", "q", "h"), trim.state())),
               "de_cmd": trim.delta_e, "de": trim.delta_e,
               "throttle_cmd": trim.throttle, "throttle": trim.throttle}
    for name in layout.kept:
        s[layout.s(f"bus.{name}")] = at_trim.get(name, 0.0)
    ctx = RunContext(spec, aero, None, layout)
    for b in layout.blocks:
        if b.state:
            values = b.init(ctx, trim) if b.init else (0.0,) * len(b.state)
            o = layout.state_offset[b.name]
            s[o:o + len(b.state)] = values
    for e in layout.events:
        s[layout.s(f"event.t_{e.name}")] = s[layout.s(f"event.v_{e.name}")] = math.nan
    tails = [np.asarray(b.tail(ctx), dtype=float) for b in layout.blocks if b.tail]
    return np.concatenate([s, *tails]) if tails else s


# ----------------------------------------------------------------------------- the run

def _bus(s: np.ndarray, layout: Layout, name: str) -> float:
    return float(s[layout.s(f"bus.{name}")])


def stop_message(code: int, s: np.ndarray, spec: RunSpec, aero: aero_mod.AeroData,
                 fault: str | None = None) -> str:
    """The message of a run that ended with status code ``code`` in state ``s``; ``fault``: what
    a controller's step did wrong (:class:`~mfv_jsb.loop.controller_guard.ControllerFault`)."""
    layout = layout_of(spec)
    t, V, alpha = (_bus(s, layout, k) for k in ("t", "V", "alpha"))
    deg = 180.0 / math.pi
    if code == C_CONTROLLER:
        if fault is None:
            bad = [f"{o} = {v!r}" for o in ("de_cmd", "throttle_cmd")
                   if f"bus.{o}" in layout.state_names and not math.isfinite(v := _bus(s, layout, o))]
            fault = f"command {', '.join(bad) or 'not finite'} (a command must be a finite number)"
        return f"controller {spec.controller}: {fault} at t = {t:.3f} s"
    if code == C_OK:
        return (f"flew {spec.duration_s:g} s" + breach_message(
            {ch: float(s[layout.s(f"event.t_breach_{ch}")]) for ch in ("e1", "e2")}))
    if code == C_DIVERGED:
        return f"non-finite state at t = {t:.3f} s"
    if code == C_GROUND:
        return f"reached the ground at t = {t:.3f} s"
    if code == C_ALPHA:
        lo, hi = aero.alpha_range
        return (f"alpha {alpha * deg:.2f} deg left the tables [{lo * deg:g}, {hi * deg:g}] "
                f"at t = {t:.3f} s")
    if code == C_SPEED:
        return f"V = {V:.2f} m/s left [{spec.V_min:g}, {spec.V_max:g}] at t = {t:.3f} s"
    breach = ", ".join(ch for ch, b in (("e1", "breached1"), ("e2", "breached2"))
                       if _bus(s, layout, b))
    return f"{breach} reached the funnel at t = {t:.3f} s"


def run_events(spec: RunSpec, code: int, message: str, s: np.ndarray) -> tuple[Event, ...]:
    """Fault onsets, the once-only events recorded in ``s`` and the stop, sorted by time."""
    layout = layout_of(spec)
    events = [Event(e.t, "fault", f"{e.actuator}: {e.description}")
              for e in fault_events(spec.faults) if e.t <= spec.duration_s]
    mf = spec.morphing_fault
    if mf is not None and mf.t_onset <= spec.duration_s:
        events.append(Event(mf.t_onset, "fault", f"morphing: {mf.describe()}"))
    for e in layout.events:
        t = s[layout.s(f"event.t_{e.name}")]
        if not math.isnan(t):
            events.append(Event(float(t), e.kind, e.describe(float(s[layout.s(f"event.v_{e.name}")]))))
    if code != C_OK:
        events.append(Event(_bus(s, layout, "t"), "stop", message))
    events.sort(key=lambda e: e.t)
    return tuple(events)


def run(spec: RunSpec, aero: aero_mod.AeroData | None = None, python: bool = False) -> RunResult:
    """Fly one closed-loop run.

    Returns a :class:`RunResult` whatever happens in flight: a run that diverges, reaches the
    ground, leaves the tables or breaches a funnel (rule ``"stop"``) ends with that status and
    keeps every sample it logged. The compiled loop flies it when every block has a compiled
    kernel; otherwise (or with ``python``) the Python loop (:mod:`mfv_jsb.loop.compose`).
    """
    wall0 = time.perf_counter()
    aero = aero or aero_mod.aircraft_data()
    layout = layout_of(spec)                       # an unknown controller fails here, as KeyError
    loop = loop_module(layout, python)
    plant = make_plant(spec, aero)
    p = pack_run(spec, aero, plant.model if spec.plant == "reduced" else None)
    tr0 = initial_trim(spec, plant, aero)
    plant.reset(tr0)
    s = initial_state(spec, tr0, aero)
    n_steps, n_sub = int(p[N_STEPS]), int(p[N_SUB])
    log = np.empty((len(layout.columns), n_steps // spec.log_every + 1))   # a row per column
    A, pf, sf = aero.packed, p, s
    if plain_lists(layout):                        # the package's own kernels on the Python path
        A, pf, sf = A.tolist(), p.tolist(), s.tolist()
    fault = None
    pose: dict[str, np.ndarray] = {}
    try:
        if spec.plant == "reduced":                # the whole loop in the kernel
            code, k = loop.fly_reduced(A, pf, sf, log, np.empty(0))
        else:
            code, k, pose = fly_jsbsim(loop, spec, plant, layout, A, pf, sf, log, n_steps, n_sub)
    except Exception as raised:                    # noqa: BLE001 - the controller's, else raised
        # the Python path's plugin step, or a compiled plugin kernel that raised (controller_guard)
        if (exc := controller_fault(raised, plugin_kernel(layout))) is None:
            raise
        s[:] = sf
        code, k, fault = C_CONTROLLER, round(_bus(s, layout, "t") / spec.dt_control_s), str(exc)
        pose = getattr(exc, "pose", {})
    s[:] = sf
    if loop.COMPILED:                              # the cache holds its kernels now
        mark_compiled(layout, spec.plant)
    message = stop_message(code, s, spec, aero, fault)
    breaches = {ch: float(s[layout.s(f"event.t_breach_{ch}")]) for ch in ("e1", "e2")}
    status = flown_status(STATUSES[code], breaches.values())
    rows = int(s[layout.s("rows")])
    series = {c: log[i, :rows] for i, c in enumerate(layout.column_names)}
    series.update(pose)                            # JSBSim: the pose after the chain's columns
    return RunResult(spec, status, message, run_events(spec, code, message, s), series,
                     k, time.perf_counter() - wall0, tr0)
