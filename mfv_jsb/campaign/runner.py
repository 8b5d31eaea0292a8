"""Flying a Monte Carlo campaign on any ``concurrent.futures`` executor, streamed to one CSV.

    campaign = load_campaign("scenarios/campaign-scenario2.yaml")
    outcome = fly_campaign(campaign, Path("runs"), workers=2)          # runs/<name>/results.csv

A task is a chunk of samples; each sample flies every arm (run of the base study). On the
reduced plant a chunk is one batch of :func:`mfv_jsb.loop.batch.run_packed` (a batched run equals
its single run bitwise); on JSBSim the runs of a chunk fly one after another through
:func:`mfv_jsb.loop.simulate.run`. The parent process alone writes ``results.csv``: one row per
(sample, arm), appended and flushed as each chunk finishes, in completion order.

[choice] CSV, not Parquet: rows are appended as they arrive (Parquet files are written whole or
in row groups, and a killed writer leaves an unreadable file), a truncated last line after an
interruption is detectable and droppable, and any tool reads it; no new dependency. Floats are
written with ``repr`` (they read back exactly), missing values as empty fields, and messages on
one line, so one row is one line.

Statuses: those of :data:`mfv_jsb.loop.simulate.STATUSES`, or ``error`` when a sample raised (its
message is the exception): a failed sample is a row, never the end of the campaign.

Output folder ``OUT/<campaign>/``: ``results.csv``, ``campaign.yaml`` and ``base.yaml``
(verbatim copies: ``--resume`` and ``rerun`` read them), ``manifest.json``, then the summary
(:mod:`mfv_jsb.campaign.summary`).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import sys
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO


import mfv_jsb
from mfv_jsb.results import report
from mfv_jsb.campaign.spec import Campaign, CampaignError, arm_spec, load_campaign, sample_seed
from mfv_jsb.progress import progress_bar
from mfv_jsb.loop.simulate import RunSpec
from mfv_jsb.results.breaches import BREACHED, FLEW
from mfv_jsb.results.forked import cores, fork_safe, forking, head_start, pool_worker_start
from mfv_jsb.results.outdir import claim, read_complete

RESULTS, MANIFEST, CAMPAIGN_COPY, BASE_COPY = "results.csv", "manifest.json", "campaign.yaml", "base.yaml"
ERROR = "error"
#: Metric columns of every row (:func:`mfv_jsb.results.metrics.compute_metrics` names; ``frac_*``: the
#: fraction of logged steps inside +-mu (plotted) or the guaranteed band).
METRICS = ("t_end_s", "steps", "max_abs_e1_deg", "max_abs_e2", "rms_e1_deg", "rms_e2",
           "frac_plotted_e1", "frac_plotted_e2", "frac_guaranteed_e1", "frac_guaranteed_e2",
           "de_min_deg", "de_max_deg", "throttle_min", "throttle_max", "alpha_min_deg",
           "alpha_max_deg", "max_abs_h_err", "max_abs_h_err_after_70s")
KEYS = ("sample", "arm", "controller", "plant", "seed", "status", "message")


def columns(campaign: Campaign) -> tuple[str, ...]:
    """The fixed header of the campaign's results file."""
    return KEYS + campaign.parameters + METRICS


# --------------------------------------------------------------------------- flying samples

@dataclass(frozen=True)
class Task:
    """A chunk of samples for one worker; ``threads``: numba threads it may use (0: leave)."""

    campaign: Campaign
    samples: tuple[int, ...]
    threads: int = 0


def _one_line(exc: BaseException) -> str:
    return " ".join(f"{type(exc).__name__}: {exc}".split())


def _row(campaign: Campaign, index: int, spec: RunSpec, draws: dict[str, float], status: str,
         message: str, metrics: dict[str, Any] | None = None) -> dict[str, Any]:
    metrics = metrics or {}
    return {"sample": index, "arm": spec.name, "controller": spec.controller, "plant": spec.plant,
            "seed": sample_seed(campaign.seed, index), "status": status, "message": message,
            **{p: draws.get(p, math.nan) for p in campaign.parameters},
            **{m: metrics.get(m, math.nan) for m in METRICS}}


def _metrics_of_run(result) -> dict[str, Any]:
    """The METRICS of a flown :class:`~mfv_jsb.loop.simulate.RunResult` (JSBSim path, reruns):
    :func:`mfv_jsb.studies.study.metrics_of` without the per-event recovery entries, which are
    not columns."""
    from mfv_jsb.studies.study import metrics_of

    m = metrics_of(result, events=False)
    out = {k: m[k] for k in METRICS if k in m}
    for ch in ("e1", "e2"):
        for band in ("plotted", "guaranteed"):
            out[f"frac_{band}_{ch}"] = m["envelope"][ch][band]
    out["t_end_s"] = float(result.series["t"][-1]) if len(result.series["t"]) else math.nan
    out["steps"] = result.steps
    return {k: (math.nan if v is None else v) for k, v in out.items()}


def _fly_reduced(campaign: Campaign, jobs: list[tuple[int, RunSpec, dict]]) -> list[dict[str, Any]]:
    """Rows of reduced-plant runs: each packed (and trimmed) alone, then one batch."""
    from mfv_jsb.loop import batch
    from mfv_jsb.vehicle.aero import aircraft_data

    aero = aircraft_data()                         # parsed once per worker, not once per task
    rows: list[dict[str, Any]] = []
    packed, P, S = [], [], []
    for index, spec, draws in jobs:
        try:
            p, s = batch.pack_batch([spec], aero=aero)
        except Exception as exc:                      # noqa: BLE001 - a sample's failure is data
            rows.append(_row(campaign, index, spec, draws, ERROR, _one_line(exc)))
            continue
        packed.append((index, spec, draws))
        P.append(p[0])
        S.append(s[0])
    if packed:
        from mfv_jsb.loop.simulate import OK, STATUSES, stop_message

        # Rows of different layouts (controllers) differ in length; run_packed pads them and
        # leaves each run's last state in its row of S.
        res = batch.run_packed([s for _, s, _ in packed], P, S, aero=aero)
        for k, (index, spec, draws) in enumerate(packed):
            m = {name: v[k].item() for name, v in res.metrics.items()}
            m["t_end_s"], m["steps"] = float(res.final[k, 0]), int(res.steps[k])
            code = STATUSES.index(OK if res.status[k] == BREACHED else res.status[k])
            message = stop_message(code, S[k], spec, aero, res.faults.get(k))
            rows.append(_row(campaign, index, spec, draws, str(res.status[k]), message, m))
    return rows


def _fly_one_by_one(campaign: Campaign, jobs: list[tuple[int, RunSpec, dict]]) -> list[dict[str, Any]]:
    """Rows of runs flown one at a time through :func:`mfv_jsb.loop.simulate.run` (JSBSim)."""
    from mfv_jsb.loop.simulate import run
    from mfv_jsb.vehicle.aero import aircraft_data

    aero, rows = aircraft_data(), []               # parsed once per worker, not once per task
    for index, spec, draws in jobs:
        try:
            r = run(spec, aero)
            rows.append(_row(campaign, index, spec, draws, r.status, r.message, _metrics_of_run(r)))
        except Exception as exc:                      # noqa: BLE001 - a sample's failure is data
            rows.append(_row(campaign, index, spec, draws, ERROR, _one_line(exc)))
    return rows


def fly_task(task: Task) -> list[dict[str, Any]]:
    """Every row of a task's samples (all arms); never raises for a sample's failure."""
    if task.threads:
        import numba
        numba.set_num_threads(max(1, min(task.threads, numba.config.NUMBA_NUM_THREADS)))
    campaign, rows, jobs = task.campaign, [], {"reduced": [], "jsbsim": []}
    for index in task.samples:
        draws = campaign.draws(index)
        for spec in campaign.study.runs:
            try:
                spec_i = arm_spec(spec, draws, sample_seed(campaign.seed, index))
            except Exception as exc:                  # noqa: BLE001 - a draw the run refuses
                rows.append(_row(campaign, index, spec, draws, ERROR, _one_line(exc)))
                continue
            jobs[spec_i.plant].append((index, spec_i, draws))
    if jobs["reduced"]:
        rows += _fly_reduced(campaign, jobs["reduced"])
    if jobs["jsbsim"]:
        rows += _fly_one_by_one(campaign, jobs["jsbsim"])
    return rows


# --------------------------------------------------------------------------- the results file

def _cell(value: Any) -> str:
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ("" if math.isnan(value) else repr(value))
    return " ".join(str(value).split())


def read_results(path: Path, header: Sequence[str]) -> tuple[list[dict[str, str]], int]:
    """The complete rows of a results file and the byte length they occupy.

    A last line without its newline, or with the wrong number of fields, is what an
    interruption leaves: it is not returned (and not counted in the length).

    Raises
    ------
    CampaignError
        A different header, or a damaged row before the last.
    """
    try:
        data = path.read_bytes()
        end = data.rfind(b"\n") + 1                 # complete lines only
        lines = data[:end].decode("utf-8").splitlines(keepends=True)
    except FileNotFoundError:
        raise CampaignError(f"{path}: missing; the folder is not a complete campaign folder") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise CampaignError(f"{path}: cannot read it ({_one_line(exc)})") from None
    if not lines or next(csv.reader([lines[0]]), None) != list(header):
        raise CampaignError(f"{path}: its header differs from this campaign's columns; "
                            "it belongs to another campaign")
    rows, good = [], len(lines[0].encode())
    for i, line in enumerate(lines[1:], start=2):
        try:
            cells = next(csv.reader([line]))
        except csv.Error:
            cells = []
        if len(cells) != len(header):
            if i == len(lines):
                break
            raise CampaignError(f"{path}: line {i} is damaged ({len(cells)} fields, expected "
                                f"{len(header)}); remove it to resume")
        rows.append(dict(zip(header, cells)))
        good += len(line.encode())
    return rows, good


def _append(fh: TextIO, header: Sequence[str], rows: Iterable[dict[str, Any]]) -> None:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows([[_cell(r[c]) for c in header] for r in rows])
    fh.write(buf.getvalue())
    fh.flush()
    os.fsync(fh.fileno())


# --------------------------------------------------------------------------- executors

#: How long ``--scheduler`` waits for a Dask scheduler to answer, before anything is written.
SCHEDULER_TIMEOUT = "10s"


def _start_method() -> str:
    """``fork`` when forking this process is safe (:func:`mfv_jsb.results.forked.fork_safe`), else ``spawn``.

    [choice] Fork where it is safe: the workers start at once with every module this process has
    imported (a spawned worker imports numpy, numba, JSBSim and the package again: about 1 s of
    CPU each, before it flies); otherwise spawn, as before.
    """
    return "fork" if fork_safe() else "spawn"


def warm_jsbsim_arms(campaign: Campaign) -> None:
    """Fly each JSBSim arm of the campaign's base study for 0 s in this process
    (:func:`mfv_jsb.studies.study.warm_up`).

    Before forking (:func:`make_executor`'s ``before_fork``): a worker's first sample took 1.0 s
    of CPU without it, 0.39 s with it, measured; with an empty kernel cache each arm's loop is
    compiled once, not once per worker. An arm that cannot start is left to its samples, which
    report it as rows.
    """
    from mfv_jsb.studies.study import warm_up

    warm_up(spec for spec in campaign.study.runs if spec.plant == "jsbsim")


def threads_per_worker(slots: int) -> int:
    """numba threads for each of ``slots`` local workers: the cores this process may run on
    (:func:`mfv_jsb.results.forked.cores`, its CPU affinity: a cluster job's share, not the
    node's every core), shared out, at least one."""
    return max(1, cores() // slots)


def make_executor(workers: int | None, scheduler: str | None,
                  before_fork: Callable[[], object] | None = None
                  ) -> tuple[Executor, int, Callable[[], None]]:
    """(executor, worker count, close) for local processes or a Dask cluster at ``scheduler``.

    Local workers are forked or spawned (:func:`_start_method`); forked ones start here, before
    the caller opens any file, right after ``before_fork`` (called only when they will be forked:
    what this process loads there, every worker has without loading it). A Ctrl-C while they
    are forked is held until they all are (:func:`mfv_jsb.results.forked.forking`), then
    raised here, the pool shut down first.

    Raises
    ------
    CampaignError
        ``scheduler`` given without the ``cluster`` extra, or no scheduler there.
    """
    if scheduler:
        try:
            import distributed
        except ImportError:
            raise CampaignError("--scheduler needs Dask: pip install 'mfv-jsb[cluster]'") from None
        try:
            client = distributed.Client(scheduler, timeout=SCHEDULER_TIMEOUT)
        except Exception as exc:                      # noqa: BLE001 - an address that does not parse
            raise CampaignError(f"--scheduler {scheduler}: no Dask scheduler answers there "
                                f"({_one_line(exc)})") from None
        slots = sum(client.nthreads().values()) or 1
        return client.get_executor(pure=False), slots, client.close
    import multiprocessing
    n = workers or cores()
    if before_fork is not None and _start_method() == "fork":
        before_fork()
    method = _start_method()                          # again: before_fork may have made it unsafe
    context = multiprocessing.get_context(method)
    if method != "fork":
        ex = ProcessPoolExecutor(n, mp_context=context, initializer=pool_worker_start,
                                 initargs=(os.getpid(),))
        return ex, n, lambda: ex.shutdown(wait=True, cancel_futures=True)
    sys.stdout.flush()                                # else each child would write the buffers again
    sys.stderr.flush()
    ex = None
    try:
        with forking() as mask:                       # a Ctrl-C meanwhile: held, raised once all are forked
            ex = ProcessPoolExecutor(n, mp_context=context, initializer=pool_worker_start,
                                     initargs=(os.getpid(), mask))
            ex.submit(int)        # a fork pool forks all its workers at its first task: now, not later
    except BaseException:
        if ex is not None:
            ex.shutdown(wait=True, cancel_futures=True)
        raise
    return ex, n, lambda: ex.shutdown(wait=True, cancel_futures=True)


# --------------------------------------------------------------------------- the campaign

@dataclass(frozen=True)
class CampaignOutcome:
    """What a flown campaign left: its folder, rows written now, samples done and to do."""

    campaign_dir: Path
    written: int
    done: int
    total: int

    @property
    def complete(self) -> bool:
        """True when every sample has its rows."""
        return self.done == self.total


def _sources(campaign: Campaign) -> dict[str, str]:
    return {CAMPAIGN_COPY: campaign.source.read_text(encoding="utf-8"),
            BASE_COPY: campaign.base.read_text(encoding="utf-8")}


#: Keys a campaign folder's manifest.json must hold.
MANIFEST_KEYS = ("campaign", "samples", "seed", "plant_override", "arms", "parameters", "columns")


def read_manifest(d: Path) -> dict[str, Any]:
    """The manifest of campaign folder ``d``.

    Raises
    ------
    CampaignError
        No manifest, not JSON, not a mapping, or missing a key of :data:`MANIFEST_KEYS`.
    """
    path = Path(d) / MANIFEST
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise CampaignError(f"{d} is not a campaign folder (no {MANIFEST})") from None
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise CampaignError(f"{path}: damaged, not readable JSON ({_one_line(exc)})") from None
    missing = [k for k in MANIFEST_KEYS if k not in data] if isinstance(data, dict) else list(MANIFEST_KEYS)
    if missing:
        raise CampaignError(f"{path}: damaged, missing {', '.join(missing)}")
    return data


def _same_sources(campaign: Campaign, d: Path) -> bool:
    """True when the folder's stored copies equal the campaign's files (unreadable: not equal)."""
    try:
        return all((d / n).read_text(encoding="utf-8") == t for n, t in _sources(campaign).items())
    except (OSError, UnicodeDecodeError):
        return False


def controller_sources(campaign: Campaign) -> dict[str, dict[str, Any]]:
    """Each arm's controller provenance (:func:`mfv_jsb.control.registry.source`)."""
    from mfv_jsb.control.registry import source
    return {spec.name: source(spec.controller, spec.search_path) for spec in campaign.study.runs}


def _plugin_code(sources: dict[str, dict[str, Any]] | None) -> dict[str, Any] | None:
    """Arm -> sha256 of the controllers that are not the package's own (whose code goes with
    ``package_version``, which a resume does not compare)."""
    if not isinstance(sources, dict):
        return None
    return {arm: s.get("sha256") for arm, s in sources.items() if isinstance(s, dict) and s.get("kind") != "package"}


#: Manifest keys a folder written before they existed may lack (not compared on resume then).
LATER_KEYS = ("base_folder", "controllers")


def _prepare(campaign: Campaign, d: Path, resume: bool, plant: str | None) -> list[dict[str, str]]:
    """Check or create the campaign folder; the rows already there (after dropping a torn line)."""
    header = columns(campaign)
    # [choice] the base scenario's folder: its relative names (a controller or preset file)
    # resolve from there when the stored copy is read (rerun), not from the campaign folder
    manifest = {"campaign": campaign.name, "samples": campaign.samples, "seed": campaign.seed,
                "plant_override": plant, "arms": list(campaign.arms),
                "parameters": list(campaign.parameters), "columns": list(header),
                "base_folder": str(Path(campaign.base).resolve().parent) if campaign.base else None,
                "controllers": controller_sources(campaign),
                "package_version": mfv_jsb.__version__}
    results = d / RESULTS
    if results.exists():
        if not resume:
            raise CampaignError(f"{d} already holds a campaign; pass --resume to complete it, "
                                "or choose another --out")
        old = read_manifest(d)
        keys = [k for k in manifest if k not in ("package_version", "controllers")
                and (k in old or k not in LATER_KEYS)]
        if not ({k: old.get(k) for k in keys} == {k: manifest[k] for k in keys} and _same_sources(campaign, d)
                and _plugin_code(old.get("controllers")) in (None, _plugin_code(manifest["controllers"]))):
            raise CampaignError(f"{d} holds a different campaign (file, base scenario, controller code, "
                                "plant or columns changed); choose another --out")
        rows, good = read_results(results, header)
        with open(results, "r+b") as fh:            # drop a torn last line
            fh.truncate(good)
        return rows
    for name, text in {**_sources(campaign), MANIFEST: json.dumps(manifest, indent=2) + "\n"}.items():
        report.atomic_write_text(d / name, text)
    report.atomic_write_text(results, ",".join(header) + "\n")
    return []


def _chunk_size(campaign: Campaign, todo: int, slots: int) -> int:
    if campaign.chunk:
        return campaign.chunk
    if any(r.plant == "jsbsim" for r in campaign.study.runs):
        return 1
    return max(1, min(50, math.ceil(todo / (4 * slots))))     # [choice] ~4 tasks per slot


def fly_campaign(campaign: Campaign, out_dir: Path, *, workers: int | None = None,
                 scheduler: str | None = None, resume: bool = False, max_samples: int | None = None,
                 plant: str | None = None,
                 progress: Callable[[int, int, int], None] | None = None,
                 while_flying: Callable[[], object] | None = None) -> CampaignOutcome:
    """Fly the campaign's missing samples, appending their rows to ``OUT/<name>/results.csv``.

    Parameters
    ----------
    campaign
        From :func:`mfv_jsb.campaign.spec.load_campaign`.
    out_dir
        Output root; the campaign's folder is ``out_dir / campaign.name``.
    workers
        Local worker processes (default: the cores); ignored with ``scheduler``.
    scheduler
        Address of a Dask distributed scheduler (needs the ``cluster`` extra).
    resume
        Complete a campaign already in the folder (the same files); without it an existing
        campaign is an error.
    max_samples
        Fly at most this many of the missing samples now (``resume`` continues).
    plant
        The plant override the campaign was loaded with (recorded, checked on resume).
    progress
        Called after each finished task with (samples done, total, failed rows so far).
    while_flying
        Called once in this process when every task is submitted, while the workers fly: the
        caller's own preparation for what comes after (e.g. importing the summary's modules),
        done on the time this process would otherwise spend waiting, as a
        :func:`mfv_jsb.results.forked.head_start` (what it raises is dropped).

    Raises
    ------
    CampaignError
        The folder holds another campaign, or an existing one without ``resume``; no executor.
    """
    d = Path(out_dir) / campaign.name
    # a scheduler that does not answer: nothing written
    executor = make_executor(workers, scheduler, before_fork=lambda: warm_jsbsim_arms(campaign))
    try:
        with claim(d, "campaign", campaign.name):     # one writer; no complete.json until finished
            return _fly_claimed(campaign, d, executor, scheduler, resume, max_samples, plant, progress,
                                while_flying)
    except BaseException:
        executor[2]()                                 # close (idempotent) on any refusal or failure
        raise


def _fly_claimed(campaign: Campaign, d: Path,
                 executor_slots_close: tuple[Executor, int, Callable[[], None]], scheduler: str | None,
                 resume: bool, max_samples: int | None, plant: str | None,
                 progress: Callable[[int, int, int], None] | None,
                 while_flying: Callable[[], object] | None = None) -> CampaignOutcome:
    """:func:`fly_campaign` in its claimed folder ``d`` with its executor."""
    header = columns(campaign)
    executor, slots, close = executor_slots_close
    done_rows = _prepare(campaign, d, resume, plant)
    have: dict[int, set[str]] = {}
    for r in done_rows:
        have.setdefault(int(r["sample"]), set()).add(r["arm"])
    arms = set(campaign.arms)
    todo = [i for i in range(campaign.samples) if have.get(i, set()) != arms]
    if max_samples is not None:
        todo = todo[:max_samples]
    failed = sum(r["status"] not in FLEW for r in done_rows)
    missing = sum(have.get(i, set()) != arms for i in range(campaign.samples))
    done, written = campaign.samples - missing, 0
    if not todo:
        close()
        return CampaignOutcome(d, 0, done, campaign.samples)
    threads = 1 if scheduler else threads_per_worker(slots)
    size = _chunk_size(campaign, len(todo), slots)
    try:
        with open(d / RESULTS, "a", encoding="utf-8", newline="") as fh:
            futures: dict[Future, Task] = {}
            for k in range(0, len(todo), size):
                task = Task(campaign, tuple(todo[k:k + size]), threads)
                futures[executor.submit(fly_task, task)] = task
            head_start(while_flying)
            for fut in as_completed(futures):
                try:
                    rows = fut.result()
                except Exception as exc:              # noqa: BLE001 - a worker, not a sample
                    raise CampaignError(f"a worker failed ({_one_line(exc)}); the {written} rows "
                                        "written are kept: continue with --resume") from exc
                rows = [r for r in rows if r["arm"] not in have.get(r["sample"], ())]
                _append(fh, header, rows)
                written += len(rows)
                failed += sum(r["status"] not in FLEW for r in rows)
                done += len(futures[fut].samples)
                if progress:
                    progress(done, campaign.samples, failed)
    finally:
        close()
    return CampaignOutcome(d, written, done, campaign.samples)


def campaign_progress(stream: TextIO = sys.stderr) -> Callable[[int, int, int], None] | None:
    """A progress bar (samples done, total, failed rows) on a terminal, else None (quiet when piped)."""
    bar = progress_bar(stream)
    if bar is None:
        return None
    return lambda done, total, failed: bar(done, total, f"samples, {failed} failed run(s)")


def load_stored(campaign_dir: Path) -> Campaign:
    """The campaign of a campaign folder, from its stored copies (for ``rerun``)."""
    d = Path(campaign_dir)
    manifest = read_manifest(d)
    return load_campaign(d / CAMPAIGN_COPY, manifest["plant_override"], base=d / BASE_COPY,
                         folder=manifest.get("base_folder"))


# --------------------------------------------------------------------------- one sample again

#: Columns a detailed rerun's metrics (numpy over the full series) must equal exactly; the rest
#: of METRICS are sums (RMS, fractions), compared to ``RERUN_RTOL`` (batched runs stream them).
EXACT = ("steps", "t_end_s", "max_abs_e1_deg", "max_abs_e2", "de_min_deg", "de_max_deg",
         "throttle_min", "throttle_max", "alpha_min_deg", "alpha_max_deg", "max_abs_h_err",
         "max_abs_h_err_after_70s")
RERUN_RTOL = 1e-9


@dataclass(frozen=True)
class RerunOutcome:
    """A rerun sample: its folder, the study flown, and every difference from the campaign rows."""

    rerun_dir: Path
    study: Any
    mismatches: tuple[str, ...]

    @property
    def matches(self) -> bool:
        """True when the rerun reproduces the sample's campaign rows."""
        return not self.mismatches


def _differences(arm: str, stored: dict[str, str], fresh: dict[str, Any], detail: dict[str, Any]
                 ) -> list[str]:
    out = [f"{arm}.{k}: campaign {stored[k]!r}, rerun {_cell(v)!r}" for k, v in fresh.items()
           if _cell(v) != stored[k]]
    for k in METRICS:
        a, b = float(stored[k]) if stored[k] else math.nan, float(detail[k])
        same = (a == b or (math.isnan(a) and math.isnan(b))) if k in EXACT else \
            (math.isnan(a) and math.isnan(b)) or abs(a - b) <= RERUN_RTOL * max(abs(a), abs(b))
        if not same:
            out.append(f"{arm}.{k}: campaign {a!r}, full series {b!r}")
    return out


def rerun(campaign_dir: Path, sample: int, out_dir: Path | None = None,
          workers: int | None = None, figures: bool = True) -> RerunOutcome:
    """Fly one sample of a campaign folder again, in full detail, and compare with its rows.

    Writes ``OUT/sample-<N>/`` (default OUT = ``campaign_dir/rerun``) with the normal per-run
    files and the study summary and figures (:func:`mfv_jsb.studies.study.fly_study`), plus
    ``rerun.json``: the sample's seed, draws and the differences found. The rows are compared
    cell by cell with the campaign's (the same computation, in a fresh process), and the
    metrics of the full time series with the rows (:data:`EXACT` exactly, the rest to
    :data:`RERUN_RTOL`). ``workers``: processes flying the arms, and ``figures`` (False:
    ``--no-figures``), as for ``fly_study``.

    Raises
    ------
    CampaignError
        Not a campaign folder, a sample outside the campaign, or one without rows yet.
    """
    from mfv_jsb.studies.scenario import Study
    from mfv_jsb.studies.study import fly_study

    d = Path(campaign_dir)
    campaign = load_stored(d)
    if not 0 <= sample < campaign.samples:
        raise CampaignError(f"sample {sample} is outside the campaign (0 to {campaign.samples - 1})")
    rows, _ = read_results(d / RESULTS, columns(campaign))
    stored = {r["arm"]: r for r in rows if int(r["sample"]) == sample}
    if set(stored) != set(campaign.arms):
        raise CampaignError(f"sample {sample} has no complete rows in {d / RESULTS} yet; "
                            "fly it first (--resume)")
    draws = campaign.draws(sample)
    seed = sample_seed(campaign.seed, sample)
    study = Study(f"sample-{sample}", f"{campaign.name}, sample {sample}", campaign.specs(sample, draws), seed)
    outcome = fly_study(study, Path(out_dir) if out_dir else d / "rerun", workers=workers,
                        figures=figures)
    fresh = {r["arm"]: r for r in fly_task(Task(campaign, (sample,)))}
    flew = _plugin_code(read_manifest(d).get("controllers")) or {}
    mismatches = [f"{arm}.controller: its code changed since the campaign flew (sha256 {flew[arm]}, "
                  f"now {sha})" for arm, sha in (_plugin_code(controller_sources(campaign)) or {}).items()
                  if arm in flew and flew[arm] != sha]
    for result in outcome.results:
        arm = result.spec.name
        mismatches += _differences(arm, stored[arm], fresh[arm], _metrics_of_run(result))
    report.atomic_write_text(outcome.study_dir / "rerun.json", json.dumps(
        {"campaign": campaign.name, "campaign_complete": read_complete(d) is not None,
         "sample": sample, "seed": seed, "draws": draws,
         "matches": not mismatches, "mismatches": mismatches}, indent=2) + "\n")
    return RerunOutcome(outcome.study_dir, outcome, tuple(mismatches))
