"""Many reduced-model runs advanced together: per-run parameters along one axis, streamed metrics.

    result = run_batch([spec] * 1000, scales={"CL": k_CL, "Cm": k_Cm})   # k_*: arrays (N,)

Every run is packed once into a row of one (N, PARAM_SIZE) float64 array
(:data:`mfv_jsb.loop.simulate.PARAM_NAMES` names its columns, so a Monte Carlo can also write
sampled values into ``params`` directly and call :func:`run_packed`). One compiled loop flies
all rows, spread over the cores with numba's ``prange``; each run goes through the same kernel
as :func:`mfv_jsb.loop.simulate.run` on the reduced plant, so a run of a batch equals its single run
bitwise. Instead of full logs a run returns its status, the first time of each once-only
event and metrics streamed over every control step (max/RMS errors, envelope fractions, input
and state ranges); decimated logs are optional (``log_every``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from mfv_jsb.vehicle import aero as aero_mod
from mfv_jsb.loop import simulate as sim
from mfv_jsb.results.breaches import flown_status
from mfv_jsb.control.guidance import initial_guidance_state
from mfv_jsb.jit import kernel, prange
from mfv_jsb.vehicle.model import SCALE_NAMES
from mfv_jsb.plants.reduced import ReducedPlant

#: Event times returned per run (NaN: never happened), from the run state.
EVENT_TIMES = {"stall": sim.S_T_STALL, "sat_e": sim.S_T_SAT_E, "sat_t": sim.S_T_SAT_T,
               "breach_e1": sim.S_T_BREACH1, "breach_e2": sim.S_T_BREACH2}


@dataclass(frozen=True)
class BatchResult:
    """Outcome of a batch; every array has the runs along axis 0.

    Attributes
    ----------
    specs
        The run descriptions.
    params
        The packed parameters, shape (N, PARAM_SIZE).
    status
        Run statuses (:data:`mfv_jsb.loop.simulate.STATUSES`), shape (N,).
    steps
        Index of the last control step flown, shape (N,).
    metrics
        Streamed metrics by name (:func:`metrics_of`), each shape (N,).
    event_times
        First time of each once-only event (:data:`EVENT_TIMES`), NaN if it never happened.
    final
        (t, V, alpha, theta, q, h) at the last control step, shape (N, 6).
    logs
        Decimated series by column (:data:`mfv_jsb.loop.simulate.COLUMNS`), shape (N, rows),
        NaN past a run's last logged row; None unless ``log_every`` was given.
    wall_s
        Wall time of the batch (packing and trims included).
    """

    specs: tuple[sim.RunSpec, ...]
    params: np.ndarray
    status: np.ndarray
    steps: np.ndarray
    metrics: dict[str, np.ndarray]
    event_times: dict[str, np.ndarray]
    final: np.ndarray
    logs: dict[str, np.ndarray] | None
    wall_s: float

    @property
    def ok(self) -> np.ndarray:
        """True for the runs that flew their whole duration without a funnel breach."""
        return self.status == sim.OK


@kernel(parallel=True)
def fly_batch(A, P, S, logs, acc, codes, steps):
    """:func:`mfv_jsb.loop.simulate.fly_reduced` for every row of ``P``, the rows spread over the cores."""
    for i in prange(P.shape[0]):
        codes[i], steps[i] = sim.fly_reduced(A, P[i], S[i], logs[i], acc[i])


def metrics_of(acc: np.ndarray) -> dict[str, np.ndarray]:
    """Metrics from the streamed sums (ACC_FIELDS rows): names as :func:`mfv_jsb.results.metrics.compute_metrics`.

    RMS values and fractions are over the control steps that logged a row (NaN for none).
    """
    n = acc[:, sim.A_N]
    with np.errstate(invalid="ignore", divide="ignore"):
        out = {"samples": n.astype(int),
               "rms_e1_deg": np.sqrt(acc[:, sim.A_E1SQ] / n),
               "rms_e2": np.sqrt(acc[:, sim.A_E2SQ] / n),
               "frac_plotted_e1": acc[:, sim.A_IN_MU1] / n,
               "frac_plotted_e2": acc[:, sim.A_IN_MU2] / n,
               "frac_guaranteed_e1": acc[:, sim.A_IN_BAND1] / n,
               "frac_guaranteed_e2": acc[:, sim.A_IN_BAND2] / n}
    for i, name in enumerate(sim.ACC_FIELDS):
        if name not in ("n", "sum_e1sq", "sum_e2sq") and not name.startswith("in_"):
            out[name] = np.where(np.isfinite(acc[:, i]), acc[:, i], math.nan)
    return out


def pack_batch(specs: Sequence[sim.RunSpec], scales: Mapping[str, object] | None = None,
               aero: aero_mod.AeroData | None = None):
    """(params (N, PARAM_SIZE), states (N, len(STATE_FIELDS))) of reduced-plant runs.

    ``scales`` maps :data:`mfv_jsb.vehicle.model.SCALE_NAMES` to a number or an array (N,): the plant's
    uncertainty factors per run (the controller's design model stays nominal), over the
    specs' own ``plant_scales``. Each run starts
    trimmed on its own plant; identical (spec, scales) pairs are packed and trimmed once.
    """
    aero = aero or aero_mod.load_aircraft()
    n = len(specs)
    scales = dict(scales or {})
    unknown = set(scales) - set(SCALE_NAMES)
    if unknown:
        raise ValueError(f"unknown scale(s) {sorted(unknown)}; valid: {', '.join(SCALE_NAMES)}")
    k = {name: np.broadcast_to(np.asarray(v, dtype=float), (n,)) for name, v in scales.items()}
    P = np.empty((n, sim.PARAM_SIZE))
    S = np.empty((n, len(sim.STATE_FIELDS)))
    done: dict[tuple, int] = {}
    for i, spec in enumerate(specs):
        if spec.plant != "reduced":
            raise ValueError(f"run {spec.name!r}: a batch flies the reduced plant only")
        run_scales = {**spec.scales, **{name: float(v[i]) for name, v in k.items()}}
        key = (spec, tuple(sorted(run_scales.items())))
        j = done.get(key)
        if j is None:
            plant = ReducedPlant(spec.dt_plant_s, aero, scales=run_scales)
            P[i] = sim.pack_run(spec, aero, plant.model)
            tr = sim.initial_trim(spec, plant, aero)
            S[i] = sim.initial_state(tr, initial_guidance_state(spec.params.guidance, tr.theta))
            done[key] = i
        else:
            P[i], S[i] = P[j], S[j]
    return P, S


def run_packed(specs: Sequence[sim.RunSpec], P: np.ndarray, S: np.ndarray, log_every: int = 0,
               aero: aero_mod.AeroData | None = None) -> BatchResult:
    """Fly packed runs (rows of ``P`` and ``S``, as :func:`pack_batch` makes them; ``S`` is updated).

    ``log_every`` > 0 keeps every ``log_every``-th control step of every run (it overrides the
    specs' own ``log_every``, for the log and the streamed metrics alike); 0 keeps no log and the
    metrics over each spec's own logged steps, as :func:`mfv_jsb.loop.simulate.run` would.
    """
    wall0 = time.perf_counter()
    aero = aero or aero_mod.load_aircraft()
    n = P.shape[0]
    P = np.ascontiguousarray(P, dtype=float)
    if log_every > 0:
        P[:, sim.LOG_EVERY] = log_every
        rows = int(P[:, sim.N_STEPS].max()) // log_every + 1
    else:
        rows = 0
    logs = np.full((n, rows, sim.N_COLUMNS), math.nan)
    acc = sim.init_acc(n)
    codes = np.zeros(n, dtype=np.int64)
    steps = np.zeros(n, dtype=np.int64)
    fly_batch(aero.packed, P, S, logs, acc, codes, steps)
    final = S[:, [sim.S_T, sim.S_V, sim.S_ALPHA, sim.S_THETA, sim.S_Q, sim.S_H]].copy()
    return BatchResult(
        specs=tuple(specs), params=P, status=np.array(
            [flown_status(sim.STATUSES[c], S[i, [sim.S_T_BREACH1, sim.S_T_BREACH2]])
             for i, c in enumerate(codes)], dtype=object),
        steps=steps, metrics=metrics_of(acc),
        event_times={name: S[:, i].copy() for name, i in EVENT_TIMES.items()}, final=final,
        logs={c: logs[:, :, i] for i, c in enumerate(sim.COLUMNS)} if rows else None,
        wall_s=time.perf_counter() - wall0)


def run_batch(specs: Sequence[sim.RunSpec], scales: Mapping[str, object] | None = None,
              log_every: int = 0, aero: aero_mod.AeroData | None = None) -> BatchResult:
    """Fly reduced-plant runs together (see the module docstring); ``scales`` as :func:`pack_batch`."""
    wall0 = time.perf_counter()
    aero = aero or aero_mod.load_aircraft()
    P, S = pack_batch(specs, scales, aero)
    result = run_packed(specs, P, S, log_every, aero)
    return BatchResult(**{**result.__dict__, "wall_s": time.perf_counter() - wall0})
