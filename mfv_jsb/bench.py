"""Speed benchmarks, side by side in one process: ``mfv-jsb bench [--json]``.

Not a test: it measures and prints, absolute figures and ratios. Repetitions are interleaved
(A B C A B C ...) and medians reported, because shared machines are noisy.

- ``bare_jsbsim_step_us``: one plant step of JSBSim alone on the mfv aircraft at trim, nothing
  else (the floor): its :data:`mfv_jsb.plants.jsbsim.SUBSTEPS` ``FGFDMExec.run()`` calls.
- ``closed_jsbsim_step_us``: one closed-loop step on JSBSim with SMC+PPC, guidance, the paper's
  fault case 2, disturbances, morphing and full logging, through :func:`mfv_jsb.loop.simulate.run`:
  (wall of a 140 s run - wall of a 0 s run) / control steps, so set-up and trim are excluded.
- ``closed_jsbsim_parts_us``: that step in parts, measured side by side with it
  (:mod:`mfv_jsb.bench_parts`): ``bare``, ``reads`` (the state), ``pose`` (a logged row's),
  ``writes`` (the inputs), ``control_step`` (the compiled step as the loop calls it) and
  ``driver_rest`` (the closed-loop step less all of these: the driver's own Python).
- ``closed_jsbsim_realistic_step_us`` / ``closed_reduced_realistic_step_us``: the same run with
  ``realism: {profile: realistic}`` (servo and engine lags, sensors, Dryden turbulence and gust,
  panel masses, span rules; docs/realism.md), beside the ideal one.
- ``bare_jsbsim_realistic_step_us``: the bare step of an FDM with the realistic profile's JSBSim
  components on (servo and engine lags, panel masses, span rules): the floor of a realistic run;
  ``ratio_closed_jsbsim_realistic_to_bare`` / ``..._to_bare_realistic``: the realistic closed
  loop against either floor.
- ``closed_jsbsim_milspec_step_us``: the ideal run with JSBSim's own turbulence
  (``turbulence.model: jsbsim_milspec``, the realistic profile's intensity) instead of the shared
  Dryden series; JSBSim only (its Tustin form is refused: it does not fly in JSBSim 1.3.3).
- ``closed_reduced_step_us``: the same on the reduced plant.
- ``jsbsim_sim_s_per_wall_s``: simulated seconds per wall second of that JSBSim run with JSBSim's
  own default integrators at one JSBSim step per plant step (``before``) and with the plant's
  :data:`mfv_jsb.plants.jsbsim.INTEGRATORS` and :data:`mfv_jsb.plants.jsbsim.SUBSTEPS`
  (``after``, Adams-Bashforth 2 on every state group at half the plant step: issue 25), interleaved.
- ``python_jsbsim_step_us`` / ``python_reduced_step_us``: the same run through the Python loop
  (``simulate.run(spec, python=True)``: the loop in Python, each block's compiled kernel called
  from it); ``pid_reduced_step_us``: the plain-Python controller of ``docs/examples`` (its
  step in Python too), the path a controller without a kernel takes.
- ``batch_run_s_per_s``: simulated run-seconds per wall second of :func:`mfv_jsb.loop.batch.run_batch`
  for N runs of 140 s (packing and trim included).
- ``study_wall_s``: scenario1 + scenario2 on JSBSim, files and figures included, through
  :func:`mfv_jsb.studies.study.fly_study` in a fresh process (imports excluded), its runs on the
  cores; ``study_wall_serial_s``: the same one run after another (``workers=1``), measured
  just before (left out, with the reason, if that API is missing).
- ``tune_generation_s``: one generation of ``mfv-jsb tune`` on the shipped
  ``tune-smc-ppc-strict.yaml`` widened to 10 candidates x 20 samples x 5 fault cases = 1000
  reduced runs of 140 s (draws, packing, trims, flying and scoring), in this process.
- ``bare_reduced_batch_1000_run_s_per_s``: the bare reduced plant (RK4 of Eq. 1, the trim's
  inputs held, no controller or logging) for 1000 runs of 140 s over the cores, the floor of the
  batch; ``ratio_bare_reduced_to_closed_batch_1000``: how many times the closed-loop batch is slower.
- ``batch_1000_peak_rss_mb``: peak resident memory of a fresh process flying a 1000-run batch.
- ``compile_cold_s`` / ``compile_warm_s``: a fresh process's import + first reduced run, first
  JSBSim run and first batch, with an empty kernel cache and then with the cache it left.
- ``run_scenario2_cold_s`` / ``run_scenario2_warm_s``: the whole command
  ``mfv-jsb run scenarios/scenario2.yaml --plant reduced`` (figures included), empty cache, then warm
  after ``mfv-jsb warm`` of it (Python's bytecode cached too, as for an installed package:
  :func:`_bytecode_env`);
  ``run_scenario2_warm_no_figures_s``: warm again with ``--no-figures`` (what the figures cost);
  ``numba_floor_s``: a fresh process importing numba and calling one cached one-line kernel (no
  mfv-jsb code), the least a warm command with a numba-compiled loop can take on this machine.
  ``run_scenario2_warm_no_figures_phases_s`` / ``run_scenario2_warm_phases_s``: where the wall of
  a warm command (without / with figures) went (:func:`run_phases`: interpreter, imports, load,
  start_check, runs, figures, summary, exit); ``run_scenario2_warm_no_figures_flying_s``: its
  runs' own wall (pack, trim, loop); ``run_scenario2_warm_no_figures_above_floor_s``:
  ``run_scenario2_warm_no_figures_s`` less ``numba_floor_s`` (what mfv-jsb adds to the least a numba command costs).
- ``frontier_speed_wall_s`` / ``frontier_speed_cpu_s`` / ``frontier_speed_phases_s`` (only with
  ``--frontier``): the whole command ``mfv-jsb frontier scenarios/frontier-speed.yaml --workers 2``
  (bisection, oracle, JSBSim confirmation, outputs), issue 22's <= 3 minutes.
- ``run_scenario2_jsbsim_cold_s`` / ``run_scenario2_reduced_cold_s``: the whole default command
  ``mfv-jsb run scenarios/scenario2.yaml`` (and ``--plant reduced``) with figures after an empty
  cache, on the tier it chose (``..._tier``); ``warm_scenario2_s``: ``mfv-jsb warm`` of it (the
  compile the Python tier saved); ``run_scenario2_jsbsim_warm_s`` / ``..._warm_no_figures_s``:
  the JSBSim command after it (:func:`tier_commands`: the median of 3 rounds, each round's value
  in ``..._reps_s``). ``python_tier_jsbsim_step_us`` /
  ``python_tier_reduced_step_us``: a control step on the Python tier, CPU time.
- ``run_scenario2_jsbsim_warm_floor`` / ``..._floor_s``: the least the warm JSBSim command above
  can take on this machine, measured just after it in each round (:func:`warm_floor`: numba and
  JSBSim imported with one cached kernel, plus scenario2's runs flown bare on the workers);
  ``run_scenario2_jsbsim_warm_no_figures_over_floor``: that command over its floor, the median of
  the rounds' ratios. ``run_scenario2_jsbsim_figures_floor_s``: the least its seven figures take
  (:func:`figures_floor`: their frames, the axes, ticks, labels and titles without the data,
  written with matplotlib and shared over the cores), measured in each round too;
  ``run_scenario2_jsbsim_warm_with_figures_floor_s``: the two floors' sum, the floor of the warm
  command with figures; ``run_scenario2_jsbsim_warm_over_floor``: that command over it.
- ``study_sharing``: scenario2's runs flown bare (:func:`bare_flight`) with one process per run (a
  study's default) and with one per core, interleaved: their medians and ratio.
- ``targets``: issue 23's targets, each with its measured value (:data:`TARGETS`) and, for the
  warm JSBSim commands, the floor (:data:`FLOORS`) and whether the target is above it.
- ``campaign_efficiency``: (steps flown x closed-loop JSBSim step) / (2 x wall time of the whole
  ``mfv-jsb campaign scenarios/campaign-scenario2.yaml --plant jsbsim --max-samples 60 --workers 2``),
  the step measured just before and just after the command (``campaign_step_us``, the medians of
  each; the ratio uses the median of both);
  ``campaign_phases_s``: where that wall went (start-up, flying, figures, summary, exit;
  :func:`campaign_efficiency`), ``campaign_flying_efficiency``: the flying phase's alone,
  ``campaign_efficiency_without_figures``: the whole command's less the figures phase;
  ``campaign_cpu_efficiency``: steps flown x the closed-loop step in CPU seconds / the CPU
  seconds of the command and its workers (``campaign_cpu_s``), the share of the work that is
  flying, steadier than the wall on a shared machine. ``--campaign-samples N`` flies N samples
  instead of 60 (``campaign_efficiency_N``: issue 23 names 60 and 400).
  ``campaign_step_in_run_us`` / ``campaign_efficiency_in_run_N``: the same formula with the step
  as the campaign flew it (its loops' CPU seconds in the workers over their control steps): the
  step and the wall are measured over the same minutes, so the machine's drift, which leaves
  ``campaign_efficiency_N`` open, does not enter it (CPU time: a loop waiting off its core
  counts none of that wait; what two workers sharing a machine's caches cost each other does
  count, as it does in any campaign).
- ``two_worker_ceiling``: the bare JSBSim step of one process alone and of two flying at once
  (:func:`two_worker_ceiling`), and ``campaign_efficiency_ceiling``, alone over at once: the most
  a campaign of the bare plant on two workers scores by ``campaign_efficiency_N``'s formula on
  this machine then (the plant's share of the limit).
- ``campaign_run_overhead``: issue 23's per-run overhead of that campaign, its wall per run
  beyond its loop (:func:`mfv_jsb.bench_parts.run_overhead`: a few samples flown in this
  process, the loops timed inside them), with its parts (a fresh
  FDM, a trim at a new start point, a run's metrics); ``campaign_run_overhead_share``: of a run.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from mfv_jsb import bench_parts

if TYPE_CHECKING:
    from matplotlib.figure import Figure

DURATION_S = 140.0
BATCH_SIZES = (1, 100, 1000)


#: What the ``realism`` of the bench runs may name: a profile, or one of JSBSim's own
#: turbulence models alone (``turbulence.model``; the realistic profile's intensity).
TURBULENCE_OPTIONS = ("jsbsim_milspec",)     # JSBSim's Tustin form is refused (realism.config)


def _realism(name: str):
    from dataclasses import replace

    from mfv_jsb.realism.config import Realism, profile

    if name in TURBULENCE_OPTIONS:
        return Realism(turbulence=replace(profile("realistic").turbulence, model=name))
    return profile(name)


def _spec(plant: str, duration_s: float = DURATION_S, realism: str = "ideal"):
    from mfv_jsb.control import preset
    from mfv_jsb.mission.faults import paper_case
    from mfv_jsb.loop.simulate import RunSpec

    p = preset("smc_ppc", "paper-scenario2")
    return RunSpec(name=f"bench-{plant}", plant=plant, controller="smc_ppc", params=p,
                   envelopes=(p.attitude, p.velocity), faults=paper_case(2), duration_s=duration_s,
                   realism=_realism(realism))


def bare_jsbsim_step(n: int = 14000, realism: str = "ideal") -> float:
    """Seconds per bare JSBSim plant step at trim (:meth:`~mfv_jsb.plants.jsbsim.JSBSimPlant.run_bare`,
    the FDM built outside the timing); ``realism``:
    the FDM with that profile's JSBSim components (servo and engine lags, panel masses, span rules)."""
    from mfv_jsb.plants.jsbsim import JSBSimPlant, trim

    plant = JSBSimPlant(realism=_realism(realism))
    plant.reset(trim(50.0, 3000.0, 0.0))
    step = plant.run_bare
    t0 = time.perf_counter()
    for _ in range(n):
        step()
    return (time.perf_counter() - t0) / n


def closed_loop_step(plant: str, python: bool = False, realism: str = "ideal", cpu: bool = False) -> float:
    """Seconds per closed-loop control step on ``plant`` (set-up and trim subtracted);
    ``python``: through the Python loop; ``realism``: the profile flown; ``cpu``: CPU seconds of
    this process instead of the runs' wall time (steadier on a loaded machine)."""
    from mfv_jsb.loop.simulate import run

    def timed(duration_s: float) -> tuple[float, int]:
        t0 = time.process_time()
        r = run(_spec(plant, duration_s, realism), python=python)
        return (time.process_time() - t0 if cpu else r.wall_s), r.steps

    (full, steps), (empty, _) = timed(DURATION_S), timed(0.0)
    return (full - empty) / steps


def sim_s_per_wall_s(integrators: dict[str, int] | None = None, substeps: int | None = None) -> float:
    """Simulated seconds per wall second of the closed-loop JSBSim run of :func:`closed_loop_step`
    with ``integrators`` on every FDM (``{}``: JSBSim's defaults; None: the plant's own) and
    ``substeps`` JSBSim steps per plant step (None: the plant's own)."""
    from mfv_jsb.plants import jsbsim as jsb

    saved = jsb.INTEGRATORS, jsb.SUBSTEPS
    jsb.INTEGRATORS = saved[0] if integrators is None else integrators
    jsb.SUBSTEPS = saved[1] if substeps is None else substeps
    try:
        return _spec("jsbsim").dt_control_s / closed_loop_step("jsbsim")
    finally:
        jsb.INTEGRATORS, jsb.SUBSTEPS = saved


def pid_step() -> float:
    """Seconds per control step of the docs/examples plain-Python PID on the reduced plant."""
    from dataclasses import replace

    from mfv_jsb.control.registry import resolve
    from mfv_jsb.loop.simulate import run
    from mfv_jsb.vehicle import paths

    folder = (str(paths.project_root() / "scenarios"),)
    name = "../docs/examples/pitch_speed_pid.py:PitchSpeedPID"
    base = replace(_spec("reduced"), controller=name, search_path=folder,
                   params=resolve(name, folder).presets["default"])
    full, empty = run(base), run(replace(base, duration_s=0.0))
    return (full.wall_s - empty.wall_s) / full.steps


def batch_throughput(n_runs: int) -> float:
    """Simulated run-seconds per wall second of a batch of ``n_runs`` runs of 140 s, its rows over
    numba's threads (the parallel loop, as a batch flies once that loop is compiled)."""
    from mfv_jsb.loop.batch import run_batch

    t0 = time.perf_counter()
    run_batch([_spec("reduced")] * n_runs, parallel=True)
    return n_runs * DURATION_S / (time.perf_counter() - t0)


def _bare_reduced_kernel():
    """The bare reduced plant as a batch kernel (built on first use: it compiles)."""
    from mfv_jsb import jit
    from mfv_jsb.plants.reduced import rk4_kernel

    if "bare" not in _BARE:
        def bare(A, P, X, U, n_steps, dt):
            for i in jit.prange(P.shape[0]):
                V, alpha, theta, q, h = X[i, 0], X[i, 1], X[i, 2], X[i, 3], X[i, 4]
                for _ in range(n_steps):
                    V, alpha, theta, q, h = rk4_kernel(A, P[i], 0, dt, V, alpha, theta, q, h,
                                                       U[i, 0], U[i, 1], U[i, 2], 0.0, 0.0)
                X[i, 0], X[i, 1], X[i, 2], X[i, 3], X[i, 4] = V, alpha, theta, q, h
        # [choice] not cached (a function built here has no file of its own); compiled once per
        # bench, before it is timed
        _BARE["bare"] = __import__("numba").njit(parallel=True)(bare) if jit.ENABLED else bare
    return _BARE["bare"]


_BARE: dict = {}


def bare_reduced_batch(n_runs: int) -> float:
    """Simulated run-seconds per wall second of ``n_runs`` bare reduced-plant runs of 140 s: the
    RK4 of Eq. 1 with the trim inputs held (no controller, guidance, faults or logging), over
    the runs in parallel as the batch is: the floor of :func:`batch_throughput`."""
    import numpy as np

    from mfv_jsb.vehicle import aero as aero_mod
    from mfv_jsb.vehicle.model import ReducedModel

    aero = aero_mod.load_aircraft()
    model = ReducedModel(aero)
    tr = model.trim(50.0, 3000.0, 0.0)
    P = np.tile(np.asarray(model.params, dtype=float), (n_runs, 1))
    X0 = np.tile(np.array(tr.state(), dtype=float), (n_runs, 1))
    U = np.tile(np.array([tr.delta_e, tr.throttle, 0.0]), (n_runs, 1))
    fly, dt = _bare_reduced_kernel(), 0.01
    fly(aero.packed, P, X0.copy(), U, 1, dt)                   # compile outside the timing
    X = X0.copy()
    t0 = time.perf_counter()
    fly(aero.packed, P, X, U, round(DURATION_S / dt), dt)
    return n_runs * DURATION_S / (time.perf_counter() - t0)


_CHILD_STUDY = """
import sys, time
from pathlib import Path
from mfv_jsb.studies.scenario import load_study
from mfv_jsb.studies.study import fly_study
import mfv_jsb.results.plots
t0 = time.perf_counter()
for f in sys.argv[3:]:
    fly_study(load_study(f), Path(sys.argv[1]), workers=int(sys.argv[2]) or None)
print(time.perf_counter() - t0)
"""


def study_wall(workers: int | None = None) -> float | str:
    """Wall seconds of scenario1 + scenario2 (figures included) on ``workers`` (default: the
    cores), or why it cannot be measured.

    [choice] In a fresh process, its modules imported before the clock starts: this one has
    launched numba's threads (the batches), after which a study is not forked
    (:func:`mfv_jsb.results.forked.fork_safe`) and its runs would fly one after another.
    """
    try:
        from mfv_jsb.studies.study import fly_study  # noqa: F401 - is the API there?
    except ImportError as exc:
        return f"not measured: {exc}"
    from mfv_jsb.vehicle import paths

    files = [paths.project_root() / "scenarios" / f"scenario{i}.yaml" for i in (1, 2)]
    missing = [str(f) for f in files if not f.exists()]
    if missing:
        return f"not measured: missing {', '.join(missing)}"
    with tempfile.TemporaryDirectory() as out:
        return _child(_CHILD_STUDY, {"MPLBACKEND": "Agg"}, (out, str(workers or 0), *map(str, files)))


TUNE_CANDIDATES, TUNE_SAMPLES = 10, 20


def tune_generation() -> tuple[float, int]:
    """(wall seconds, runs) of one tuning generation of >= 1000 reduced runs of 140 s."""
    from dataclasses import replace

    from mfv_jsb.studies.tune import Workers, evaluate, gains_at
    from mfv_jsb.studies.tune_spec import load_tuning
    from mfv_jsb.vehicle import paths

    tuning = load_tuning(paths.project_root() / "scenarios" / "tune-smc-ppc-strict.yaml")
    tuning = replace(tuning, training=replace(tuning.training, samples=TUNE_SAMPLES))
    candidates = [gains_at(tuning, [(j + 0.5) / TUNE_CANDIDATES] * len(tuning.gains))
                  for j in range(TUNE_CANDIDATES)]
    t0 = time.perf_counter()
    evaluate(tuning, Workers(None, 1, 0), candidates)
    return time.perf_counter() - t0, TUNE_CANDIDATES * TUNE_SAMPLES * len(tuning.runs)


_CHILD_BATCH = """
import resource, sys
from mfv_jsb.bench import _spec
from mfv_jsb.loop.batch import run_batch
r = run_batch([_spec("reduced")] * 1000)
assert r.ok.all()
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)
"""
_CHILD_COMPILE = """
import time
t0 = time.perf_counter()
from mfv_jsb.bench import _spec
from mfv_jsb.loop.batch import run_batch
from mfv_jsb.loop.simulate import run
run(_spec("reduced", 1.0)); run(_spec("jsbsim", 1.0)); run_batch([_spec("reduced", 1.0)] * 2)
print(time.perf_counter() - t0)
"""


def _child(code: str, env: dict[str, str] | None = None, args: tuple[str, ...] = ()) -> float:
    out = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, check=True,
                         env={**os.environ, **(env or {})})
    return float(out.stdout.strip().splitlines()[-1])


def _command_wall(argv: list[str], env: dict[str, str], cwd: str) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "mfv_jsb.cli", *argv], capture_output=True, check=True,
                   env={**os.environ, **env}, cwd=cwd)
    return time.perf_counter() - t0


def _bytecode_env() -> dict[str, str]:
    """Environment for a child whose Python bytecode is cached where Python keeps it (the
    libraries' as pip wrote it, the package's written by the first command and read by the next),
    as it is for an installed package or a checkout.

    [choice] An environment with ``PYTHONDONTWRITEBYTECODE`` set (this project's machine has it)
    compiles every mfv-jsb module from source in every process (54 modules, 0.07 s of a warm
    ``run``), which no installed copy does; the start-up figures are of the installed case.
    Until 2026-12-21 the bytecode went to a fresh ``PYTHONPYCACHEPREFIX``, where Python also
    looks for the libraries' bytecode: the first command compiled numpy, scipy, matplotlib and
    numba from source (2.5 s of a cold ``validate``, about 8 s of the cold ``run``), which no
    user's first command does.
    """
    return {"PYTHONDONTWRITEBYTECODE": ""}


def tier_commands(reps: int = 3) -> dict:
    """The default command ``mfv-jsb run scenarios/scenario2.yaml`` (JSBSim) and its
    ``--plant reduced``, whole commands with figures, after an empty compile cache (both fly on
    the Python tier, :mod:`mfv_jsb.loop.tier`); ``mfv-jsb warm scenarios/scenario2.yaml``
    (compiles its three JSBSim loops); then the JSBSim command warm, with figures and with
    ``--no-figures``, each round followed by its floor (:func:`warm_floor`). Each with the tier
    its ``-v`` line named.

    [choice] ``reps`` rounds, each command once a round (a cold one with a cache of its own),
    and the median of each: one of each had been taken, and this machine's speed moves by up to
    2x within a minute (2026-12-21 05:40 UTC: a floor of 2.60 s beside a warm command of 2.27 s
    measured a minute before it). ``..._reps_s``: every round's value; the floor's parts are
    the medians of theirs, ``floor_s`` the median of the rounds' sums;
    ``run_scenario2_jsbsim_warm_no_figures_over_floor``: the median of the rounds' ratios,
    what mfv-jsb adds to the least such a command takes, as a factor the drift cancels from."""
    import statistics

    from mfv_jsb.vehicle import paths

    root = paths.project_root()
    scenario = str(root / "scenarios" / "scenario2.yaml")
    times: dict[str, list[float]] = {}
    tiers: dict[str, str] = {}
    floors: list[dict[str, float]] = []
    frames: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:

        def env_of(cache: str) -> dict[str, str]:
            return {"MFV_JSB_CACHE_DIR": os.path.join(tmp, cache), "MPLBACKEND": "Agg", **_bytecode_env()}

        def timed(key: str, argv: list[str], cache: str = "cache") -> None:
            env = env_of(cache)
            t0 = time.perf_counter()
            r = subprocess.run([sys.executable, "-m", "mfv_jsb.cli", *argv, "-v"], capture_output=True,
                               text=True, check=True, env={**os.environ, **env}, cwd=tmp)
            times.setdefault(key, []).append(time.perf_counter() - t0)
            tier = [line.split()[1] for line in r.stderr.splitlines() if line.startswith("tier: ")]
            if tier:
                tiers.setdefault(key.removesuffix("_s") + "_tier", tier[0])

        run = ["run", scenario, "--out", os.path.join(tmp, "out"), "--force"]
        for i in range(reps):
            timed("run_scenario2_jsbsim_cold_s", run, f"cold-jsbsim-{i}")
            timed("run_scenario2_reduced_cold_s", [*run, "--plant", "reduced"], f"cold-reduced-{i}")
        timed("warm_scenario2_s", ["warm", scenario])
        for _ in range(reps):
            timed("run_scenario2_jsbsim_warm_s", run)
            timed("run_scenario2_jsbsim_warm_no_figures_s", [*run, "--no-figures"])
            floors.append(warm_floor())                 # just after the warm commands it bounds
            frames.append(figures_floor(env_of("cache"))["floor_s"])
    out: dict = {key: statistics.median(v) for key, v in times.items()}
    out.update(tiers)
    out.update({key.removesuffix("_s") + "_reps_s": v for key, v in times.items() if len(v) > 1})
    floor = {part: statistics.median(f[part] for f in floors) for part in floors[0]}
    out["run_scenario2_jsbsim_warm_floor"] = floor
    out["run_scenario2_jsbsim_warm_floor_s"] = floor["floor_s"]
    out["run_scenario2_jsbsim_warm_no_figures_over_floor"] = statistics.median(
        t / f["floor_s"] for t, f in zip(times["run_scenario2_jsbsim_warm_no_figures_s"], floors))
    with_figures = [f["floor_s"] + g for f, g in zip(floors, frames)]
    out["run_scenario2_jsbsim_figures_floor_s"] = statistics.median(frames)
    out["run_scenario2_jsbsim_warm_with_figures_floor_s"] = statistics.median(with_figures)
    out["run_scenario2_jsbsim_warm_over_floor"] = statistics.median(
        t / f for t, f in zip(times["run_scenario2_jsbsim_warm_s"], with_figures))
    return out


def python_tier_step(plant: str) -> float:
    """Seconds per control step of scenario2's SMC+PPC run on the Python tier (every kernel's
    plain function, :func:`mfv_jsb.jit.use_python`), CPU time of this process (the estimate
    :data:`mfv_jsb.loop.tier.PYTHON_US` is of CPU: the runs share the cores)."""
    from mfv_jsb import jit
    from mfv_jsb.loop.simulate import run

    with jit.python_path():
        spec = _spec(plant, 20.0)
        run(_spec(plant, 0.0))
        t0 = time.process_time()
        r = run(spec)
        return (time.process_time() - t0) / r.steps


#: The targets of issue 23 the bench reports: key, bound, "max" (measured <= bound) or "min".
TARGETS = (("run_scenario2_jsbsim_cold_s", 5.0, "max"), ("run_scenario2_reduced_cold_s", 5.0, "max"),
           ("run_scenario2_jsbsim_warm_s", 2.5, "max"), ("run_scenario2_jsbsim_warm_no_figures_s", 1.0, "max"),
           ("ratio_closed_jsbsim_to_bare", 1.5, "max"), ("campaign_efficiency_60", 0.8, "min"),
           ("campaign_efficiency_400", 0.9, "min"), ("campaign_efficiency_in_run_60", 0.8, "min"),
           ("campaign_efficiency_in_run_400", 0.9, "min"), ("campaign_run_overhead_share", 0.05, "max"),
           ("ratio_bare_reduced_to_closed_batch_1000", 2.0, "max"), ("frontier_speed_wall_s", 180.0, "max"))


#: [choice] How far the closed-loop step measured before and after the campaign may lie apart
#: (the larger over the smaller) for its efficiency to count as measured.
MAX_STEP_DRIFT = 1.2


#: The measured floor of each target that has one (:func:`warm_floor`, with figures plus
#: :func:`figures_floor`): the least any program flying those runs with a numba-compiled loop
#: (and writing their figures with matplotlib) takes on this machine at that time.
FLOORS = {"run_scenario2_jsbsim_warm_s": "run_scenario2_jsbsim_warm_with_figures_floor_s",
          "run_scenario2_jsbsim_warm_no_figures_s": "run_scenario2_jsbsim_warm_floor_s"}
#: The measured ceiling of each target that has one (:func:`two_worker_ceiling`): the most a
#: campaign of the bare plant on two workers scores by issue 11's formula on this machine then.
CEILINGS = {"campaign_efficiency_60": "campaign_efficiency_ceiling",
            "campaign_efficiency_400": "campaign_efficiency_ceiling"}


def targets(r: dict) -> dict:
    """Each measured target of :data:`TARGETS`: {key: {measured, target, met}}; ``met`` is None
    (open) for a campaign whose step drifted more than :data:`MAX_STEP_DRIFT` under it; with
    ``floor`` (:data:`FLOORS`) or ``ceiling`` (:data:`CEILINGS`) where one was measured, and
    ``reachable`` False when it is itself past the target (no code can meet it on this machine
    now)."""
    out = {}
    for key, bound, kind in TARGETS:
        v = r.get(key)
        if isinstance(v, float):
            met = v <= bound if kind == "max" else v >= bound
            if (key.startswith("campaign_efficiency_") and "in_run" not in key
                    and r.get("campaign_step_drift", 1.0) > MAX_STEP_DRIFT):
                met = None
            out[key] = {"measured": v, "target": f"{'<=' if kind == 'max' else '>='} {bound:g}", "met": met}
            floor, ceiling = r.get(FLOORS.get(key, "")), r.get(CEILINGS.get(key, ""))
            if isinstance(floor, float):
                out[key].update(floor=floor, reachable=floor <= bound)
            if isinstance(ceiling, float):
                out[key].update(ceiling=ceiling, reachable=ceiling >= bound)
    return out


def run_command_times() -> tuple[float, float, float, dict, dict]:
    """(cold, warm, warm with ``--no-figures``) wall seconds of
    ``mfv-jsb run scenarios/scenario2.yaml --plant reduced`` (the whole command), then the
    :func:`run_phases` of a warm command with ``--no-figures`` and of one with figures.

    [choice] Warm is after ``mfv-jsb warm scenarios/scenario2.yaml --plant reduced``: the cold
    command flies on the Python tier and compiles nothing (:mod:`mfv_jsb.loop.tier`), so until
    2026-12-21 these "warm" commands were second runs on the Python tier."""
    from mfv_jsb.vehicle import paths

    root = paths.project_root()
    with tempfile.TemporaryDirectory() as tmp:
        env = {"MFV_JSB_CACHE_DIR": os.path.join(tmp, "cache"), "MPLBACKEND": "Agg", **_bytecode_env()}
        scenario = str(root / "scenarios" / "scenario2.yaml")
        argv = ["run", scenario, "--plant", "reduced", "--out", os.path.join(tmp, "out")]
        cold = _command_wall(argv, env, tmp)
        _command_wall(["warm", scenario, "--plant", "reduced"], env, tmp)
        return (cold, _command_wall(argv, env, tmp), _command_wall([*argv, "--no-figures"], env, tmp),
                run_phases([*argv, "--no-figures"], env, tmp), run_phases(argv, env, tmp))


#: The phases of one ``mfv-jsb run`` command (:func:`run_phases`), in order.
RUN_PHASES = ("interpreter", "imports", "load", "start_check", "runs", "figures", "summary", "exit")

# [choice] The command itself in a child, through cli.main with its usual exit, the public
# functions it calls wrapped to note the time (no timing code in the command): the start check
# and fly_study; inside fly_study only its files' times are read, so the phases stay right
# whichever way it flies its runs (one after another or in workers).
_CHILD_RUN_PHASES = """
import json, sys, time
at = {"start": time.time()}
from mfv_jsb import cli
from mfv_jsb.studies import study
at["imported"] = time.time()
check_start, fly_study = study.check_start, study.fly_study

def timed_check(*args, **kwargs):
    at.setdefault("check", time.time())
    out = check_start(*args, **kwargs)
    at["checked"] = time.time()
    return out

def timed_fly(*args, **kwargs):
    out = fly_study(*args, **kwargs)
    at["flown"] = time.time()
    at["runs"] = max(f.stat().st_mtime for r in out.results for f in (out.study_dir / r.spec.name).iterdir())
    drawn = list((out.study_dir / "figures").glob("*"))
    at["figures"] = max((f.stat().st_mtime for f in drawn), default=at["runs"])
    at["flying"] = sum(r.wall_s for r in out.results)
    return out

study.check_start, study.fly_study = timed_check, timed_fly
code = cli.main(sys.argv[1:])
print("phases " + json.dumps(at))
cli._exit_now(code)
"""


def run_phases(argv: list[str], env: dict[str, str], cwd: str) -> dict:
    """Where the wall of one ``mfv-jsb run`` command (``argv``) goes, in seconds.

    ``phases`` (:data:`RUN_PHASES`, summing to ``wall``): ``interpreter`` until the command's
    first statement, ``imports`` its modules, ``load`` parsing the arguments and the scenario,
    ``start_check`` :func:`mfv_jsb.studies.study.check_start` (the first kernel-cache loads and
    the trims), ``runs`` until the last run's files (flying, metrics, writing), ``figures`` until
    the newest figure, ``summary`` until fly_study returned (summary and completion record),
    ``exit`` the printing and the exit. ``flying``: the runs' own wall (:attr:`RunResult.wall_s`,
    packing, trim and loop) summed, part of ``runs``.
    """
    t0 = time.time()
    out = subprocess.run([sys.executable, "-c", _CHILD_RUN_PHASES, *argv], capture_output=True,
                         text=True, check=True, env={**os.environ, **env}, cwd=cwd)
    wall = time.time() - t0
    at = json.loads(out.stdout.splitlines()[-1].removeprefix("phases "))
    edges = [t0, at["start"], at["imported"], at["check"], at["checked"], at["runs"], at["figures"],
             at["flown"], t0 + wall]
    return {"phases": dict(zip(RUN_PHASES, (b - a for a, b in zip(edges, edges[1:])))),
            "wall": wall, "flying": at["flying"]}


_FLOOR_KERNEL = "import numba\n\n@numba.njit(cache=True)\ndef f(x):\n    return x + 1.0\n"


def numba_floor(also: str = "") -> float:
    """Wall seconds of a fresh interpreter that imports numba and calls one cached one-line
    kernel: what any warm command whose loop is compiled by numba costs before its own work;
    ``also``: a module it imports too (``jsbsim``: the least a JSBSim command loads)."""
    with tempfile.TemporaryDirectory() as tmp:
        Path(tmp, "floor_kernel.py").write_text(_FLOOR_KERNEL)
        imports = ", ".join(m for m in ("numpy", also, "floor_kernel") if m)
        argv = [sys.executable, "-c", f"import {imports}; floor_kernel.f(1.0)"]
        env = {**os.environ, "NUMBA_CACHE_DIR": os.path.join(tmp, "cache"), "PYTHONPATH": tmp,
               **_bytecode_env()}
        subprocess.run(argv, check=True, env=env, cwd=tmp)        # compiles and caches
        t0 = time.perf_counter()
        subprocess.run(argv, check=True, env=env, cwd=tmp)
        return time.perf_counter() - t0


# The runs' bare plant steps on forked workers as a study shares them out (argv[1]: [[dt_plant,
# plant steps, V0, h0, xi0]]; argv[2]: "run" or "core"); the trims are found first, outside the
# clock, each run's fresh FDM inside it, as a study's run pays it.
_CHILD_BARE_FLIGHT = """
import json, sys, time
from mfv_jsb.plants.jsbsim import JSBSimPlant, trim
from mfv_jsb.results.forked import default_workers, map_forked, per_job_workers
runs, share = json.loads(sys.argv[1]), sys.argv[2]
trims = [trim(V, h, xi) for _, _, V, h, xi in runs]

def fly(i):
    dt, n = runs[i][0], runs[i][1]
    plant = JSBSimPlant(dt)
    plant.reset(trims[i])
    step = plant.run_bare
    for _ in range(n):
        step()
    return n

t0 = time.perf_counter()
map_forked(fly, range(len(runs)), (per_job_workers if share == "run" else default_workers)(len(runs)))
print(time.perf_counter() - t0)
"""


def bare_flight(study_file: str = "scenario2.yaml", share: str = "run") -> float:
    """Wall seconds of the JSBSim runs of a shipped study flown bare (each run's plant steps,
    :meth:`~mfv_jsb.plants.jsbsim.JSBSimPlant.run_bare`, from its trim, with a fresh FDM) in a
    fresh process, on forked workers as :func:`mfv_jsb.studies.study.fly_study` shares the runs
    out (``share`` "run": one process per run, :func:`~mfv_jsb.results.forked.per_job_workers`;
    "core": one per core, the default until 2026-12-21): what the flying of that study costs
    on this machine before any controller, logging or file."""
    from mfv_jsb.loop.simulate import start_point
    from mfv_jsb.studies.scenario import load_study
    from mfv_jsb.vehicle import paths

    study = load_study(paths.project_root() / "scenarios" / study_file)
    runs = [[s.dt_plant_s, round(s.duration_s / s.dt_plant_s), *start_point(s)] for s in study.runs]
    return _child(_CHILD_BARE_FLIGHT, {}, (json.dumps(runs), share))


def _interleaved_medians(measures: dict[str, Callable[[], float]], reps: int) -> dict[str, float]:
    """Each of ``measures`` taken once a round, in the order given, ``reps`` rounds: the median
    of each (side by side, so the machine's drift falls on all of them alike)."""
    import statistics

    values: dict[str, list[float]] = {name: [] for name in measures}
    for _ in range(reps):
        for name, take in measures.items():
            values[name].append(take())
    return {name: statistics.median(v) for name, v in values.items()}


def study_sharing(reps: int = 5) -> dict[str, float]:
    """:func:`bare_flight` of scenario2 (three runs) with one process per run and with one per core,
    interleaved ``reps`` times: the medians and ``ratio`` (per run over per core; below 1 where
    the runs do not divide evenly over the cores)."""
    med = _interleaved_medians({"run": lambda: bare_flight(share="run"),
                                "core": lambda: bare_flight(share="core")}, reps)
    return {"per_run_s": med["run"], "per_core_s": med["core"], "ratio": med["run"] / med["core"]}


def warm_floor() -> dict[str, float]:
    """The least a warm ``mfv-jsb run scenarios/scenario2.yaml --no-figures`` (JSBSim) can take on
    this machine, measured in parts: ``numba_jsbsim_s`` (a fresh interpreter importing numba and
    JSBSim and calling one cached kernel, :func:`numba_floor`) and ``bare_flight_s`` (its runs'
    bare plant steps on the workers, :func:`bare_flight`); ``floor_s`` their sum. No program
    flying these runs through JSBSim with a numba-compiled loop on this machine, now, is faster."""
    numba_jsbsim, flight = numba_floor("jsbsim"), bare_flight()
    return {"numba_jsbsim_s": numba_jsbsim, "bare_flight_s": flight, "floor_s": numba_jsbsim + flight}


def figure_frame(fig: Figure) -> Figure:
    """``fig`` reduced to its frame, in place: every axes keeps its limits, ticks, labels and
    title, the figure its title; what the runs drew (lines, collections, patches, texts and
    legends) is removed. Returns ``fig``."""
    for ax in fig.axes:
        ax.set_xlim(ax.get_xlim())                  # the limits the data gave, held
        ax.set_ylim(ax.get_ylim())
        for artist in (*ax.lines, *ax.collections, *ax.patches, *ax.texts):
            artist.remove()
        if ax.get_legend() is not None:
            ax.get_legend().remove()
    return fig


def shared_floor(seconds: list[float], workers: int) -> float:
    """The least wall in which ``workers`` processes finish jobs of these ``seconds``, however
    they share them out: the longest job, or the total over the workers if that is more."""
    return max(max(seconds), sum(seconds) / max(1, min(workers, len(seconds))))


# A child writing the frames of a shipped study's figures (argv[1]: the study file, argv[2]: the
# folder): its runs flown first (compiled from the cache it is given), outside the clock.
_CHILD_FIGURE_FRAMES = """
import json, sys
from mfv_jsb import bench
print(json.dumps(bench.figure_frame_times(sys.argv[1], sys.argv[2])))
"""


def figure_frame_times(study_file: str, out_dir: str) -> list[float]:
    """Seconds to write (:func:`mfv_jsb.results.plots.write_figure`: PNG and PDF) the frame
    (:func:`figure_frame`) of each figure a shipped study draws, one after another in this
    process; the runs flown and each figure drawn whole before its clock starts."""
    from mfv_jsb.loop.simulate import run
    from mfv_jsb.results import plots
    from mfv_jsb.results.report import study_kind
    from mfv_jsb.studies.scenario import load_study
    from mfv_jsb.vehicle import paths

    study = load_study(paths.project_root() / "scenarios" / study_file)
    results = [run(spec) for spec in study.runs]
    numbering = study_kind(results)
    times = []
    for key, runs in plots.study_figure_list(results):
        number = plots.figure_number(key, numbering)
        frame = figure_frame(plots.figure(key, runs, number=number, study_name=study.name))
        t0 = time.perf_counter()
        plots.write_figure(frame, Path(out_dir) / plots.figure_name(key, numbering))
        times.append(time.perf_counter() - t0)
    return times


def figures_floor(env: dict[str, str], study_file: str = "scenario2.yaml") -> dict:
    """The least the figures of a shipped study's ``mfv-jsb run`` take on this machine now: the
    frames of its figures (:func:`figure_frame_times`, in a fresh process given ``env``), shared
    out over the cores as the command shares its figures (:func:`shared_floor`). ``frames_s``:
    each frame's seconds; ``floor_s``: the floor.

    [choice] A frame is the figure's own axes, ticks, labels and titles, with no data: drawing
    and writing those is about three quarters of a whole figure's time with matplotlib
    (2026-12-21), so no copy of these figures (PNG and PDF, as the output contract has them)
    written with matplotlib is faster; building the figure is not counted."""
    from mfv_jsb.results.forked import cores

    with tempfile.TemporaryDirectory() as tmp:
        out = subprocess.run([sys.executable, "-c", _CHILD_FIGURE_FRAMES, study_file, tmp],
                             capture_output=True, text=True, check=True, env={**os.environ, **env})
    frames = json.loads(out.stdout.strip().splitlines()[-1])
    return {"frames_s": frames, "floor_s": shared_floor(frames, cores())}


CAMPAIGN_WORKERS = 2

# A child timing the bare JSBSim step (argv[1]: calls of bench.bare_jsbsim_step) once the parent
# says go on its stdin, so that two such children fly their steps at the same time.
_CHILD_BARE_STEPS = """
import statistics, sys
from mfv_jsb import bench
bench.bare_jsbsim_step(2000)                      # FDM loaded, trim in the memo
print("ready", flush=True)
sys.stdin.readline()
print(statistics.median(bench.bare_jsbsim_step() for _ in range(int(sys.argv[1]))), flush=True)
"""


def _bare_steps_at_once(processes: int, calls: int = 5) -> float:
    """The bare JSBSim step (seconds, the mean of the processes' medians of ``calls`` runs of
    :func:`bare_jsbsim_step`) of ``processes`` fresh processes flying at the same time."""
    children = [subprocess.Popen([sys.executable, "-c", _CHILD_BARE_STEPS, str(calls)], stdin=subprocess.PIPE,
                                 stdout=subprocess.PIPE, text=True) for _ in range(processes)]
    steps: list[float] = []
    try:
        for c in children:
            if c.stdout.readline().strip() != "ready":
                raise RuntimeError("a bare-step child did not start")
        for c in children:
            c.stdin.write("go\n")
            c.stdin.flush()
        steps = [float(c.stdout.readline()) for c in children]
    finally:
        for c in children:
            if len(steps) < len(children):        # failed: none is left waiting for its go
                c.kill()
            c.wait()
    return sum(steps) / len(steps)


def two_worker_ceiling(reps: int = 3) -> dict[str, float]:
    """The bare JSBSim step of one process alone and of :data:`CAMPAIGN_WORKERS` processes flying
    at once (fresh processes, interleaved ``reps`` times, medians), and ``ceiling``: alone over
    at once. Issue 11's formula sets a campaign's steps against the step of one loop alone; two
    of JSBSim's own loops at once on this machine each step this much slower, so a campaign of
    the bare plant on two workers cannot score above ``ceiling`` by that formula, whatever its
    overhead, and a closed loop that slows as its plant does cannot either (it is the plant's
    share of the limit: the controller's share is not in it). ``campaign_efficiency_in_run_N``
    divides by the step as flown and has no such ceiling."""
    med = _interleaved_medians({"alone": lambda: _bare_steps_at_once(1),
                                "together": lambda: _bare_steps_at_once(CAMPAIGN_WORKERS)}, reps)
    return {"alone_us": med["alone"] * 1e6, "together_us": med["together"] * 1e6,
            "ceiling": med["alone"] / med["together"]}


#: Samples (x 3 arms) :func:`mfv_jsb.bench_parts.run_overhead` flies in the bench's process.
RUN_OVERHEAD_SAMPLES = 3


#: The frontier :func:`frontier_command` times (issue 22: <= 3 minutes, oracle included).
FRONTIER_FILE = "frontier-speed.yaml"


def frontier_command(workers: int = CAMPAIGN_WORKERS) -> dict:
    """Fly the shipped :data:`FRONTIER_FILE` as a command on ``workers`` workers (bisection,
    oracle and JSBSim confirmation): its wall and CPU seconds, and the wall of each phase from
    the records' modification times (``bisection`` until ``evaluations.jsonl``, ``oracle`` until
    ``oracle.jsonl``, ``jsbsim`` until ``jsbsim.jsonl``, ``outputs`` until ``complete.json``)."""
    from mfv_jsb.vehicle import paths

    path = paths.project_root() / "scenarios" / FRONTIER_FILE
    with tempfile.TemporaryDirectory() as tmp:
        argv = ["frontier", str(path), "--workers", str(workers), "--out", tmp]
        t0, cpu0 = time.time(), _children_cpu()
        wall = _command_wall(argv, {"MPLBACKEND": "Agg"}, tmp)
        cpu = _children_cpu() - cpu0
        d = Path(tmp) / path.stem
        at = {name: (d / f).stat().st_mtime - t0 if (d / f).exists() else None for name, f in
              (("bisection", "evaluations.jsonl"), ("oracle", "oracle.jsonl"), ("jsbsim", "jsbsim.jsonl"),
               ("outputs", "complete.json"))}
    phases, last = {}, 0.0
    for name, t in at.items():
        if t is not None:
            phases[name], last = t - last, t
    return {"wall_s": wall, "cpu_s": cpu, "phases_s": phases}


# [choice] The campaign command in a child whose JSBSim loop (simulate.fly_jsbsim, inherited by
# the forked pool's workers) notes each run's control steps and the CPU seconds of its loop in
# LOOPS/<pid>.txt: the closed-loop step while the campaign flew, on the machine as it was then.
_CHILD_TIMED_LOOPS = """
import os, sys, time
import mfv_jsb.loop.simulate as S
from mfv_jsb import cli
loops, fly = sys.argv[1], S.fly_jsbsim

def timed(*args):
    c0 = time.process_time()
    out = fly(*args)
    cpu = time.process_time() - c0
    with open(os.path.join(loops, f"{os.getpid()}.txt"), "a") as f:
        f.write(f"{out[1] + 1} {cpu!r}\\n")
    return out

S.fly_jsbsim = timed
cli._exit_now(cli.main(sys.argv[2:]))
"""


def campaign_command(samples: int = 60) -> dict:
    """Fly ``samples`` samples of the JSBSim campaign on 2 workers as a command: its wall, CPU, steps,
    where the wall went, and the closed-loop step as it flew.

    Phases, from the command's start and the files' modification times: ``startup`` until the
    campaign folder is prepared (imports, loading the campaign, starting the workers), ``flying``
    until the last row (kernel-cache loads, trims, flying), ``figures`` until the newest file in
    ``figures/`` (reading the rows back and the figures), ``summary`` until ``summary.md`` (the
    tables, JSON and Markdown), ``exit`` until the process ended. ``in_run_step_s``: the CPU
    seconds of the runs' loops over their control steps, in the workers (:data:`_CHILD_TIMED_LOOPS`).
    """
    import csv

    from mfv_jsb.vehicle import paths

    root = paths.project_root()
    with tempfile.TemporaryDirectory() as tmp:
        loops = Path(tmp, "loops")
        loops.mkdir()
        argv = ["campaign", str(root / "scenarios" / "campaign-scenario2.yaml"), "--plant", "jsbsim",
                "--max-samples", str(samples), "--workers", str(CAMPAIGN_WORKERS), "--out", tmp]
        t0, cpu0 = time.time(), _children_cpu()
        subprocess.run([sys.executable, "-c", _CHILD_TIMED_LOOPS, str(loops), *argv], capture_output=True,
                       check=True, env={**os.environ, "MPLBACKEND": "Agg"}, cwd=tmp)
        wall = time.time() - t0
        cpu = _children_cpu() - cpu0
        d = Path(tmp) / "campaign-scenario2"
        with open(d / "results.csv") as f:
            steps = sum(int(row["steps"]) for row in csv.DictReader(f))
        at = [(d / name).stat().st_mtime - t0 for name in ("manifest.json", "results.csv", "summary.md")]
        drawn = list((d / "figures").iterdir()) if (d / "figures").is_dir() else []
        figures = max((p.stat().st_mtime - t0 for p in drawn), default=at[1])
        flown = [line.split() for f in loops.iterdir() for line in f.read_text().splitlines()]
    phases = {"startup": at[0], "flying": at[1] - at[0], "figures": figures - at[1],
              "summary": at[2] - figures, "exit": wall - at[2]}
    loop_steps, loop_cpu = sum(int(n) for n, _ in flown), sum(float(c) for _, c in flown)
    return {"wall_s": wall, "cpu_s": cpu, "steps": steps, "phases_s": phases,
            "in_run_step_s": loop_cpu / loop_steps if loop_steps else math.nan}


def campaign_efficiency(command: dict, step_s: float, step_cpu_s: float | None = None) -> dict:
    """Issue 11's efficiency of a :func:`campaign_command`: (steps flown x ``step_s``) / (2 x
    wall of the whole command); ``flying_efficiency``: of the flying phase alone;
    ``efficiency_without_figures``: the whole command's with the figures phase taken out (what
    it would be if the figures cost nothing).

    ``cpu_efficiency`` (with ``step_cpu_s``, the step in CPU seconds): steps flown x
    ``step_cpu_s`` / the CPU seconds of the whole command and its workers: the share of the
    work that is flying, which a loaded machine does not distort as it does the wall.
    """
    useful = command["steps"] * step_s / CAMPAIGN_WORKERS
    phases, wall = command["phases_s"], command["wall_s"]
    out = {"efficiency": useful / wall, "flying_efficiency": useful / phases["flying"],
           "efficiency_without_figures": useful / (wall - phases["figures"])}
    if step_cpu_s is not None:
        out["cpu_efficiency"] = command["steps"] * step_cpu_s / command["cpu_s"]
    return out


def _children_cpu() -> float:
    """CPU seconds (user + system) of this process's finished children and theirs."""
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def compile_times() -> tuple[float, float]:
    """(cold, warm) start-up seconds of a fresh process: empty kernel cache, then the one it left."""
    with tempfile.TemporaryDirectory() as cache:
        env = {"MFV_JSB_CACHE_DIR": cache}
        return _child(_CHILD_COMPILE, env), _child(_CHILD_COMPILE, env)


def measure(reps: int = 5, batch_reps: int = 3, study: bool = True, compile_: bool = True,
            campaign: bool = True, campaign_samples: int = 60, frontier: bool = False) -> dict:
    """Every figure of the module docstring, medians over interleaved repetitions (the frontier's
    wall only with ``frontier``: it takes minutes)."""
    import statistics

    import numba

    from mfv_jsb import jit

    closed_loop_step("reduced"), closed_loop_step("jsbsim"), batch_throughput(2)   # warm up
    closed_loop_step("reduced", python=True), pid_step()
    closed_loop_step("jsbsim", realism="realistic"), closed_loop_step("reduced", realism="realistic")
    for name in TURBULENCE_OPTIONS:
        closed_loop_step("jsbsim", realism=name)
    captured = bench_parts.capture(_spec("jsbsim"))
    parts = {"reads": bench_parts.reads_step, "pose": bench_parts.pose_step,
             "writes": bench_parts.writes_step, "control": lambda: bench_parts.control_step(captured)}
    steps: dict[str, list[float]] = {k: [] for k in ("bare", "bare_real", "jsbsim", "reduced",
                                                     "py_jsbsim", "py_reduced", "pid", "real_jsbsim",
                                                     "real_reduced", "int_before", "int_after",
                                                     *TURBULENCE_OPTIONS, *parts)}
    for _ in range(reps):
        steps["bare"].append(bare_jsbsim_step())
        steps["jsbsim"].append(closed_loop_step("jsbsim"))
        for name, part in parts.items():       # side by side with the two they explain
            steps[name].append(part())
        steps["bare_real"].append(bare_jsbsim_step(realism="realistic"))
        steps["int_before"].append(sim_s_per_wall_s({}, 1))
        steps["int_after"].append(sim_s_per_wall_s())
        steps["real_jsbsim"].append(closed_loop_step("jsbsim", realism="realistic"))
        for name in TURBULENCE_OPTIONS:
            steps[name].append(closed_loop_step("jsbsim", realism=name))
        steps["real_reduced"].append(closed_loop_step("reduced", realism="realistic"))
        steps["reduced"].append(closed_loop_step("reduced"))
        steps["py_jsbsim"].append(closed_loop_step("jsbsim", python=True))
        steps["py_reduced"].append(closed_loop_step("reduced", python=True))
        steps["pid"].append(pid_step())
    batch: dict[int, list[float]] = {n: [] for n in BATCH_SIZES}
    bare_batch: list[float] = []
    for _ in range(batch_reps):
        for n in BATCH_SIZES:
            batch[n].append(batch_throughput(n))
        bare_batch.append(bare_reduced_batch(1000))
    med = {k: statistics.median(v) for k, v in steps.items()}
    out: dict = {
        "machine": {"cpus": os.cpu_count(), "python": sys.version.split()[0],
                    "numba": numba.__version__, "jit": jit.ENABLED,
                    "numba_threads": numba.get_num_threads()},
        "reps": reps,
        "bare_jsbsim_step_us": med["bare"] * 1e6,
        "closed_jsbsim_step_us": med["jsbsim"] * 1e6,
        "closed_reduced_step_us": med["reduced"] * 1e6,
        "bare_jsbsim_realistic_step_us": med["bare_real"] * 1e6,
        "closed_jsbsim_realistic_step_us": med["real_jsbsim"] * 1e6,
        "closed_reduced_realistic_step_us": med["real_reduced"] * 1e6,
        **{f"closed_{name}_step_us": med[name] * 1e6 for name in TURBULENCE_OPTIONS},
        "ratio_closed_jsbsim_to_bare": med["jsbsim"] / med["bare"],
        "closed_jsbsim_parts_us": closed_parts({k: med[k] for k in ("bare", "jsbsim", *parts)}),
        "jsbsim_sim_s_per_wall_s": {"before": med["int_before"], "after": med["int_after"]},
        "ratio_closed_jsbsim_realistic_to_bare": med["real_jsbsim"] / med["bare"],
        "ratio_closed_jsbsim_realistic_to_bare_realistic": med["real_jsbsim"] / med["bare_real"],
        "ratio_closed_reduced_to_closed_jsbsim": med["reduced"] / med["jsbsim"],
        "python_jsbsim_step_us": med["py_jsbsim"] * 1e6,
        "python_reduced_step_us": med["py_reduced"] * 1e6,
        "pid_reduced_step_us": med["pid"] * 1e6,
        "batch_run_s_per_s": {str(n): statistics.median(v) for n, v in batch.items()},
        "batch_1000_wall_s": 1000 * DURATION_S / statistics.median(batch[1000]),
        "ratio_batch_1000_to_1": statistics.median(batch[1000]) / statistics.median(batch[1]),
        "bare_reduced_batch_1000_run_s_per_s": statistics.median(bare_batch),
        "ratio_bare_reduced_to_closed_batch_1000": statistics.median(bare_batch) / statistics.median(batch[1000]),
    }
    if study:                                   # side by side: one after another, then parallel
        out["study_wall_serial_s"], out["study_wall_s"] = study_wall(1), study_wall()
    else:
        out["study_wall_s"] = "not measured: --no-study"
    out["tune_generation_s"], out["tune_generation_runs"] = tune_generation()
    out["batch_1000_peak_rss_mb"] = _child(_CHILD_BATCH)
    if compile_:
        out["compile_cold_s"], out["compile_warm_s"] = compile_times()
        (out["run_scenario2_cold_s"], out["run_scenario2_warm_s"], out["run_scenario2_warm_no_figures_s"],
         bare, drawn) = run_command_times()
        out["numba_floor_s"] = numba_floor()
        out["run_scenario2_warm_no_figures_phases_s"] = bare["phases"]
        out["run_scenario2_warm_phases_s"] = drawn["phases"]
        out["run_scenario2_warm_no_figures_flying_s"] = bare["flying"]
        out["run_scenario2_warm_no_figures_above_floor_s"] = (out["run_scenario2_warm_no_figures_s"]
                                                              - out["numba_floor_s"])
        out.update(tier_commands())
        out["study_sharing"] = study_sharing()
    out["python_tier_jsbsim_step_us"] = python_tier_step("jsbsim") * 1e6
    out["python_tier_reduced_step_us"] = python_tier_step("reduced") * 1e6
    if campaign:
        # [choice] the step the efficiency divides by is measured just before and just after the
        # command (median of both sets): this machine's speed drifts over minutes, so the step of
        # the bench's start, minutes earlier, moved the ratio by up to 0.1 between runs
        def around() -> tuple[list[float], list[float]]:
            return ([closed_loop_step("jsbsim") for _ in range(reps)],
                    [closed_loop_step("jsbsim", cpu=True) for _ in range(reps)])
        (before, before_cpu), command, (after, after_cpu) = around(), campaign_command(campaign_samples), around()
        step = statistics.median(before + after)
        c = campaign_efficiency(command, step, statistics.median(before_cpu + after_cpu))
        out["campaign_efficiency"], out["campaign_wall_s"], out["campaign_steps"] = (
            c["efficiency"], command["wall_s"], command["steps"])
        ends = {"before": statistics.median(before), "after": statistics.median(after)}
        out["campaign_step_us"] = {k: v * 1e6 for k, v in ends.items()}
        out["campaign_phases_s"], out["campaign_flying_efficiency"] = command["phases_s"], c["flying_efficiency"]
        out["campaign_efficiency_without_figures"] = c["efficiency_without_figures"]
        out["campaign_cpu_s"], out["campaign_cpu_efficiency"] = command["cpu_s"], c["cpu_efficiency"]
        out["campaign_samples"] = campaign_samples
        out[f"campaign_efficiency_{campaign_samples}"] = c["efficiency"]
        # the same ratio with each set alone: far apart, the machine's speed moved under the
        # command and the ratio is not a measurement of the code (the target is then open)
        out["campaign_efficiency_by_step"] = {k: campaign_efficiency(command, v)["efficiency"]
                                              for k, v in ends.items()}
        out["campaign_step_drift"] = max(ends.values()) / min(ends.values())
        # the step as the campaign flew it (its loops' CPU in the workers): no drift between
        # the step and the wall it is set against
        out["campaign_step_in_run_us"] = command["in_run_step_s"] * 1e6
        out[f"campaign_efficiency_in_run_{campaign_samples}"] = \
            campaign_efficiency(command, command["in_run_step_s"])["efficiency"]
        out["two_worker_ceiling"] = two_worker_ceiling()      # just after the steps it bounds
        out["campaign_efficiency_ceiling"] = out["two_worker_ceiling"]["ceiling"]
        o = bench_parts.run_overhead(RUN_OVERHEAD_SAMPLES)
        out["campaign_run_overhead"] = o
        out["campaign_run_overhead_share"] = o["share"]
    if frontier:
        f = frontier_command()
        out["frontier_speed_wall_s"], out["frontier_speed_cpu_s"] = f["wall_s"], f["cpu_s"]
        out["frontier_speed_phases_s"] = f["phases_s"]
    out["targets"] = targets(out)
    return out


def closed_parts(med: dict[str, float]) -> dict[str, float]:
    """The closed-loop JSBSim step in parts [us] (:mod:`mfv_jsb.bench_parts`): the bare step,
    the state reads, the pose reads, the input writes, the compiled control step as called, and
    the rest (the driver's own Python: the closed-loop step less all of these)."""
    out = {"bare": med["bare"], "reads": med["reads"], "pose": med["pose"], "writes": med["writes"],
           "control_step": med["control"]}
    out["driver_rest"] = med["jsbsim"] - sum(out.values())
    return {k: v * 1e6 for k, v in out.items()}


def format_report(r: dict) -> str:
    """The figures as aligned text."""
    m = r["machine"]
    lines = [f"mfv-jsb bench: {m['cpus']} cpus, python {m['python']}, numba {m['numba']} "
             f"(jit {'on' if m['jit'] else 'OFF'}, {m['numba_threads']} threads), medians of {r['reps']}",
             f"  bare JSBSim step           {r['bare_jsbsim_step_us']:8.2f} us   (the floor)",
             f"  closed-loop JSBSim step    {r['closed_jsbsim_step_us']:8.2f} us   "
             f"x{r['ratio_closed_jsbsim_to_bare']:.2f} bare",
             "    its parts: " + ", ".join(f"{k.replace('_', ' ')} {v:.2f}"
                                          for k, v in r["closed_jsbsim_parts_us"].items()) + " us",
             f"  JSBSim run, sim-s / wall-s {r['jsbsim_sim_s_per_wall_s']['after']:8.0f}      "
             f"(JSBSim's default integrators, one step per plant step: {r['jsbsim_sim_s_per_wall_s']['before']:.0f})",
             f"  closed-loop reduced step   {r['closed_reduced_step_us']:8.2f} us   "
             f"x{r['ratio_closed_reduced_to_closed_jsbsim']:.2f} closed-loop JSBSim",
             f"  bare JSBSim, realistic FDM {r['bare_jsbsim_realistic_step_us']:8.2f} us   "
             f"x{r['bare_jsbsim_realistic_step_us'] / r['bare_jsbsim_step_us']:.2f} bare (its FCS components)",
             f"  realistic, JSBSim step     {r['closed_jsbsim_realistic_step_us']:8.2f} us   "
             f"x{r['closed_jsbsim_realistic_step_us'] / r['closed_jsbsim_step_us']:.2f} ideal, "
             f"x{r['ratio_closed_jsbsim_realistic_to_bare']:.2f} bare, "
             f"x{r['ratio_closed_jsbsim_realistic_to_bare_realistic']:.2f} bare realistic",
             *(f"  JSBSim {name[7:]:8s} turbulence {r[f'closed_{name}_step_us']:7.2f} us   "
               f"x{r[f'closed_{name}_step_us'] / r['closed_jsbsim_step_us']:.2f} ideal, "
               f"x{r[f'closed_{name}_step_us'] / r['bare_jsbsim_step_us']:.2f} bare"
               for name in TURBULENCE_OPTIONS),
             f"  realistic, reduced step    {r['closed_reduced_realistic_step_us']:8.2f} us   "
             f"x{r['closed_reduced_realistic_step_us'] / r['closed_reduced_step_us']:.2f} ideal",
             f"  Python loop, JSBSim step   {r['python_jsbsim_step_us']:8.2f} us   (compiled blocks)",
             f"  Python loop, reduced step  {r['python_reduced_step_us']:8.2f} us   (compiled blocks)",
             f"  plain-Python PID, reduced  {r['pid_reduced_step_us']:8.2f} us   (docs/examples)"]
    for n, v in r["batch_run_s_per_s"].items():
        lines.append(f"  batch N = {n:>4}             {v:8.0f} run-s/s")
    lines.append(f"  batch 1000 x 140 s         {r['batch_1000_wall_s']:8.2f} s    "
                 f"(x{r['ratio_batch_1000_to_1']:.2f} the throughput of N = 1)")
    lines.append(f"  bare reduced plant, 1000   {r['bare_reduced_batch_1000_run_s_per_s']:8.0f} run-s/s "
                 f"(the floor: RK4 of Eq. 1, inputs held); closed-loop batch "
                 f"x{r['ratio_bare_reduced_to_closed_batch_1000']:.2f} slower")
    study = r["study_wall_s"]
    serial = r.get("study_wall_serial_s")
    lines.append(f"  paper study (s1 + s2)      {study:8.2f} s    (runs on the cores; one after another "
                 f"{serial:.2f} s)" if isinstance(study, float) and isinstance(serial, float)
                 else f"  paper study                {study}")
    lines.append(f"  tune generation            {r['tune_generation_s']:8.2f} s    "
                 f"({r['tune_generation_runs']} reduced runs of 140 s)")
    lines.append(f"  batch 1000 peak memory     {r['batch_1000_peak_rss_mb']:8.0f} MB (process RSS)")
    if "compile_cold_s" in r:
        lines.append(f"  start-up cold / warm cache {r['compile_cold_s']:8.2f} s / "
                     f"{r['compile_warm_s']:.2f} s")
        lines.append(f"  run scenario2 --plant reduced, cold / warm {r['run_scenario2_cold_s']:.2f} s / "
                     f"{r['run_scenario2_warm_s']:.2f} s (whole command); warm --no-figures "
                     f"{r['run_scenario2_warm_no_figures_s']:.2f} s")
        lines.append(f"  numba floor                {r['numba_floor_s']:8.2f} s    (fresh process: import "
                     "numba, one cached one-line kernel)")
        for key, what in (("run_scenario2_warm_no_figures_phases_s", "--no-figures"),
                          ("run_scenario2_warm_phases_s", "with figures")):
            lines.append(f"    warm {what} phases: " + ", ".join(f"{k} {v:.2f}" for k, v in r[key].items())
                         + " s")
        lines.append(f"    warm --no-figures: {r['run_scenario2_warm_no_figures_above_floor_s']:.2f} s above "
                     f"the numba floor; its runs flew {r['run_scenario2_warm_no_figures_flying_s']:.2f} s")
    if "run_scenario2_jsbsim_cold_s" in r:
        lines.append(f"  run scenario2 (JSBSim), empty cache {r['run_scenario2_jsbsim_cold_s']:.2f} s "
                     f"({r.get('run_scenario2_jsbsim_cold_tier', '?')} tier), --plant reduced "
                     f"{r['run_scenario2_reduced_cold_s']:.2f} s ({r.get('run_scenario2_reduced_cold_tier', '?')}); "
                     f"warm scenario2 {r['warm_scenario2_s']:.2f} s; then warm "
                     f"{r['run_scenario2_jsbsim_warm_s']:.2f} s, --no-figures "
                     f"{r['run_scenario2_jsbsim_warm_no_figures_s']:.2f} s "
                     f"({r.get('run_scenario2_jsbsim_warm_tier', '?')} tier)")
    lines.append(f"  Python tier step, JSBSim / reduced {r['python_tier_jsbsim_step_us']:.1f} / "
                 f"{r['python_tier_reduced_step_us']:.1f} us CPU (every kernel's plain function)")
    if "campaign_efficiency" in r:
        ph = r["campaign_phases_s"]
        lines.append(f"  JSBSim campaign ({r['campaign_samples']} x 3, 2 workers) {r['campaign_wall_s']:.1f} s, "
                     f"efficiency {r['campaign_efficiency']:.2f} (flying phase alone "
                     f"{r['campaign_flying_efficiency']:.2f}, without the figures "
                     f"{r['campaign_efficiency_without_figures']:.2f}); "
                     + ", ".join(f"{k} {v:.1f} s" for k, v in ph.items()))
        w = r["two_worker_ceiling"]
        lines.append(f"    bare JSBSim step alone / {CAMPAIGN_WORKERS} processes at once {w['alone_us']:.2f} / "
                     f"{w['together_us']:.2f} us: the plant's ceiling of the efficiency by the step alone {w['ceiling']:.2f}")
        o = r["campaign_run_overhead"]
        lines.append(f"    per-run overhead {o['per_run_s'] * 1e3:.1f} ms = {o['share'] * 100:.1f} % of a "
                     f"{o['run_s']:.2f} s run ({o['runs']} runs in this process); a fresh FDM "
                     f"{o['fdm_load_s'] * 1e3:.1f} ms, a trim {o['trim_s'] * 1e3:.1f} ms (a sample's "
                     f"arms share it), a run's metrics {o['metrics_s'] * 1e3:.1f} ms")
        s = r["campaign_step_us"]
        e = r["campaign_efficiency_by_step"]
        lines.append(f"    CPU {r['campaign_cpu_s']:.1f} s (command and workers), of it flying "
                     f"{r['campaign_cpu_efficiency']:.2f}; closed-loop step just before / after "
                     f"{s['before']:.2f} / {s['after']:.2f} us (efficiency {e['before']:.2f} / "
                     f"{e['after']:.2f} by each alone); as it flew (its loops' CPU in the workers) "
                     f"{r['campaign_step_in_run_us']:.2f} us (efficiency "
                     f"{r['campaign_efficiency_in_run_' + str(r['campaign_samples'])]:.2f})")
    if "frontier_speed_wall_s" in r:
        lines.append(f"  frontier {FRONTIER_FILE} (2 workers) {r['frontier_speed_wall_s']:.1f} s wall, "
                     f"{r['frontier_speed_cpu_s']:.1f} s CPU; "
                     + ", ".join(f"{k} {v:.1f} s" for k, v in r["frontier_speed_phases_s"].items()))
    if "run_scenario2_jsbsim_warm_floor" in r:            # measured together (compile_)
        f, sh = r["run_scenario2_jsbsim_warm_floor"], r["study_sharing"]
        lines += [f"  warm scenario2 floor        {f['floor_s']:8.2f} s    (numba and JSBSim imported, one "
                  f"cached kernel {f['numba_jsbsim_s']:.2f} s; its runs' bare plant steps on the workers "
                  f"{f['bare_flight_s']:.2f} s); warm --no-figures "
                  f"x{r['run_scenario2_jsbsim_warm_no_figures_over_floor']:.2f} its floor",
                  f"    with figures              {r['run_scenario2_jsbsim_warm_with_figures_floor_s']:8.2f} s    "
                  f"(and the figures' frames on the cores {r['run_scenario2_jsbsim_figures_floor_s']:.2f} s: "
                  f"axes, ticks, labels and titles, no data); warm with figures "
                  f"x{r['run_scenario2_jsbsim_warm_over_floor']:.2f} its floor",
                  f"  scenario2's runs flown bare {sh['per_run_s']:8.2f} s    one process per run; one per core "
                  f"{sh['per_core_s']:.2f} s (x{sh['ratio']:.2f})"]
    for key, t in r.get("targets", {}).items():
        verdict = {True: "met", False: "MISSED"}.get(t["met"], "OPEN (the machine's speed moved under it)")
        if "floor" in t:
            verdict += f"; floor {t['floor']:.2f}" + ("" if t["reachable"] else ", past the target: out of reach here")
        if "ceiling" in t:
            verdict += f"; ceiling {t['ceiling']:.2f}" + ("" if t["reachable"] else ", below the target: out of reach here")
        lines.append(f"  target {key:42s} {t['target']:>7s}: measured {t['measured']:.2f} {verdict}")
    return "\n".join(lines)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The ``bench`` command's options."""
    from mfv_jsb.checks import positive_int
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    p.add_argument("--reps", type=positive_int, default=5, help="repetitions of the step timings (default 5)")
    p.add_argument("--batch-reps", type=positive_int, default=3, help="repetitions of the batches (default 3)")
    p.add_argument("--no-study", action="store_true", help="skip the paper study's wall time")
    p.add_argument("--no-compile", action="store_true", help="skip the cold/warm start-up timings")
    p.add_argument("--no-campaign", action="store_true", help="skip the JSBSim campaign efficiency")
    p.add_argument("--campaign-samples", type=positive_int, default=60,
                   help="samples of the timed JSBSim campaign (default 60; issue 23 also names 400)")
    p.add_argument("--frontier", action="store_true",
                   help=f"also time the shipped {FRONTIER_FILE} as a command (minutes; issue 22's <= 3 min)")


def bench_main(args: argparse.Namespace) -> int:
    """Run the benchmarks and print them (text, or JSON with ``--json``)."""
    r = measure(args.reps, args.batch_reps, study=not args.no_study, compile_=not args.no_compile,
                campaign=not args.no_campaign, campaign_samples=args.campaign_samples,
                frontier=args.frontier)
    print(json.dumps(r, indent=2) if args.json else format_report(r))
    return 0


if __name__ == "__main__":
    parser = argparse.ArgumentParser(prog="python -m mfv_jsb.bench", description=__doc__)
    add_arguments(parser)
    sys.exit(bench_main(parser.parse_args()))
