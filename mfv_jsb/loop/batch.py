"""Many reduced-model runs advanced together: per-run parameters along one axis, streamed metrics.

    result = run_batch([spec] * 1000, scales={"CL": k_CL, "Cm": k_Cm})   # k_*: arrays (N,)

Every run is packed once into a row of one float64 array (``simulate.layout_of(spec).param_names``
names a row's entries, :data:`mfv_jsb.loop.simulate.PARAM_NAMES` those of SMC+PPC, so a Monte
Carlo or a tuner can also write values into ``params`` directly and call :func:`run_packed`).
Runs are grouped by layout (controller); each group is flown by its generated loop
(:mod:`mfv_jsb.loop.compose`), rows spread over the cores with numba's ``prange``, through the
same ``fly_reduced`` as :func:`mfv_jsb.loop.simulate.run` on the reduced plant, so a run of a
batch equals its single run bitwise; a small batch whose parallel loop is not compiled yet flies
its rows one after another through that ``fly_reduced`` (:func:`mfv_jsb.loop.tier.batch_in_parallel`). Runs that differ only in their gains share one trim. Instead of full logs a run returns its status, the first time of each once-only
event and metrics streamed over every control step (max/RMS errors, envelope fractions, input
and state ranges); decimated logs are optional (``log_every``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from mfv_jsb.loop import simulate as sim
from mfv_jsb.loop import tier
from mfv_jsb.loop.blocks import KEPT_STATE
from mfv_jsb.loop.chain import EVENTS
from mfv_jsb.loop.compiled_marks import mark_compiled
from mfv_jsb.loop.compose import loop_module, plugin_kernel
from mfv_jsb.loop.controller_guard import controller_fault
from mfv_jsb.loop.status import flown_status
from mfv_jsb.loop.metrics_stream import A_E1SQ, A_E2SQ, A_IN_BAND1, A_IN_BAND2, A_IN_MU1, \
    A_IN_MU2, A_N, ACC_FIELDS, init_acc
from mfv_jsb.plants.reduced import ReducedPlant
from mfv_jsb.vehicle import aero as aero_mod
from mfv_jsb.vehicle.model import SCALE_NAMES

#: Event times returned per run (NaN: never happened), from the run state.
EVENT_TIMES = tuple(e.name for e in EVENTS)


@dataclass(frozen=True)
class BatchResult:
    """Outcome of a batch; every array has the runs along axis 0.

    Attributes
    ----------
    specs
        The run descriptions.
    params
        The packed parameters, shape (N, widest layout); a row's names are
        ``simulate.layout_of(spec).param_names``, NaN past its end.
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
        Decimated series by column (every column of any run's layout), shape (N, rows), NaN
        past a run's last logged row (or for a column its run does not log); None unless
        ``log_every`` was given.
    wall_s
        Wall time of the batch (packing and trims included).
    faults
        Run index -> what its controller's step did wrong, for the runs that ended
        ``controller_error`` on the Python path (:mod:`mfv_jsb.loop.controller_guard`).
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
    faults: Mapping[int, str] = field(default_factory=dict)

    @property
    def ok(self) -> np.ndarray:
        """True for the runs that flew their whole duration without a funnel breach."""
        return self.status == sim.OK


def metrics_of(acc: np.ndarray) -> dict[str, np.ndarray]:
    """Metrics from the streamed sums (ACC_FIELDS rows): names as :func:`mfv_jsb.results.metrics.compute_metrics`.

    RMS values and fractions are over the control steps that logged a row (NaN for none).
    """
    n = acc[:, A_N]
    with np.errstate(invalid="ignore", divide="ignore"):
        out = {"samples": n.astype(int),
               "rms_e1_deg": np.sqrt(acc[:, A_E1SQ] / n),
               "rms_e2": np.sqrt(acc[:, A_E2SQ] / n),
               "frac_plotted_e1": acc[:, A_IN_MU1] / n,
               "frac_plotted_e2": acc[:, A_IN_MU2] / n,
               "frac_guaranteed_e1": acc[:, A_IN_BAND1] / n,
               "frac_guaranteed_e2": acc[:, A_IN_BAND2] / n}
    for i, name in enumerate(ACC_FIELDS):
        if name not in ("n", "sum_e1sq", "sum_e2sq") and not name.startswith("in_"):
            out[name] = np.where(np.isfinite(acc[:, i]), acc[:, i], math.nan)
    return out


def _padded(rows: Sequence[np.ndarray]) -> np.ndarray:
    """Rows of different lengths as one array, NaN past each row's end."""
    out = np.full((len(rows), max((r.size for r in rows), default=0)), math.nan)
    for i, r in enumerate(rows):
        out[i, :r.size] = r
    return out


def pack_batch(specs: Sequence[sim.RunSpec], scales: Mapping[str, object] | None = None,
               aero: aero_mod.AeroData | None = None):
    """(params (N, widest layout), states (N, widest run state)) of reduced-plant runs.

    ``scales`` maps :data:`mfv_jsb.vehicle.model.SCALE_NAMES` to a number or an array (N,): the plant's
    uncertainty factors per run (the controller's design model stays nominal), over the
    specs' own ``plant_scales``. Each run starts trimmed on its own plant; identical
    (spec, scales) pairs are packed and trimmed once, and runs that differ only in their gains
    share one trim.
    """
    aero = aero or aero_mod.load_aircraft()
    n = len(specs)
    scales = dict(scales or {})
    unknown = set(scales) - set(SCALE_NAMES)
    if unknown:
        raise ValueError(f"unknown scale(s) {sorted(unknown)}; valid: {', '.join(SCALE_NAMES)}")
    k = {name: np.broadcast_to(np.asarray(v, dtype=float), (n,)) for name, v in scales.items()}
    P, S = [], []
    done: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
    trims: dict[tuple, tuple] = {}
    for i, spec in enumerate(specs):
        if spec.plant != "reduced":
            raise ValueError(f"run {spec.name!r}: a batch flies the reduced plant only")
        run_scales = tuple(sorted({**spec.scales, **{name: float(v[i]) for name, v in k.items()}}.items()))
        key = (spec, run_scales)
        if key not in done:
            start = (sim.start_point(spec), run_scales, spec.dt_plant_s)
            if start not in trims:
                plant = ReducedPlant(spec.dt_plant_s, aero, scales=dict(run_scales))
                trims[start] = plant, sim.initial_trim(spec, plant, aero)
            plant, tr = trims[start]
            done[key] = sim.pack_run(spec, aero, plant.model), sim.initial_state(spec, tr, aero)
        p, s = done[key]
        P.append(p)
        S.append(s)
    return _padded(P), _padded(S)


def run_packed(specs: Sequence[sim.RunSpec], P: np.ndarray, S, log_every: int = 0,
               aero: aero_mod.AeroData | None = None, parallel: bool | None = None) -> BatchResult:
    """Fly packed runs (rows of ``P`` and ``S``, as :func:`pack_batch` makes them; ``S`` is updated).

    ``S`` may be an array or a list of rows. ``log_every`` > 0 keeps every ``log_every``-th
    control step of every run (it overrides the specs' own ``log_every``, for the log and the
    streamed metrics alike); 0 keeps no log and the metrics over each spec's own logged steps,
    as :func:`mfv_jsb.loop.simulate.run` would. Runs are flown in groups sharing a layout (one
    compiled loop each), a group's rows over numba's threads (``fly_batch``) or one after another
    through the single-run loop, bitwise the same: ``parallel`` None chooses
    (:func:`mfv_jsb.loop.tier.batch_in_parallel`: a small batch does not wait for the parallel
    loop's compile), True or False sets it.
    """
    wall0 = time.perf_counter()
    aero = aero or aero_mod.load_aircraft()
    n = len(specs)
    P = _padded(list(P)) if not isinstance(P, np.ndarray) else np.array(P, dtype=float)
    if log_every > 0:
        P[:, sim.LOG_EVERY] = log_every
    rows = int(P[:, sim.N_STEPS].max()) // log_every + 1 if log_every > 0 and n else 0
    layouts = [sim.layout_of(spec) for spec in specs]
    groups: dict = {}
    for i, layout in enumerate(layouts):
        groups.setdefault(layout, []).append(i)
    names = list(dict.fromkeys(c for layout in groups for c in layout.column_names))
    logs = {c: np.full((n, rows), math.nan) for c in names} if rows else None
    acc = init_acc(n)
    codes = np.zeros(n, dtype=np.int64)
    steps = np.zeros(n, dtype=np.int64)
    final = np.empty((n, len(KEPT_STATE)))
    event_times = {name: np.full(n, math.nan) for name in EVENT_TIMES}
    faults: dict[int, str] = {}
    for layout, idx in groups.items():
        w = layout.param_size
        # A run's state is its named entries and, after them, its blocks' tails (noise and wind
        # series, delay buffers: Block.tail), whose length the run sets; each row keeps all of it.
        sw = len(layout.state_names) if not any(b.tail for b in layout.blocks) else \
            max(len(S[i]) for i in idx)
        Pg = np.ascontiguousarray(P[idx, :w])
        Sg = np.ascontiguousarray(_padded([np.asarray(S[i], dtype=float)[:sw] for i in idx]))
        Lg = np.full((len(idx), len(layout.columns), rows), math.nan)
        Ag, Cg, Kg = acc[idx], codes[idx], steps[idx]
        module = loop_module(layout)
        kernel = plugin_kernel(layout)
        flown = False
        if module.COMPILED and (parallel if parallel is not None else tier.batch_in_parallel(
                layout, int(Pg[:, sim.N_STEPS].sum()), _threads())):
            # [choice] a plugin kernel's group keeps its start: a row that raises stops the whole
            # prange, so the group is flown again row by row (the same compiled fly_reduced)
            start = (Sg.copy(), Ag.copy()) if kernel is not None else None
            try:
                module.fly_batch(aero.packed, Pg, Sg, Lg, Ag, Cg, Kg)
                flown = True
                mark_compiled(layout, tier.BATCH)
            except Exception as raised:                # noqa: BLE001 - the controller's, else raised
                if controller_fault(raised, kernel) is None:
                    raise
                Sg[:], Ag[:], Lg[:], Cg[:], Kg[:] = start[0], start[1], math.nan, 0, 0
        if not flown:
            faults.update((idx[j], text) for j, text in
                          _fly_rows(module, kernel, layout, aero.packed, Pg, Sg, Lg, Ag, Cg, Kg).items())
        acc[idx], codes[idx], steps[idx] = Ag, Cg, Kg
        for j, i in enumerate(idx):
            n_i = min(sw, len(S[i]))
            S[i][:n_i] = Sg[j, :n_i]
        final[idx] = Sg[:, [layout.s(f"bus.{k}") for k in KEPT_STATE]]
        for name in EVENT_TIMES:
            event_times[name][idx] = Sg[:, layout.event_time(name)]
        if logs is not None:
            for c, name in enumerate(layout.column_names):
                logs[name][idx] = Lg[:, c, :]
    return BatchResult(
        specs=tuple(specs), params=P, status=np.array(
            [flown_status(sim.STATUSES[c], (event_times["breach_e1"][i], event_times["breach_e2"][i]))
             for i, c in enumerate(codes)], dtype=object),
        steps=steps, metrics=metrics_of(acc), event_times=event_times, final=final,
        logs=logs, wall_s=time.perf_counter() - wall0, faults=faults)


def _threads() -> int:
    """numba's threads in this process (what ``fly_batch``'s rows are spread over)."""
    import numba
    return numba.get_num_threads()


def _fly_rows(module, kernel, layout, A: np.ndarray, P: np.ndarray, S: np.ndarray, L: np.ndarray,
              acc: np.ndarray, codes: np.ndarray, steps: np.ndarray) -> dict[int, str]:
    """``fly_batch`` row by row (the Python path, a small batch whose parallel loop would not pay,
    or a plugin ``kernel``'s group that raised):
    a row whose controller faults ends ``controller_error`` there (its fault returned by row),
    the others fly on."""
    faults = {}
    t = layout.s("bus.t")
    for i in range(P.shape[0]):
        try:
            codes[i], steps[i] = module.fly_reduced(A, P[i], S[i], L[i], acc[i])
        except Exception as raised:                    # noqa: BLE001 - the controller's, else raised
            if (fault := controller_fault(raised, kernel)) is None:
                raise
            codes[i], steps[i] = sim.C_CONTROLLER, round(S[i, t] / P[i, sim.DT_CONTROL])
            faults[i] = str(fault)
    return faults


def run_batch(specs: Sequence[sim.RunSpec], scales: Mapping[str, object] | None = None,
              log_every: int = 0, aero: aero_mod.AeroData | None = None,
              parallel: bool | None = None) -> BatchResult:
    """Fly reduced-plant runs together (see the module docstring); ``scales`` as :func:`pack_batch`,
    ``parallel`` as :func:`run_packed`."""
    wall0 = time.perf_counter()
    aero = aero or aero_mod.load_aircraft()
    P, S = pack_batch(specs, scales, aero)
    result = run_packed(specs, P, S, log_every, aero, parallel)
    return BatchResult(**{**result.__dict__, "wall_s": time.perf_counter() - wall0})
