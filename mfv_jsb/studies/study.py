"""Flying a study: every run of a scenario file, its metrics, files, figures and summary."""

from __future__ import annotations

import shutil
import sys
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path
from typing import Any, TextIO

from mfv_jsb.results import report
from mfv_jsb.results.csv_text import load_writer
from mfv_jsb.results.forked import map_forked, per_job_workers
from mfv_jsb.results.breaches import FLEW, band_notes, guaranteed_bands
from mfv_jsb.results.outdir import COMPLETE, LOCK, MARKER, claim, utc_now, write_complete
from mfv_jsb.mission.disturbances import max_abs
from mfv_jsb.mission.faults import fault_events
from mfv_jsb.results.metrics import compute_metrics
from mfv_jsb.progress import progress_bar
from mfv_jsb.studies.scenario import Study, resolved
from mfv_jsb.studies.schema import ScenarioError
from mfv_jsb.loop.compose import loop_name
from mfv_jsb.loop.simulate import (RunResult, RunSpec, controller_of, controller_problem, layout_of, run,
                                   start_point, start_problem)


@dataclass(frozen=True)
class StudyOutcome:
    """What a flown study left: its folder, results and metrics per run."""

    study_dir: Path
    results: tuple[RunResult, ...]
    metrics: dict[str, dict[str, Any]]

    @property
    def all_ok(self) -> bool:
        """True when every run flew its whole duration without a funnel breach."""
        return all(r.ok for r in self.results)


def metrics_of(result: RunResult, events: bool = True) -> dict[str, Any]:
    """The metrics.json content of one run (bands and fault events from its spec).

    ``events=False`` leaves out the per-event recovery entries (their trend fits are three
    quarters of the cost; every other entry is the same value): a campaign's rows need none.
    """
    faults = [e for e in fault_events(result.spec.faults) if e.t <= result.spec.duration_s] if events else ()
    return compute_metrics(
        result.series, status=result.status, bands=guaranteed_bands(result.spec),
        events=faults, steps=result.steps, wall_s=result.wall_s)


#: The controllers the paper compares (its ordering claims are about these).
PAPER_CONTROLLERS = ("smc_ppc", "smc", "smc_rl")


def _kept(m: dict[str, Any]) -> str:
    """Which bands a run's errors stayed inside at every logged step (none: "none")."""
    env = m.get("envelope") or {}
    out = [label for label, ch, band in (("±mu1", "e1", "plotted"), ("±mu2", "e2", "plotted"),
                                          ("guaranteed e1", "e1", "guaranteed"),
                                          ("guaranteed e2", "e2", "guaranteed"))
           if (env.get(ch) or {}).get(band) == 1.0]
    return ", ".join(out) or "none"


def _ranking(metrics: dict[str, dict[str, Any]], key: str) -> list[str]:
    vals = {name: m[key] for name, m in metrics.items() if m.get(key) is not None}
    return sorted(vals, key=vals.get)


def switching_conditions(spec) -> list[tuple[str, float, float]]:
    """(channel, switching gain, disturbance bound it must exceed) per channel of ``spec``.

    Each controller states its reaching conditions in its own units
    (:meth:`mfv_jsb.control.interface.Controller.reaching_conditions`): SMC+PPC (Theorem 1)
    eta1 > |d1|max in deg/s^2 and eta2 > |d2|max; SMC k1 > |d1|max and k2 > c2 |d2|max; SMC-RL
    the same with rho1, rho2; controllers without a switching term none.
    """
    d1, d2 = max_abs(spec.disturbance)
    return controller_of(spec).reaching_conditions(spec.params, d1, d2)


def comparison_notes(results: tuple[RunResult, ...], metrics: dict[str, dict[str, Any]]) -> list[str]:
    """Plain-language findings: failed and breached runs, time outside ±mu and the guaranteed band,
    and the controller ordering against the paper's."""
    notes = [f"Run {r.spec.name} ended early: {r.status} ({r.message})." for r in results
             if r.status not in FLEW]
    for r in results:       # every breach, and every run outside its bands, with how long
        notes += band_notes(r.spec.name, r.status, r.series, guaranteed_bands(r.spec))
    unmet = sorted({f"{r.spec.controller} {ch} (gain {g:.3g} <= bound {b:.3g})"
                    for r in results for ch, g, b in switching_conditions(r.spec) if g <= b})
    if unmet:
        notes.append("Reaching condition (switching gain > disturbance bound, e.g. the paper's Theorem 1) "
                     f"not met: {'; '.join(unmet)}. The loop then rests on its linear term: errors "
                     "settle in a band instead of reaching the sliding surface in finite time.")
    for r in results:
        hits = [f"{e.detail.split()[0]} at {e.t:.2f} s" for e in r.events if e.kind == "limit"]
        if hits:
            notes.append(f"Run {r.spec.name}: actuator limits reached ({', '.join(hits)}); "
                         "errors grow while an actuator saturates.")
    own = [r.spec.name for r in results if not controller_of(r.spec).reads_guidance()]
    if own:
        notes.append(f"Run(s) {', '.join(own)}: the controller does not read the built-in guidance's "
                     "theta_d (nor e1); their e1, its bands and any compliance on e1 are measured "
                     "against that theta_d all the same, a pitch command they do not track.")
    kept = [f"{r.spec.name} ({r.spec.controller}): {_kept(metrics[r.spec.name])}" for r in results]
    notes.append("Bands kept at every logged step: " + "; ".join(kept) + ".")
    by_ctrl = {r.spec.controller: r.spec.name for r in results}
    if set(PAPER_CONTROLLERS) <= set(by_ctrl) and len(by_ctrl) == len(results):
        # [choice] the paper's claims are about its three controllers: others stay out of the ordering
        named = {c: metrics[by_ctrl[c]] for c in PAPER_CONTROLLERS}
        others = sorted(set(by_ctrl) - set(PAPER_CONTROLLERS))
        if others:
            notes.append(f"The paper's ordering is checked on its three controllers ({', '.join(others)} "
                         "left out).")
        for key, what in (("max_abs_e1_deg", "max |e1|"), ("max_abs_e2", "max |e2|")):
            order = _ranking(named, key)
            text = " < ".join(f"{c} ({named[c][key]:.3g})" for c in order)
            agrees = order[:1] == ["smc_ppc"]
            notes.append(f"Ordering by {what}: {text}. The paper reports SMC+PPC best"
                         f"{'; this study agrees.' if agrees else '; this study CONTRADICTS it.'}")
        if named["smc_rl"]["max_abs_e1_deg"] is not None and named["smc"]["max_abs_e1_deg"] is not None:
            better = named["smc_rl"]["max_abs_e1_deg"] < named["smc"]["max_abs_e1_deg"]
            notes.append("The paper reports SMC-RL slightly better than SMC; here SMC-RL is "
                         + ("better (by max |e1|)." if better else "WORSE (by max |e1|)."))
    return notes


def _start_fields(spec) -> str:
    """The fields that set a run's start point, for a start-check refusal: the speed and its
    limits, the altitude (the ground), else the trim point (speed, altitude, morphing)."""
    V0, h0, _ = start_point(spec)
    speed = "references.speed.V0" + (" + initial.dV" if spec.V0_offset else "")
    height = "references.altitude.h0" + (" + initial.dh" if spec.h0_offset else "")
    if not spec.V_min <= V0 <= spec.V_max:
        return f"{speed} / speed_limits.{'V_min' if V0 < spec.V_min else 'V_max'}"
    if h0 <= 0.0:
        return height
    return f"{speed} / {height} / morphing"


def check_start(study: Study) -> None:
    """Refuse a study with a run that cannot start, before anything is flown or written.

    Raises
    ------
    ScenarioError
        Naming the file, the run and the fields that set its start: no initial trim (say, a
        speed below stall), or a start that already fails a stop check (speed limits, the ground);
        then a plugin controller failing its probe step (:func:`probe_controllers`).
    """
    for i, spec in enumerate(study.runs):
        problem = start_problem(spec)
        if problem:
            fields_ = " / ".join(f"runs[{i}].{f}" for f in _start_fields(spec).split(" / "))
            raise ScenarioError(str(study.source or "<study>"), fields_,
                                f"run {spec.name!r} cannot start on the {spec.plant} plant: {problem}")
    probe_controllers(study)


def probe_controllers(study: Study) -> None:
    """Refuse a study whose plugin controller fails its probe step at the trim point
    (:func:`mfv_jsb.loop.simulate.controller_problem`), before anything is flown or written.

    Raises
    ------
    ScenarioError
        Naming the file, the run's ``controller`` and what its step did (raised, returned the
        wrong number or kind of values, or a command that is not finite).
    """
    for i, spec in enumerate(study.runs):
        problem = controller_problem(spec)
        if problem:
            raise ScenarioError(str(study.source or "<study>"), f"runs[{i}].controller",
                                f"run {spec.name!r}, probe step at the trim point: {problem}")


#: What a study writes into its folder, besides one folder per run (cleared when it starts again).
STUDY_FILES = ("summary.md", "summary.json", "figures", "rerun.json", COMPLETE)


def clear_previous(study_dir: Path) -> None:
    """Remove a previous study's files from ``study_dir`` (its runs, summary, figures, record).

    [choice] Only what a study writes goes: the names of :data:`STUDY_FILES`, interrupted
    writes (``.*.tmp``), folders holding a run's files (:data:`mfv_jsb.results.report.RUN_FILES`)
    and folders holding nothing but interrupted writes of them, or nothing (a run's worker killed
    while it wrote, or just after making the folder); anything else a user put there stays.
    """
    for p in Path(study_dir).iterdir():
        if p.name in (LOCK, MARKER):
            continue
        if p.name in STUDY_FILES or _run_dir(p) or (p.name.startswith(".") and p.name.endswith(".tmp")):
            shutil.rmtree(p) if p.is_dir() else p.unlink()


def _run_dir(p: Path) -> bool:
    """True for a folder a run wrote, whole or in part (:func:`clear_previous`)."""
    if not p.is_dir():
        return False
    names = [q.name for q in p.iterdir()]
    temporary = tuple(f".{f}." for f in report.RUN_FILES)   # atomic writes' temporary names
    return (any(n in report.RUN_FILES for n in names)
            or all(n.endswith(".tmp") and n.startswith(temporary) for n in names))


def _fly_run(study_dir: Path, shared: dict[str, Any], seed: int | None,
             run_and_resolved: tuple[RunSpec, dict[str, Any]]) -> tuple[RunResult, dict[str, Any]]:
    """Fly one run of a study and write its files; (result, metrics)."""
    spec, run_res = run_and_resolved
    result = run(spec)
    m = metrics_of(result)
    report.write_run(study_dir / spec.name, result, m, {**shared, "run": run_res}, seed=seed)
    return result, m


def warm_up(specs: Iterable[RunSpec]) -> None:
    """Fly each of ``specs`` for 0 s in this process, before forking workers.

    The workers inherit what a run loads on first use (JSBSim, scipy's root finders, the shared
    kernels, the run's compiled loop and the CSV writer's): with an empty kernel cache they are
    compiled once, not once per worker. A 0 s run leaves nothing behind but the trim memo (pure,
    keyed on its inputs) and launches no numba threads. A run that cannot start is left to be
    flown, which reports it.

    [choice] A study warms its first run only: the kernels every loop shares come with it
    (most of a cold first run: 5.5 of 7 s for scenario2 on the reduced plant), and the other
    loops compile side by side in the workers.
    """
    from mfv_jsb.vehicle.aero import aircraft_data

    for spec in specs:
        try:
            run(replace(spec, duration_s=0.0), aircraft_data())
        except Exception:                             # noqa: BLE001 - a warm-up, not a result
            pass
    load_writer()


def _import_figures() -> None:
    """Import the figures' module (matplotlib: 0.6-0.8 s on the 2-core machine, 2026-12-21)
    while the workers fly, instead of after them on the command's critical path."""
    import mfv_jsb.results.plots  # noqa: F401


def _loop_name(run_and_resolved: tuple[RunSpec, dict[str, Any]]) -> str:
    """The compiled loop a run flies (:func:`mfv_jsb.loop.compose.loop_module`): runs that share
    it are best flown by one worker (it is compiled or loaded once there)."""
    try:
        return loop_name(layout_of(run_and_resolved[0]))      # on either tier, not compiled here
    except Exception:                                 # noqa: BLE001 - the run reports it when flown
        return run_and_resolved[0].name


def fly_study(study: Study, out_dir: Path,
              progress: Callable[[int, int, RunResult], None] | None = None,
              force: bool = False, figures: bool = True, workers: int | None = None,
              titles: bool = True) -> StudyOutcome:
    """Fly every run of ``study``, write its files under ``out_dir/<study>`` and return them.

    The folder is claimed first (:func:`mfv_jsb.results.outdir.claim`: refused if it belongs to
    a campaign, to another process still writing it, or, without ``force``, holds files that
    are not a study's), cleared of a previous study's files, and ``complete.json`` is written
    last: a folder without it is not a finished study.

    Parameters
    ----------
    study
        A validated study (:func:`mfv_jsb.studies.scenario.load_study`).
    out_dir
        Output root (``runs/`` by default on the command line).
    progress
        Called after each run with (index, count, result), in run order.
    force
        Replace an unmarked folder's files (``--force``).
    figures
        Draw the study's figures (``--no-figures``: False; summary.md then has no Figures section).
    workers
        Processes flying the runs (default one per run, at most 4 per core:
        :func:`mfv_jsb.results.forked.per_job_workers`; 1: one after another here). Each run's files are written by the worker that flew it, the summary and
        figures here once all are in; the files are the same either way
        (:func:`mfv_jsb.results.forked.map_forked`: forked only where that is safe).
    titles
        Give the figures their titles (``--figure-titles none``: False, for publication copies).

    Raises
    ------
    FolderError
        The folder may not be written now (one line; exit code 2 on the command line).
    """
    study_dir = Path(out_dir) / study.name
    res = resolved(study)
    shared = {k: v for k, v in res.items() if k != "runs"}
    n = len(study.runs)
    with claim(study_dir, "study", study.name, force=force):
        started = utc_now()
        clear_previous(study_dir)
        flown = map_forked(partial(_fly_run, study_dir, shared, study.seed),
                           list(zip(study.runs, res["runs"])),
                           per_job_workers(n) if workers is None else workers, key=_loop_name,
                           on_result=None if progress is None else (lambda i, rm: progress(i + 1, n, rm[0])),
                           before_fork=lambda: warm_up(study.runs[:1]),
                           while_forked=_import_figures if figures else None)
        results_t = tuple(r for r, _ in flown)
        metrics = {r.spec.name: m for r, m in flown}
        report.write_study(study_dir, study.name, results_t, metrics,
                           notes=comparison_notes(results_t, metrics), figures=None if figures else (),
                           titles=titles)
        write_complete(study_dir, "study", study.name, {
            "source": str(study.source) if study.source else None, "seed": study.seed,
            "runs": {r.spec.name: {"plant": r.spec.plant, "controller": r.spec.controller,
                                   "status": r.status, "message": r.message} for r in results_t},
            "all_ok": all(r.ok for r in results_t), "started_utc": started})
    return StudyOutcome(study_dir, results_t, metrics)


def terminal_progress(stream: TextIO = sys.stderr) -> Callable[[int, int, RunResult], None] | None:
    """A progress bar over runs when ``stream`` is a terminal, else None (quiet when piped)."""
    bar = progress_bar(stream)
    if bar is None:
        return None
    return lambda i, n, r: bar(i, n, f"{r.spec.name}: {r.status} ({r.wall_s:.1f} s)")
