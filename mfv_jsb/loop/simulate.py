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

from mfv_jsb.vehicle import aero as aero_mod
from mfv_jsb.mission import disturbances as disturbances_mod
from mfv_jsb.mission import faults as faults_mod
from mfv_jsb.vehicle import model as model_mod
from mfv_jsb.mission import morphing as morphing_mod
from mfv_jsb.mission import references as references_mod
from mfv_jsb.results.metrics import H_ERR_LATE_T_S
from mfv_jsb.vehicle.aero import linear_range_max_kernel
from mfv_jsb.control import CONTROLLERS, smc, smc_ppc, smc_rl
from mfv_jsb.control import guidance as guidance_mod
from mfv_jsb.control.guidance import GuidanceState, guidance_kernel, initial_guidance_state
from mfv_jsb.control.ppc import (DELTA_HI, DELTA_LO, ENVELOPE_FIELDS, KAPPA, MU0, MU_INF,
                                 PerformanceEnvelope, mu_derivs_kernel)
from mfv_jsb.mission.disturbances import Disturbance, disturbance_kernel
from mfv_jsb.mission.faults import ActuatorLimits, FaultSet, fault_events
from mfv_jsb.jit import kernel
from mfv_jsb.vehicle.model import ReducedModel, Trim, TrimError, subsystems_kernel
from mfv_jsb.mission.morphing import MorphingSchedule, xi_at, xi_kernel
from mfv_jsb.plants.reduced import rk4_kernel
from mfv_jsb.realism.config import Realism
from mfv_jsb.mission.references import (AltitudeProfile, SpeedReference, altitude_at, altitude_kernel,
                                speed_at, speed_kernel)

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
    plant_scales
        Uncertainty factors of the plant's aerodynamic terms as ``(name, factor)`` pairs,
        names from :data:`mfv_jsb.vehicle.model.SCALE_NAMES` (default: none, the nominal aircraft).
        Both plants honour them; the controller's design model stays nominal.
    V0_offset, h0_offset
        Offsets (m/s, m) of the initial trim from the references' initial speed and altitude
        (default 0: the run starts on its references).
    realism
        Actuator, engine, sensor, turbulence, gust, mass and span effects (default: ideal, the
        paper's plant; :mod:`mfv_jsb.realism`). Not yet flown by the loop (issue 12 wiring).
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
    realism: Realism = field(default_factory=Realism)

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
        """True when the run flew its whole duration."""
        return self.status == OK


def make_plant(spec: RunSpec, aero: aero_mod.AeroData):
    """The plant a spec asks for, at its plant step."""
    if spec.plant == "jsbsim":
        from mfv_jsb.plants.jsbsim import JSBSimPlant
        return JSBSimPlant(dt=spec.dt_plant_s, scales=spec.scales)
    if spec.plant == "reduced":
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
        return trim(V0, h0, xi0, scales=spec.scales)
    return plant.model.trim(V0, h0, xi0)      # the plant's own model (gravity, uncertainty)


def start_problem(spec: RunSpec, aero: aero_mod.AeroData | None = None) -> str | None:
    """Why ``spec`` cannot start (no trim, or a start that already fails a stop check), or None.

    Checked before anything is flown or written, so that such a scenario is refused as bad input.
    """
    aero = aero or aero_mod.load_aircraft()
    V0, h0, _ = start_point(spec)
    if not spec.V_min <= V0 <= spec.V_max:
        return f"starts at V = {V0:g} m/s, outside its speed limits [{spec.V_min:g}, {spec.V_max:g}]"
    if h0 <= 0.0:
        return f"starts at h = {h0:g} m, at or below the ground"
    try:
        tr = initial_trim(spec, make_plant(spec, aero), aero)
    except TrimError as exc:
        return f"no initial trim: {exc}"
    lo, hi = aero.alpha_range
    if not lo <= tr.alpha <= hi:
        return f"its trim alpha {math.degrees(tr.alpha):.2f} deg is outside the tables"
    return None


# ----------------------------------------------------------------------------- parameter layout
#
# A run is packed once, at its start, into one flat float64 array: a header, then the blocks of
# the modules that own them (each module's FIELDS). The kernels read ``p[BLOCK + FIELD]``.

#: Controller laws by integer id (the composed kernel dispatches on it).
LAW_SMC_PPC, LAW_REACHING = 0, 1
_LAWS = {"smc_ppc": (LAW_SMC_PPC, smc_ppc.pack), "smc": (LAW_REACHING, smc.pack),
         "smc_rl": (LAW_REACHING, smc_rl.pack)}
HEADER_FIELDS = ("law", "n_steps", "n_sub", "dt_control", "dt_plant", "breach_stop", "log_every",
                 "V_min", "V_max", "alpha_lo", "alpha_hi")
(LAW, N_STEPS, N_SUB, DT_CONTROL, DT_PLANT, BREACH_STOP, LOG_EVERY,
 V_MIN, V_MAX, ALPHA_LO, ALPHA_HI) = range(len(HEADER_FIELDS))
_CTRL_SIZE = max(len(smc_ppc.FIELDS), len(smc.FIELDS))
_BLOCKS = (("design", model_mod.MODEL_FIELDS), ("plant", model_mod.MODEL_FIELDS),
           ("controller", tuple(f"c{i}" for i in range(_CTRL_SIZE))),
           ("guidance", guidance_mod.FIELDS), ("faults", faults_mod.FIELDS),
           ("disturbance", disturbances_mod.FIELDS), ("morphing", morphing_mod.FIELDS),
           ("references", references_mod.FIELDS), ("env1", ENVELOPE_FIELDS), ("env2", ENVELOPE_FIELDS))
_STARTS = [len(HEADER_FIELDS)]
for _, _fields in _BLOCKS:
    _STARTS.append(_STARTS[-1] + len(_fields))
DESIGN, PLANT, CTRL, GUIDANCE, FAULTS, DIST, MORPH, REFS, ENV1, ENV2, PARAM_SIZE = _STARTS
#: Every entry of a packed run, as "block.field" (header fields bare): ``PARAM_NAMES.index(name)``.
PARAM_NAMES = HEADER_FIELDS + tuple(f"{b}.{f}" for b, fields in _BLOCKS for f in fields)

#: Per-run state the kernels update in place: guidance, the previous command, rows logged, the
#: first time of each once-only event (NaN: not yet), the state at the last control step, the
#: last breach flags, then the row being logged.
STATE_FIELDS = ("integral", "theta_c", "theta_c_dot", "de_prev", "thr_prev", "rows",
                "t_stall", "alpha_stall", "t_sat_e", "t_sat_t", "t_breach1", "t_breach2",
                "t", "V", "alpha", "theta", "q", "h", "breached1", "breached2") + COLUMNS
(S_INTEGRAL, S_THETA_C, S_THETA_C_DOT, S_DE_PREV, S_THR_PREV, S_ROWS,
 S_T_STALL, S_ALPHA_STALL, S_T_SAT_E, S_T_SAT_T, S_T_BREACH1, S_T_BREACH2,
 S_T, S_V, S_ALPHA, S_THETA, S_Q, S_H, S_B1, S_B2) = range(len(STATE_FIELDS) - len(COLUMNS))
S_ROW = len(STATE_FIELDS) - len(COLUMNS)
N_COLUMNS = len(COLUMNS)
#: Status codes of the kernels, indexing STATUSES.
STATUSES = (OK, DIVERGED, GROUND, ALPHA_RANGE, SPEED_RANGE, FUNNEL_BREACH)
C_OK, C_DIVERGED, C_GROUND, C_ALPHA, C_SPEED, C_BREACH = range(len(STATUSES))


def pack_run(spec: RunSpec, aero: aero_mod.AeroData, plant_model: ReducedModel | None = None
             ) -> np.ndarray:
    """The packed parameters of ``spec`` (see PARAM_NAMES).

    ``plant_model`` fills the plant block (the reduced plant's own model, with its gravity and
    uncertainty factors); default: the nominal model at the paper's g.
    """
    ratio = spec.dt_control_s / spec.dt_plant_s
    n_sub = round(ratio)
    if n_sub < 1 or abs(ratio - n_sub) > 1e-9:
        raise ValueError("dt_control_s must be an integer multiple of dt_plant_s")
    if spec.controller not in CONTROLLERS:
        raise KeyError(f"unknown controller {spec.controller!r}; valid: {', '.join(sorted(CONTROLLERS))}")
    law_id, pack_law = _LAWS[spec.controller]
    ctrl = pack_law(spec.params)
    env1, env2 = spec.envelopes
    alpha_lo, alpha_hi = aero.alpha_range
    header = (law_id, round(spec.duration_s / spec.dt_control_s), n_sub, spec.dt_control_s,
              spec.dt_plant_s, spec.breach_rule == "stop", spec.log_every, spec.V_min, spec.V_max,
              alpha_lo, alpha_hi)
    plant_block = (plant_model or ReducedModel(aero)).params
    parts = (header, model_mod.model_block(aero), plant_block,
             (*ctrl, *[0.0] * (_CTRL_SIZE - len(ctrl))),
             guidance_mod.pack(spec.params.guidance, spec.dt_control_s),
             faults_mod.pack(spec.faults, spec.limits), disturbances_mod.pack(spec.disturbance),
             morphing_mod.pack(spec.morphing), references_mod.pack(spec.speed, spec.altitude),
             env1.pack(), env2.pack())
    p = np.array([float(v) for part in parts for v in part])
    assert p.size == PARAM_SIZE
    return p


def initial_state(trim: Trim, guidance_state: GuidanceState) -> np.ndarray:
    """The STATE_FIELDS array at the start of a run from its trim."""
    s = np.full(len(STATE_FIELDS), math.nan)
    s[S_INTEGRAL] = guidance_state.integral
    s[S_THETA_C] = guidance_state.theta_c
    s[S_THETA_C_DOT] = guidance_state.theta_c_dot
    s[S_DE_PREV], s[S_THR_PREV], s[S_ROWS] = trim.delta_e, trim.throttle, 0.0
    s[S_T], s[S_V], s[S_ALPHA], s[S_THETA], s[S_Q], s[S_H] = (0.0, *trim.state())
    return s


# ----------------------------------------------------------------------------- kernels

_DEG = 180.0 / math.pi


@kernel
def control_step(A, p, s, log, k, t, V, alpha, theta, q, h, agl):
    """One control step of the closed loop (module docstring) for the run packed in ``p``.

    Updates the run state ``s`` (guidance, previous command, first event times, the row) and
    writes row ``s[S_ROWS]`` of ``log`` when step ``k`` is logged. Returns (status code,
    elevator, throttle, xi, d1, d2): the inputs to hold over the first plant step.
    """
    s[S_T], s[S_V], s[S_ALPHA], s[S_THETA], s[S_Q], s[S_H] = t, V, alpha, theta, q, h
    xi = xi_kernel(p, MORPH, t)
    if not (math.isfinite(V) and math.isfinite(alpha) and math.isfinite(theta)
            and math.isfinite(q) and math.isfinite(h)):
        return C_DIVERGED, 0.0, 0.0, xi, 0.0, 0.0
    if agl <= 0.0:
        return C_GROUND, 0.0, 0.0, xi, 0.0, 0.0
    if not p[ALPHA_LO] <= alpha <= p[ALPHA_HI]:
        return C_ALPHA, 0.0, 0.0, xi, 0.0, 0.0
    if not p[V_MIN] <= V <= p[V_MAX]:
        return C_SPEED, 0.0, 0.0, xi, 0.0, 0.0
    if alpha > linear_range_max_kernel(A, xi) and math.isnan(s[S_T_STALL]):
        s[S_T_STALL], s[S_ALPHA_STALL] = t, alpha
    V_d, V_d_dot = speed_kernel(p, REFS, t)
    h_d, _ = altitude_kernel(p, REFS, t)
    th_d, th_d_dot, th_d_ddot, s[S_INTEGRAL], s[S_THETA_C], s[S_THETA_C_DOT] = guidance_kernel(
        p, GUIDANCE, s[S_INTEGRAL], s[S_THETA_C], s[S_THETA_C_DOT], h, h_d, p[DT_CONTROL])
    f1, g1, f2, g2 = subsystems_kernel(A, p, DESIGN, V, alpha, theta, q, h, xi,
                                       s[S_DE_PREV], s[S_THR_PREV])
    e1, e2 = theta - th_d, V - V_d
    if p[LAW] == LAW_SMC_PPC:
        de_cmd, thr_cmd, s1, s2, eps1, eps2, b1, b2 = smc_ppc.law(
            p, CTRL, t, e1, q - th_d_dot, th_d_ddot, e2, V_d_dot, f1, g1, f2, g2)
    else:
        de_cmd, thr_cmd, s1, s2, eps1, eps2, b1, b2 = smc.law(
            p, CTRL, t, e1, q - th_d_dot, th_d_ddot, e2, V_d_dot, f1, g1, f2, g2)
    d1, d2 = disturbance_kernel(p, DIST, t)
    u_e, u_t, sat_e, sat_t = faults_mod.apply_faults_kernel(p, FAULTS, t, de_cmd, thr_cmd)
    if sat_e and math.isnan(s[S_T_SAT_E]):
        s[S_T_SAT_E] = t
    if sat_t and math.isnan(s[S_T_SAT_T]):
        s[S_T_SAT_T] = t
    if b1 and math.isnan(s[S_T_BREACH1]):
        s[S_T_BREACH1] = t
    if b2 and math.isnan(s[S_T_BREACH2]):
        s[S_T_BREACH2] = t
    s[S_B1], s[S_B2] = b1, b2
    s[S_DE_PREV], s[S_THR_PREV] = de_cmd, thr_cmd  # [choice] the command, not the faulted input
    r = S_ROW   # the row, in COLUMNS order
    s[r], s[r + 1], s[r + 2], s[r + 3], s[r + 4], s[r + 5] = (
        t, V, alpha * _DEG, theta * _DEG, q * _DEG, h)
    s[r + 6], s[r + 7], s[r + 8], s[r + 9], s[r + 10], s[r + 11] = (
        xi, V_d, h_d, th_d * _DEG, e1 * _DEG, e2)
    s[r + 12] = mu_derivs_kernel(p[ENV1 + MU0], p[ENV1 + MU_INF], p[ENV1 + KAPPA], t)[0]
    s[r + 13] = mu_derivs_kernel(p[ENV2 + MU0], p[ENV2 + MU_INF], p[ENV2 + KAPPA], t)[0]
    s[r + 14], s[r + 15], s[r + 16], s[r + 17], s[r + 18], s[r + 19] = (
        s1, s2, de_cmd * _DEG, u_e * _DEG, thr_cmd, u_t)
    s[r + 20], s[r + 21], s[r + 22], s[r + 23] = eps1, eps2, d1, d2
    row = int(s[S_ROWS])
    if row < log.shape[0] and k % int(p[LOG_EVERY]) == 0:
        for c in range(N_COLUMNS):
            log[row, c] = s[r + c]
        s[S_ROWS] = row + 1
    if (b1 or b2) and p[BREACH_STOP] != 0.0:
        return C_BREACH, u_e, u_t, xi, d1, d2
    return C_OK, u_e, u_t, xi, d1, d2


@kernel
def exogenous(p, t):
    """(xi, d1, d2) at time t: the signals evaluated at every plant step."""
    d1, d2 = disturbance_kernel(p, DIST, t)
    return xi_kernel(p, MORPH, t), d1, d2


@kernel
def fly_reduced(A, p, s, log, acc):
    """A whole run on the reduced plant (RK4 of the plant block ``p[PLANT:]``), from ``s``.

    ``acc`` (empty, or ACC_FIELDS long) accumulates the streamed metrics of every logged control
    step (every ``log_every``-th), the samples :func:`mfv_jsb.results.metrics.compute_metrics` sees.
    Returns (status code, last step index).
    """
    n_steps, n_sub, dt = int(p[N_STEPS]), int(p[N_SUB]), p[DT_PLANT]
    t0, V, alpha, theta, q, h = s[S_T], s[S_V], s[S_ALPHA], s[S_THETA], s[S_Q], s[S_H]
    k = 0
    for k in range(n_steps + 1):
        t = t0 + k * p[DT_CONTROL]    # from the step count: no drift, onsets exactly on time
        code, u_e, u_t, xi, d1, d2 = control_step(A, p, s, log, k, t, V, alpha, theta, q, h, h)
        if acc.size > 0 and (code == C_OK or code == C_BREACH) and k % int(p[LOG_EVERY]) == 0:
            accumulate(p, s, acc)          # the logged steps, as compute_metrics sees them
        if code != C_OK:
            return code, k
        if k == n_steps:
            break
        for j in range(n_sub):
            if j > 0:
                xi, d1, d2 = exogenous(p, t + j * dt)
            V, alpha, theta, q, h = rk4_kernel(A, p, PLANT, dt, V, alpha, theta, q, h, u_e, u_t,
                                               xi, d1, d2)
    return C_OK, k


#: Streamed metrics of a run (over every control step that logged a row): sums, extremes and
#: counts; :func:`mfv_jsb.loop.batch.metrics_of` turns them into RMS values and fractions.
ACC_FIELDS = ("n", "sum_e1sq", "sum_e2sq", "max_abs_e1_deg", "max_abs_e2", "in_mu1", "in_mu2",
              "in_band1", "in_band2", "de_min_deg", "de_max_deg", "throttle_min", "throttle_max",
              "alpha_min_deg", "alpha_max_deg", "q_min_dps", "q_max_dps", "max_abs_h_err",
              "max_abs_h_err_after_70s")
(A_N, A_E1SQ, A_E2SQ, A_MAX_E1, A_MAX_E2, A_IN_MU1, A_IN_MU2, A_IN_BAND1, A_IN_BAND2,
 A_DE_MIN, A_DE_MAX, A_THR_MIN, A_THR_MAX, A_ALPHA_MIN, A_ALPHA_MAX, A_Q_MIN, A_Q_MAX,
 A_H_ERR, A_H_ERR_LATE) = range(len(ACC_FIELDS))
_C = {name: S_ROW + i for i, name in enumerate(COLUMNS)}
_R_T, _R_E1, _R_E2, _R_MU1, _R_MU2 = _C["t"], _C["e1_deg"], _C["e2"], _C["mu1_deg"], _C["mu2"]
_R_DE, _R_THR, _R_ALPHA, _R_Q, _R_H, _R_HD = (_C["de_deg"], _C["throttle"], _C["alpha_deg"],
                                               _C["q_dps"], _C["h"], _C["h_d"])


@kernel
def accumulate(p, s, acc):
    """Add the row in ``s`` to the streamed metrics ``acc`` (ACC_FIELDS; start from init_acc)."""
    e1, e2, mu1, mu2 = s[_R_E1], s[_R_E2], s[_R_MU1], s[_R_MU2]
    acc[A_N] += 1.0
    acc[A_E1SQ] += e1 * e1
    acc[A_E2SQ] += e2 * e2
    acc[A_MAX_E1] = max(acc[A_MAX_E1], abs(e1))
    acc[A_MAX_E2] = max(acc[A_MAX_E2], abs(e2))
    acc[A_IN_MU1] += abs(e1) <= mu1
    acc[A_IN_MU2] += abs(e2) <= mu2
    acc[A_IN_BAND1] += -p[ENV1 + DELTA_LO] * mu1 < e1 < p[ENV1 + DELTA_HI] * mu1
    acc[A_IN_BAND2] += -p[ENV2 + DELTA_LO] * mu2 < e2 < p[ENV2 + DELTA_HI] * mu2
    for lo, hi, c in ((A_DE_MIN, A_DE_MAX, _R_DE), (A_THR_MIN, A_THR_MAX, _R_THR),
                      (A_ALPHA_MIN, A_ALPHA_MAX, _R_ALPHA), (A_Q_MIN, A_Q_MAX, _R_Q)):
        acc[lo] = min(acc[lo], s[c])
        acc[hi] = max(acc[hi], s[c])
    h_err = abs(s[_R_H] - s[_R_HD])
    acc[A_H_ERR] = max(acc[A_H_ERR], h_err)
    if s[_R_T] >= H_ERR_LATE_T_S:
        acc[A_H_ERR_LATE] = max(acc[A_H_ERR_LATE], h_err)


def init_acc(n_runs: int) -> np.ndarray:
    """Empty streamed metrics for ``n_runs`` runs, shape (n_runs, len(ACC_FIELDS))."""
    acc = np.zeros((n_runs, len(ACC_FIELDS)))
    acc[:, [A_DE_MIN, A_THR_MIN, A_ALPHA_MIN, A_Q_MIN]] = math.inf
    # Maxima start at -inf, so a run with no sample reports NaN (None), not 0.
    acc[:, [A_MAX_E1, A_MAX_E2, A_DE_MAX, A_THR_MAX, A_ALPHA_MAX, A_Q_MAX, A_H_ERR,
            A_H_ERR_LATE]] = -math.inf
    return acc


# ----------------------------------------------------------------------------- the run

def stop_message(code: int, s: np.ndarray, spec: RunSpec, aero: aero_mod.AeroData) -> str:
    """The message of a run that ended with status code ``code`` in state ``s``."""
    t, V, alpha = s[S_T], s[S_V], s[S_ALPHA]
    deg = 180.0 / math.pi
    if code == C_OK:
        return f"flew {spec.duration_s:g} s"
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
    breach = ", ".join(ch for ch, i in (("e1", S_B1), ("e2", S_B2)) if s[i])
    return f"{breach} reached the funnel at t = {t:.3f} s"


def run_events(spec: RunSpec, code: int, message: str, s: np.ndarray) -> tuple[Event, ...]:
    """Fault onsets, the once-only events recorded in ``s`` and the stop, sorted by time."""
    events = [Event(e.t, "fault", f"{e.actuator}: {e.description}")
              for e in fault_events(spec.faults) if e.t <= spec.duration_s]
    once = ((S_T_STALL, "alpha", f"alpha {math.degrees(s[S_ALPHA_STALL]):.2f} deg beyond the "
                                 "linear lift range"),
            (S_T_SAT_E, "limit", "elevator reached its limit"),
            (S_T_SAT_T, "limit", "throttle reached its limit"),
            (S_T_BREACH1, "funnel_breach", "e1 reached its prescribed bound"),
            (S_T_BREACH2, "funnel_breach", "e2 reached its prescribed bound"))
    events += [Event(float(s[i]), kind, detail) for i, kind, detail in once if not math.isnan(s[i])]
    if code != C_OK:
        events.append(Event(float(s[S_T]), "stop", message))
    events.sort(key=lambda e: e.t)
    return tuple(events)


def run(spec: RunSpec, aero: aero_mod.AeroData | None = None) -> RunResult:
    """Fly one closed-loop run.

    Returns a :class:`RunResult` whatever happens in flight: a run that diverges, reaches the
    ground, leaves the tables or breaches a funnel (rule ``"stop"``) ends with that status and
    keeps every sample it logged.
    """
    wall0 = time.perf_counter()
    aero = aero or aero_mod.load_aircraft()
    CONTROLLERS[spec.controller]                   # an unknown name fails here, as KeyError
    plant = make_plant(spec, aero)
    p = pack_run(spec, aero, plant.model if spec.plant == "reduced" else None)
    tr0 = initial_trim(spec, plant, aero)
    plant.reset(tr0)
    s = initial_state(tr0, initial_guidance_state(spec.params.guidance, tr0.theta))
    n_steps, n_sub, dtp = int(p[N_STEPS]), int(p[N_SUB]), spec.dt_plant_s
    log = np.empty((n_steps // spec.log_every + 1, N_COLUMNS))
    A = aero.packed
    if spec.plant == "reduced":                    # the whole loop in the kernel
        code, k = fly_reduced(A, p, s, log, np.empty(0))
    else:
        step, state, agl, advance = control_step, plant.state, plant.height_agl, plant.step
        code, k = C_OK, 0
        dtc = spec.dt_control_s
        for k in range(n_steps + 1):
            _, V, alpha, theta, q, h = state()
            t = k * dtc                    # from the step count, not JSBSim's summed clock
            code, u_e, u_t, xi, d1, d2 = step(A, p, s, log, k, t, V, alpha, theta, q, h, agl())
            if code or k == n_steps:
                break
            advance(u_e, u_t, xi, d1, d2)
            for j in range(1, n_sub):
                advance(u_e, u_t, *exogenous(p, t + j * dtp))
    message = stop_message(code, s, spec, aero)
    rows = log[: int(s[S_ROWS])].T.copy()
    series = {c: rows[i] for i, c in enumerate(COLUMNS)}
    return RunResult(spec, STATUSES[code], message, run_events(spec, code, message, s), series,
                     k, time.perf_counter() - wall0, tr0)
