"""Controller tuning on the batched reduced model, checked on held-out samples and on JSBSim.

    tuning = load_tuning("scenarios/tune-smc-ppc-strict.yaml")
    outcome = tune(tuning, Path("runs"), workers=2)          # runs/<name>/tune.json, tuned.yaml, ...

Each generation, CMA-ES proposes ``population`` candidate gain sets on the unit cube of the
gains (:class:`~mfv_jsb.studies.tune_spec.Gain`); every candidate flies every training sample of
every training case: one campaign whose arms are (candidate, case), flown by the campaign
runner's tasks (:func:`mfv_jsb.campaign.runner.fly_task`: on the reduced plant one batch a
task) on local processes or a Dask cluster. The objective of a candidate is the weighted sum of
its terms (:data:`~mfv_jsb.studies.tune_spec.TERMS`) over its rows.

[choice] CMA-ES (the ``cma`` package) rather than scipy's differential evolution: ask/tell hands
one generation to the batch at a time. Its normal draws come from a numpy ``Generator`` seeded
by the file's seed (cma's default is numpy's global RNG), so the optimizer is a pure function of
(tuning, the objectives told): ``state.json`` records every generation's candidates and
objectives as plain numbers, and ``--resume`` rebuilds the optimizer by replaying them into a
fresh strategy with the same seed, checking that each replayed generation asks for exactly the
recorded candidates and that the final mean and step size equal the recorded ones. No code is
read from the folder (no pickle): a damaged, edited, foreign or missing state is one line.

Reproducible: a run equals itself bitwise whatever the batch it is in, the draws depend only on
(seed, sample, parameter), and the objective is a sum in a fixed order, so the same file gives
the same gains whatever the worker count; after every generation ``state.json`` is replaced
atomically, and ``--resume`` continues from the last completed generation exactly.

Output folder ``OUT/<name>/``: ``tune.json`` (``baseline`` and ``best`` {gains, objective,
terms}, ``history`` per generation), ``tuned.yaml`` (a preset file a scenario loads with
``preset: path/to/tuned.yaml``), ``convergence.png``, ``summary.md`` (baseline vs tuned on
the held-out samples, reduced plant and a JSBSim subset), ``state.json`` and verbatim copies of
the tuning and scenario files (``--resume`` checks them). The folder is claimed like a study's or
a campaign's (:func:`mfv_jsb.results.outdir.claim`: marker, lock, ``complete.json`` written last).
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from concurrent.futures import Executor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from matplotlib.ticker import MaxNLocator

from mfv_jsb.campaign.runner import CampaignError, Task, fly_task, make_executor, threads_per_worker
from mfv_jsb.campaign.spec import Campaign
from mfv_jsb.campaign.summary import wilson
from mfv_jsb.loop.simulate import RunSpec
from mfv_jsb.results.forked import cores
from mfv_jsb.results.outdir import LOCK, MARKER, claim, write_complete
from mfv_jsb.results.plots import markdown_figure, new_figure, write_figure
from mfv_jsb.results.report import atomic_write_text, markdown_table, to_json
from mfv_jsb.control.registry import resolve
from mfv_jsb.studies.scenario import Study, dump_gains
from mfv_jsb.studies.tune_spec import TERMS, Tuning, check_generations, gain_of, with_gains

STATE, RECORD, PRESET, FIGURE, SUMMARY = "state.json", "tune.json", "tuned.yaml", "convergence.png", "summary.md"
TUNING_COPY, SCENARIO_COPY = "tune.yaml", "scenario.yaml"
#: The pickled state of earlier versions: never read (a pickle runs code), only recognised.
LEGACY_STATE = "state.pkl"
#: ``state.json``'s format name.
STATE_FORMAT = "mfv-jsb tune state 1"
#: Largest ``state.json`` read (10 000 generations of 1000 candidates in 20 gains is ~4 GB: a
#: [choice] cap well above any tuning the work cap lets fly, below what fits in memory).
MAX_STATE_BYTES = 1_000_000_000
#: Objective of a term no run could measure (every row failed to start).
UNMEASURED = 1e6


class TuneError(CampaignError):
    """A tuning that cannot start or continue (one line; exit code 2)."""


# --------------------------------------------------------------------------- candidates

def gains_at(tuning: Tuning, u: Sequence[float]) -> dict[str, float]:
    """The gains at unit-cube point ``u``."""
    return {g.path: g.value(x) for g, x in zip(tuning.gains, u)}


def start_gains(tuning: Tuning) -> dict[str, float]:
    """The searched gains' start values."""
    return {g.path: gain_of(tuning.start, g.path) for g in tuning.gains}


def arms(tuning: Tuning, candidates: Sequence[Mapping[str, float]], tags: Sequence[str],
         plant: str | None = None) -> tuple[RunSpec, ...]:
    """Every training case flown with every candidate's gains, named ``<tag>.<case>``."""
    return tuple(replace(spec, name=f"{tag}.{spec.name}", params=with_gains(tuning.start, gains),
                         plant=plant or spec.plant)
                 for gains, tag in zip(candidates, tags) for spec in tuning.runs)


@dataclass(frozen=True)
class Score:
    """A candidate's objective and its terms (each a mean over its rows)."""

    objective: float
    terms: dict[str, float]


def score(tuning: Tuning, rows: Sequence[Mapping[str, Any]], specs: Mapping[str, RunSpec]) -> Score:
    """The objective of one candidate from its campaign rows (``specs`` by arm)."""
    terms = {}
    for name, _ in tuning.objective:
        values = [v for v in (TERMS[name].value(r, specs[r["arm"]]) for r in rows) if math.isfinite(v)]
        terms[name] = math.fsum(values) / len(values) if values else UNMEASURED
    return Score(math.fsum(w * terms[k] for k, w in tuning.objective), terms)


# --------------------------------------------------------------------------- flying

@dataclass(frozen=True)
class Workers:
    """Where tasks fly: an executor (local processes, Dask) or, with None, this process."""

    executor: Executor | None
    slots: int
    threads: int

    def rows(self, campaign: Campaign, samples: Sequence[int]) -> list[dict[str, Any]]:
        """Campaign rows of ``samples`` (every arm), in task order."""
        jsbsim = any(r.plant == "jsbsim" for r in campaign.study.runs)
        size = 1 if jsbsim else max(1, math.ceil(len(samples) / (2 * self.slots)))
        tasks = [Task(campaign, tuple(samples[k:k + size]), self.threads)
                 for k in range(0, len(samples), size)]
        if self.executor is None:
            done = [fly_task(t) for t in tasks]
        else:
            done = [f.result() for f in [self.executor.submit(fly_task, t) for t in tasks]]
        return [r for rs in done for r in rs]


@contextmanager
def open_workers(workers: int | None, scheduler: str | None) -> Iterator[Workers]:
    """:class:`Workers` for ``--workers`` / ``--scheduler``; one worker flies in this process.

    [choice] ``workers=1`` uses no pool: one batch in this process, with every numba thread.
    """
    n = workers or cores()
    if not scheduler and n == 1:
        yield Workers(None, 1, 0)
        return
    executor, slots, close = make_executor(n, scheduler)
    try:
        yield Workers(executor, slots, 1 if scheduler else threads_per_worker(slots))
    finally:
        close()


def evaluate(tuning: Tuning, pool: Workers, candidates: Sequence[Mapping[str, float]]) -> list[Score]:
    """Each candidate's score on the training samples (one campaign: candidates x cases arms)."""
    tags = [f"c{j:04d}" for j in range(len(candidates))]
    study = Study(tuning.training.name, tuning.description, arms(tuning, candidates, tags))
    campaign = replace(tuning.training, study=study)
    rows = pool.rows(campaign, range(campaign.samples))
    specs = {s.name: s for s in study.runs}
    return [score(tuning, [r for r in rows if r["arm"].split(".", 1)[0] == tag], specs) for tag in tags]


# --------------------------------------------------------------------------- the optimizer

class StandardNormal:
    """cma's ``randn`` option from a seeded numpy Generator (so the optimizer replays exactly)."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(0x7E57,)))

    def __call__(self, *shape: int) -> np.ndarray:
        return self.rng.standard_normal(shape)


def _strategy(tuning: Tuning, x0: Sequence[float]):
    import cma

    opts = {"seed": math.nan, "randn": StandardNormal(tuning.seed), "bounds": [0.0, 1.0],
            "popsize": tuning.optimizer.population, "verbose": -9, "maxiter": 10 ** 9,
            "tolflatfitness": 10 ** 9}    # [choice] a flat generation is data, not a reason to stop
    return cma.CMAEvolutionStrategy(list(x0), tuning.optimizer.sigma0, opts)


@dataclass
class State:
    """Everything a tuning needs to continue: the optimizer, generations done, records.

    ``told`` holds each completed generation as plain numbers: its candidates ``x`` (unit
    cube), their objectives ``f`` and the terms of its best candidate (``state.json``).
    """

    es: Any
    generation: int
    baseline: dict[str, Any]
    best: dict[str, Any]
    history: list[dict[str, Any]]
    told: list[dict[str, Any]]


def _record(gains: Mapping[str, float], s: Score) -> dict[str, Any]:
    return {"gains": dict(gains), "objective": s.objective, "terms": s.terms}


def _sources(tuning: Tuning) -> dict[str, str]:
    return {TUNING_COPY: tuning.source.read_text(encoding="utf-8"),
            SCENARIO_COPY: tuning.scenario.read_text(encoding="utf-8")}


def _x0(tuning: Tuning) -> list[float]:
    start = start_gains(tuning)
    return [g.unit(start[g.path]) for g in tuning.gains]


def _new_state(tuning: Tuning, baseline: dict[str, Any]) -> State:
    return State(_strategy(tuning, _x0(tuning)), 0, baseline, baseline, [], [])


def advance(tuning: Tuning, state: State, X: Sequence[Sequence[float]], f: Sequence[float],
            terms: Mapping[str, float]) -> None:
    """Tell the optimizer one generation (candidates ``X``, objectives ``f``, the terms of its
    best) and update the records: the one step both a tuning and its replay take."""
    state.es.tell(X, list(f))
    j = min(range(len(f)), key=lambda i: f[i])
    if f[j] < state.best["objective"]:
        state.best = {"gains": gains_at(tuning, X[j]), "objective": f[j], "terms": dict(terms)}
    state.generation += 1
    state.history.append({"generation": state.generation, "best": f[j], "median": float(np.median(f)),
                          "best_so_far": state.best["objective"], "sigma": float(state.es.sigma)})
    state.told.append({"x": [[float(v) for v in x] for x in X], "f": [float(v) for v in f],
                       "terms": dict(terms)})


def _digest(body: Mapping[str, Any]) -> str:
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode("utf-8")).hexdigest()


def _save(d: Path, tuning: Tuning, state: State) -> None:
    body = {"format": STATE_FORMAT, "tune": tuning.name, "baseline": state.baseline, "told": state.told,
            "mean": [float(v) for v in state.es.mean], "sigma": float(state.es.sigma)}
    atomic_write_text(d / STATE, json.dumps({**body, "sha256": _digest(body)}, sort_keys=True))


class _Bad(Exception):
    """Internal: why a state file cannot be replayed."""


def _numbers(value: Any, n: int | None, what: str) -> list[float]:
    if not isinstance(value, list) or (n is not None and len(value) != n) or \
            any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
        raise _Bad(f"{what} is not a list of {n if n is not None else 'some'} numbers")
    return [float(v) for v in value]


def _terms(tuning: Tuning, value: Any, what: str) -> dict[str, float]:
    names = [k for k, _ in tuning.objective]
    if not isinstance(value, dict) or sorted(value) != sorted(names):
        raise _Bad(f"{what} does not hold the objective's terms {', '.join(names)}")
    return dict(zip(names, _numbers([value[k] for k in names], len(names), what)))


def replay(tuning: Tuning, data: Any) -> State:
    """The state a ``state.json`` body records, rebuilt by replaying its generations.

    Raises
    ------
    _Bad
        The body is not this tuning's, or does not replay to the recorded optimizer.
    """
    if not isinstance(data, dict) or data.get("format") != STATE_FORMAT:
        raise _Bad(f"not a tuning state (format {STATE_FORMAT!r} expected)")
    if data.get("tune") != tuning.name:
        raise _Bad(f"the state of another tuning ({str(data.get('tune'))[:40]!r})")
    base = data.get("baseline")
    if not isinstance(base, dict) or base.get("gains") != start_gains(tuning):
        raise _Bad("its baseline gains are not this tuning's start")
    baseline = {"gains": start_gains(tuning), "objective": _numbers([base.get("objective")], 1, "baseline")[0],
                "terms": _terms(tuning, base.get("terms"), "the baseline")}
    told = data.get("told")
    if not isinstance(told, list):
        raise _Bad("no list of generations")
    state = _new_state(tuning, baseline)
    pop, n = tuning.optimizer.population, len(tuning.gains)
    for g, record in enumerate(told, 1):
        if not isinstance(record, dict):
            raise _Bad(f"generation {g} is not a record")
        X = state.es.ask()
        asked = [[float(v) for v in x] for x in X]
        stored = record.get("x")
        if not isinstance(stored, list) or len(stored) != pop or \
                [_numbers(x, n, f"generation {g}'s candidate") for x in stored] != asked:
            raise _Bad(f"generation {g} does not replay: the optimizer asks for other candidates than "
                       "the ones recorded")
        advance(tuning, state, X, _numbers(record.get("f"), pop, f"generation {g}'s objectives"),
                _terms(tuning, record.get("terms"), f"generation {g}'s best terms"))
    if _numbers(data.get("mean"), n, "the mean") != [float(v) for v in state.es.mean] or \
            _numbers([data.get("sigma")], 1, "sigma")[0] != float(state.es.sigma):
        raise _Bad("the replayed optimizer's mean and step size differ from the recorded ones")
    return state


def read_state(tuning: Tuning, d: Path) -> State:
    """The state of the tuning in ``d``, rebuilt from its ``state.json`` (module docstring).

    Raises
    ------
    TuneError
        One line: the file is missing, unreadable, damaged (its sha256 does not match its
        content), another tuning's, or does not replay exactly.
    """
    path = d / STATE
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_STATE_BYTES + 1)
        if len(raw) > MAX_STATE_BYTES:
            raise _Bad(f"larger than {MAX_STATE_BYTES:,} bytes")
        try:
            data = json.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, ValueError, RecursionError) as exc:
            raise _Bad(f"not JSON ({type(exc).__name__}: {str(exc)[:80]}); empty or truncated?") from None
        if not isinstance(data, dict) or "sha256" not in data:
            raise _Bad("no sha256 of its content")
        body = {k: v for k, v in data.items() if k != "sha256"}
        if _digest(body) != data["sha256"]:
            raise _Bad("its sha256 does not match its content (damaged or edited)")
        return replay(tuning, body)
    except OSError as exc:
        raise TuneError(f"{path}: cannot read the tuning state ({exc.strerror or exc}); choose another "
                        "--out or start again") from None
    except _Bad as exc:
        raise TuneError(f"{path}: cannot resume from it: {exc}; choose another --out or start again") from None


def _load_state(tuning: Tuning, d: Path, resume: bool) -> State | None:
    """The state to continue from (None: start), after the folder's checks (module docstring)."""
    if (d / LEGACY_STATE).exists() and not (d / STATE).exists():
        raise TuneError(f"{d} holds a tuning state of an earlier version ({LEGACY_STATE}, a pickle: never "
                        "read, it could run code); start the tuning again in another --out")
    if not (d / STATE).exists():
        if resume and d.exists() and {p.name for p in d.iterdir()} - {MARKER, LOCK}:
            raise TuneError(f"{d} has no {STATE} to resume from; choose another --out")
        return None
    if not resume:
        raise TuneError(f"{d} already holds a tuning; pass --resume to continue it, or choose another --out")
    if any(not (d / n).is_file() or (d / n).read_text(encoding="utf-8") != t for n, t in _sources(tuning).items()):
        raise TuneError(f"{d} holds a different tuning (tuning or scenario file changed); choose another --out")
    return read_state(tuning, d)


def optimize(tuning: Tuning, d: Path, pool: Workers, generations: int, resume: bool,
             progress: Callable[[int, int, float], None] | None = None) -> State:
    """Run (or continue) the search to ``generations`` completed generations; the final state."""
    state = _load_state(tuning, d, resume)
    if state is None:
        for name, text in _sources(tuning).items():
            atomic_write_text(d / name, text)
        start = start_gains(tuning)
        state = _new_state(tuning, _record(start, evaluate(tuning, pool, [start])[0]))
        _save(d, tuning, state)
    while state.generation < generations and not state.es.stop():
        X = state.es.ask()
        scores = evaluate(tuning, pool, [gains_at(tuning, x) for x in X])
        j = min(range(len(scores)), key=lambda i: scores[i].objective)
        advance(tuning, state, X, [s.objective for s in scores], scores[j].terms)
        _save(d, tuning, state)
        write_record(tuning, d, state)
        if progress:
            progress(state.generation, generations, state.best["objective"])
    return state


# --------------------------------------------------------------------------- validation

def validate(tuning: Tuning, pool: Workers, best: Mapping[str, float]) -> dict[str, Any]:
    """Baseline vs tuned on the held-out samples: reduced plant, and the first few on JSBSim.

    Returns ``{plant: {"samples": n, "arms": {"baseline"|"tuned": {case: stats}}}}`` with stats
    ``{rows, ok, compliant: {both, e1, e2}: {k, n, rate, ci95}, outside_time, <metric>_p95}`` (p95 of
    max_abs_e1_deg, max_abs_e2, max_abs_h_err over the runs that flew their whole duration).
    """
    out = {}
    for plant, n in (("reduced", tuning.validation.samples), ("jsbsim", tuning.jsbsim_samples)):
        if n == 0:
            continue
        specs = arms(tuning, [start_gains(tuning), best], ("baseline", "tuned"), plant)
        campaign = replace(tuning.validation, study=Study(tuning.validation.name, "", specs))
        rows = pool.rows(campaign, range(n))
        by_arm = {s.name: s for s in specs}
        result: dict[str, dict[str, Any]] = {"baseline": {}, "tuned": {}}
        for s in specs:
            tag, case = s.name.split(".", 1)
            result[tag][case] = _stats([r for r in rows if r["arm"] == s.name], by_arm)
        for tag in result:
            result[tag]["all cases"] = _stats([r for r in rows if r["arm"].startswith(tag + ".")], by_arm)
        out[plant] = {"samples": n, "arms": result}
    return out


def _stats(rows: Sequence[Mapping[str, Any]], specs: Mapping[str, RunSpec]) -> dict[str, Any]:
    def rate(chans: tuple[str, ...]) -> dict[str, Any]:
        k = sum(r["status"] == "ok" and all(r[f"frac_plotted_{c}"] == 1.0 for c in chans) for r in rows)
        return {"k": k, "n": len(rows), "rate": k / len(rows) if rows else math.nan, "ci95": wilson(k, len(rows))}

    ok = [r for r in rows if r["status"] == "ok"]
    p95 = {m: float(np.percentile([r[m] for r in ok], 95)) if ok else math.nan
           for m in ("max_abs_e1_deg", "max_abs_e2", "max_abs_h_err")}
    return {"rows": len(rows), "ok": len(ok),
            "compliant": {"both": rate(("e1", "e2")), "e1": rate(("e1",)), "e2": rate(("e2",))},
            "outside_time": math.fsum(TERMS["outside_time"].value(r, specs[r["arm"]]) for r in rows)
            / max(1, len(rows)),
            **{f"{m}_p95": v for m, v in p95.items()}}


# --------------------------------------------------------------------------- outputs

def write_record(tuning: Tuning, d: Path, state: State, validation: Mapping[str, Any] | None = None) -> Path:
    """tune.json: the tuning's name, generations, baseline, best, history (and validation)."""
    record = {"tune": tuning.name, "controller": tuning.controller, "preset": tuning.preset,
              "seed": tuning.seed, "generations": state.generation,
              "population": tuning.optimizer.population, "objective": dict(tuning.objective),
              "baseline": state.baseline, "best": state.best, "history": state.history}
    if validation is not None:
        record["validation"] = validation
    return atomic_write_text(d / RECORD, to_json(record))


def preset_file(tuning: Tuning, best: Mapping[str, float]) -> str:
    """tuned.yaml: a preset file (controller, base, gains complete) a scenario loads by path."""
    presets = resolve(tuning.controller, tuning.search_path).presets
    base = tuning.preset if tuning.preset in presets else next(iter(presets))
    data = {"controller": tuning.controller, "base": base,
            "description": f"tuned by mfv-jsb tune {tuning.name} from {tuning.preset}",
            "gains": dump_gains(tuning.controller, with_gains(tuning.start, best))}
    head = (f"# Written by `mfv-jsb tune` ({tuning.name}). Load it in a scenario with\n"
            f"#   preset: <path to this file>      (relative to the scenario file)\n")
    return head + yaml.safe_dump(data, sort_keys=False)


def convergence_figure(tuning: Tuning, state: State, path: Path) -> Path:
    """Objective per generation: the generation's best and median, the best so far, the baseline."""
    fig = new_figure(7.0, 3.6)
    ax = fig.subplots()
    g = [h["generation"] for h in state.history]
    ax.plot(g, [h["best"] for h in state.history], "o", ms=3, label="generation best")
    ax.plot(g, [h["median"] for h in state.history], ".", color="0.6", label="generation median")
    ax.step([0, *g], [state.baseline["objective"], *[h["best_so_far"] for h in state.history]],
            where="post", label="best so far")
    ax.axhline(state.baseline["objective"], color="k", ls="--", lw=0.8, label="baseline (start, generation 0)")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    values = [h["median"] for h in state.history] + [state.baseline["objective"]]
    if values and min(values) > 0 and max(values) > 20 * min(values):
        ax.set_yscale("log")
    ax.set_xlabel("generation")
    ax.set_ylabel("objective J (lower is better)")
    ax.set_title(f"{tuning.name}: CMA-ES, population {tuning.optimizer.population}", fontsize=10)
    ax.legend(fontsize=8)
    return write_figure(fig, path).png   # with its PDF beside it


def _pct(c: Mapping[str, Any]) -> str:
    lo, hi = c["ci95"]
    return f"{c['k']}/{c['n']} = {100 * c['rate']:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]"


def render(tuning: Tuning, state: State, validation: Mapping[str, Any]) -> str:
    """summary.md: the search, the gains, and the validation table."""
    gains = [[g.path, f"[{g.low:g}, {g.high:g}] {g.scale}", f"{state.baseline['gains'][g.path]:.5g}",
              f"{state.best['gains'][g.path]:.5g}"] for g in tuning.gains]
    terms = [[k, f"{w:g}", f"{state.baseline['terms'][k]:.5g}", f"{state.best['terms'][k]:.5g}", TERMS[k].doc]
             for k, w in tuning.objective]
    lines = [f"# Tuning {tuning.name}", "", tuning.description, "",
             f"{tuning.controller} from preset `{tuning.preset}`; CMA-ES, population "
             f"{tuning.optimizer.population}, {state.generation} generation(s), seed {tuning.seed}; "
             f"training: {tuning.training.samples} samples (seed {tuning.training.seed}) x "
             f"{len(tuning.runs)} case(s) of {tuning.scenario.name}.", "",
             "## Gains", "", *markdown_table(["gain", "bounds", "baseline", "tuned"], gains), "",
             "## Objective on the training samples (J = sum of weight x term, lower is better)", "",
             *markdown_table(["term", "weight", "baseline", "tuned", "meaning"], terms), "",
             f"J: baseline {state.baseline['objective']:.6g}, tuned {state.best['objective']:.6g}.", "",
             "## Validation on held-out samples (other draws of the same dispersions)", "",
             f"Seed {tuning.validation.seed}. Compliant: flew the whole run and stayed inside ±mu at every "
             "logged step; 95 % Wilson intervals.", ""]
    header = ["plant", "case", "gains", "inside ±mu (e1 and e2)", "e1", "e2", "time outside",
              "p95 max|e1| deg", "p95 max|e2| m/s", "p95 max|h - h_d| m"]
    rows = []
    for plant, v in validation.items():
        for case in v["arms"]["baseline"]:
            for tag in ("baseline", "tuned"):
                s = v["arms"][tag][case]
                c = s["compliant"]
                rows.append([f"{plant} ({v['samples']} samples)", case, tag, _pct(c["both"]), _pct(c["e1"]),
                             _pct(c["e2"]), f"{100 * s['outside_time']:.2f} %",
                             f"{s['max_abs_e1_deg_p95']:.3g}", f"{s['max_abs_e2_p95']:.3g}",
                             f"{s['max_abs_h_err_p95']:.3g}"])
    lines += [*markdown_table(header, rows), "", *markdown_figure(FIGURE)]
    return "\n".join(lines)


@dataclass(frozen=True)
class TuneOutcome:
    """A finished tuning: its folder, final state and validation."""

    tune_dir: Path
    state: State
    validation: dict[str, Any]


def tune(tuning: Tuning, out_dir: Path, *, generations: int | None = None, resume: bool = False,
         workers: int | None = None, scheduler: str | None = None,
         progress: Callable[[int, int, float], None] | None = None) -> TuneOutcome:
    """Tune, validate and write ``OUT/<name>/`` (module docstring).

    Parameters
    ----------
    tuning
        From :func:`mfv_jsb.studies.tune_spec.load_tuning`.
    out_dir
        Output root.
    generations
        Generations to complete in all (default: the file's ``optimizer.generations``).
    resume
        Continue the tuning in the folder (the same files) from its last completed generation.
    workers, scheduler
        Local worker processes (1: this process), or a Dask scheduler address.
    progress
        Called after each generation with (done, total, best objective).

    Raises
    ------
    TuneError
        The folder holds another tuning, or one without ``resume``, or a state that does not
        replay; ``generations`` above the caps; no executor.
    FolderError
        The folder belongs to a study or campaign, or another process is writing it.
    """
    d = Path(out_dir) / tuning.name
    total = generations or tuning.optimizer.generations
    problem = check_generations(tuning, total)
    if problem:
        raise TuneError(problem)
    _load_state(tuning, d, resume)           # the folder's checks, before it is claimed (nothing written)
    with claim(d, "tune", tuning.name):
        with open_workers(workers, scheduler) as pool:
            state = optimize(tuning, d, pool, total, resume, progress)
            validation = validate(tuning, pool, state.best["gains"])
        write_record(tuning, d, state, validation)
        atomic_write_text(d / PRESET, preset_file(tuning, state.best["gains"]))
        convergence_figure(tuning, state, d / FIGURE)
        atomic_write_text(d / SUMMARY, render(tuning, state, validation))
        write_complete(d, "tune", tuning.name, {
            "generations": state.generation, "baseline_objective": state.baseline["objective"],
            "best_objective": state.best["objective"], "files": [RECORD, PRESET, FIGURE, SUMMARY, STATE]})
    return TuneOutcome(d, state, validation)


__all__ = ["Score", "State", "TuneError", "TuneOutcome", "Workers", "advance", "arms", "evaluate",
           "gains_at", "open_workers", "optimize", "read_state", "replay", "score", "start_gains", "tune",
           "validate"]
