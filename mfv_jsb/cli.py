"""The ``mfv-jsb`` command: run, validate, warm, list, schema, export, trim, modes, timestep, bench,
campaign, frontier, rerun, tune."""

from __future__ import annotations

import argparse
import errno
import json
import logging
import math
import os
import sys
import tempfile
from contextlib import nullcontext
from pathlib import Path

import mfv_jsb
from mfv_jsb import jit
from mfv_jsb.checks import positive_int
from mfv_jsb.results.outdir import FolderError, check_folder
from mfv_jsb.vehicle.model import TrimError
from mfv_jsb.vehicle.paths import RootError, project_root
from mfv_jsb.studies.scenario import ScenarioError

#: The main job's embedded default: the paper's controller comparison (Scenario 2) on JSBSim.
DEFAULT_SCENARIO = "scenario2.yaml"


class OutputError(ValueError):
    """An output folder that cannot be written (one line; exit code 2)."""


def _scenario_path(name: str | None) -> Path:
    """A scenario file as given, or by bare name from the shipped scenarios (package or checkout)."""
    if name is None:
        name = DEFAULT_SCENARIO
    p = Path(name)
    if p.exists() or p.parent != Path("."):
        return p
    from mfv_jsb.vehicle.paths import scenarios_dir
    shipped = scenarios_dir() / p.name
    return shipped if shipped.exists() else p


def check_writable(folder: Path, option: str = "--out") -> None:
    """Check, before anything flies, that ``folder`` can be created and written; creates nothing.

    The nearest existing folder on its path must be a folder in which a file can be made (a
    temporary file, removed at once), and every missing part a valid file name.

    Raises
    ------
    OutputError
        ``folder`` or a parent is a file, the place is read-only or not a real file system, or
        a part of the name is too long.
    """
    folder = Path(folder)
    p, missing = folder, []
    while not (p.exists() or p.is_symlink()) and p != p.parent:
        missing.append(p.name)
        p = p.parent
    try:
        if not p.is_dir():
            raise NotADirectoryError(f"{p} is not a folder")
        too_long = [m for m in missing if len(os.fsencode(m)) > 255]
        if too_long:
            raise OSError(f"the name {too_long[0][:40]}... is longer than 255 bytes")
        tempfile.TemporaryFile(dir=p).close()
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise OutputError(f"{option} {folder}: cannot write there ({reason})") from None


def _load(args: argparse.Namespace, plant: str | None = None):
    from mfv_jsb.studies.scenario import load_study, with_duration
    study = load_study(_scenario_path(args.file), plant_override=plant)
    duration = getattr(args, "duration", None)
    return study if duration is None else with_duration(study, duration)


def _metric(value: float | None, unit: str) -> str:
    return "n/a" if value is None else f"{value:.3g} {unit}"


def _run(args: argparse.Namespace) -> int:
    from mfv_jsb.studies.study import check_start, fly_study, terminal_progress

    plants = _plants(args.plant)
    studies = [_load(args, p) for p in plants]      # validate everything before writing
    outs = [Path(args.out) / plant if args.plant == "both" else Path(args.out) for plant in plants]
    _enter_tier(args, [r for study in studies for r in study.runs])
    for study, out in zip(studies, outs):
        check_start(study)
    root = Path(args.out)
    for d in ([root / p / studies[0].name for p in (*plants, "compare")] if args.plant == "both"
              else [root / studies[0].name]):
        check_writable(d)
    for study, out in zip(studies, outs):
        check_folder(out / study.name, "study", args.force)
    code, outcomes = 0, []
    for out, study in zip(outs, studies):
        try:
            outcome = fly_study(study, out, progress=terminal_progress(), force=args.force,
                                figures=not args.no_figures, workers=args.workers,
                                titles=args.figure_titles == "full")
        except KeyboardInterrupt:          # the workers are killed and reaped by then (map_forked)
            print(f"mfv-jsb run: interrupted; {out / study.name} is incomplete (no complete.json): "
                  "run the study again", file=sys.stderr)
            return 130
        outcomes.append(outcome)
        for r in outcome.results:
            m = outcome.metrics[r.spec.name]
            print(f"{study.name}/{r.spec.name} [{r.spec.plant}]: {r.status}; "
                  f"max|e1| {_metric(m['max_abs_e1_deg'], 'deg')}, "
                  f"max|e2| {_metric(m['max_abs_e2'], 'm/s')}")
        print(f"summary: {outcome.study_dir / 'summary.md'}")
        code = code or (0 if outcome.all_ok else 1)
    if args.plant == "both":
        from mfv_jsb.studies.compare import compare_main
        compare_main(*outcomes, Path(args.out), figures=not args.no_figures,
                     titles=args.figure_titles == "full")
    return code


def _plants(plant: str | None) -> tuple[str | None, ...]:
    """The plants ``--plant`` names: both of them for ``both``, else the one given (None: each
    run's own)."""
    return ("jsbsim", "reduced") if plant == "both" else (plant,)


def _enter_tier(args: argparse.Namespace, specs=None) -> None:
    """Fly ``specs`` on the tier :func:`mfv_jsb.loop.tier.choose` picks (None: a command that
    flies nothing long, :func:`~mfv_jsb.loop.tier.choose_small`); with ``-v`` say which."""
    from mfv_jsb.loop import tier
    choice = tier.choose_small() if specs is None else tier.choose(specs)
    tier.enter(choice)
    if getattr(args, "verbose", False):
        print(choice.describe(), file=sys.stderr)


def _warm(args: argparse.Namespace) -> int:
    """Compile the loops of each FILE's runs, or without FILE every shipped study's (both plants)."""
    import time
    from mfv_jsb.loop.tier import warm
    from mfv_jsb.progress import progress_bar
    from mfv_jsb.studies.scenario import load_study, read_yaml
    from mfv_jsb.vehicle.paths import shipped_scenarios
    specs = []
    plants = _plants(args.plant)
    for path in [_scenario_path(f) for f in args.file]:
        for plant in plants:
            specs += load_study(path, plant).runs           # bad input: one line, exit 2
    for path in [] if args.file else shipped_scenarios():
        if any(k in (read_yaml(path) or {}) for k in ("campaign", "tune")):
            continue
        for plant in ("jsbsim", "reduced"):
            try:
                specs += load_study(path, plant).runs
            except ScenarioError:                # a lateral study does not fly on the reduced plant
                pass
    bar = progress_bar()
    t0 = time.perf_counter()
    n = warm(specs, (lambda i, n, label: bar(i, n, label)) if bar else
             (lambda i, n, label: print(f"warm: {i + 1}/{n} {label}", file=sys.stderr, flush=True)))
    if bar:
        bar(n, n, "done")
    from mfv_jsb import jit
    print(f"warm: {n} loops compiled or found in {time.perf_counter() - t0:.1f} s ({jit.CACHE_DIR or 'no cache'})")
    return 0


def _timestep(args: argparse.Namespace) -> int:
    from mfv_jsb.studies.compare import DIVISIONS, timestep_main
    from mfv_jsb.studies.scenario import check_work
    from mfv_jsb.studies.study import check_start, terminal_progress
    study = _load(args)
    _load(args, "reduced")          # timestep flies both plants: the reduced one must fly every run
    # both plants, each factor flown once per division (plant step alone, both steps)
    check_work(study, tuple(args.factors), plants=2 * len(DIVISIONS), what="--factors")
    check_start(study)
    check_writable(Path(args.out) / "timestep" / study.name)
    return timestep_main(study, Path(args.out), tuple(args.factors), progress=terminal_progress())


def _validate(args: argparse.Namespace) -> int:
    from mfv_jsb.studies.scenario import read_yaml
    from mfv_jsb.studies.study import probe_controllers
    path = _scenario_path(args.file)
    data = read_yaml(path)
    _enter_tier(args)                        # trims and 0 s probes only
    if isinstance(data, dict) and "campaign" in data:
        from mfv_jsb.campaign.spec import load_campaign
        c = load_campaign(path)
        probe_controllers(c.study)           # a plugin arm's probe step, as a study's
        print(f"{args.file}: ok, campaign {c.name!r}: {c.samples} samples x {len(c.study.runs)} arm(s), "
              f"{len(c.dispersions)} dispersed parameter(s)")
        return 0
    if isinstance(data, dict) and "frontier" in data:
        from mfv_jsb.frontier.spec import load_frontier
        f = load_frontier(path)
        print(f"{args.file}: ok, frontier {f.name!r}: {len(f.points)} point(s) x {len(f.arms)} arm(s) x "
              f"{len(f.channels)} channel(s), {f.compliance.samples} samples a point")
        return 0
    if isinstance(data, dict) and "tune" in data:
        from mfv_jsb.studies.tune_spec import load_tuning
        t = load_tuning(path)
        probe_controllers(t.training.study)
        print(f"{args.file}: ok, tuning {t.name!r}: {len(t.gains)} gain(s), {t.optimizer.population} candidates x "
              f"{t.training.samples} samples x {len(t.runs)} case(s) a generation")
        return 0
    study = _load(args)
    from mfv_jsb.studies.study import check_start
    check_start(study)
    print(f"{args.file}: ok, study {study.name!r} with {len(study.runs)} run(s): "
          + ", ".join(f"{r.name} ({r.controller}, {r.plant})" for r in study.runs))
    return 0


def _list(args: argparse.Namespace) -> int:
    from mfv_jsb.vehicle.paths import shipped_scenarios
    from mfv_jsb.studies.scenario import list_presets, read_yaml
    from mfv_jsb.control.registry import registered
    print("controllers (registered; a scenario may also name module:Class or file.py:Class):")
    for name, cls in registered().items():
        paths = "/".join(k for k, v in (("compiled", cls.kernel), ("python", cls.step)) if v)
        print(f"  {name} [{paths}]: {cls.description}; parameters "
              f"{', '.join(p.name for p in cls.parameters())}")
    print("presets:")
    for ctrl, names in list_presets().items():
        print(f"  {ctrl}: {', '.join(names)}")
    files = shipped_scenarios()
    kinds = {p: next((k for k in ("campaign", "tune", "frontier") if k in (read_yaml(p) or {})), "")
             for p in files}
    for title, kind in (("scenarios", ""), ("campaigns", "campaign"), ("tunings", "tune"),
                        ("frontiers", "frontier")):
        group = [p for p in files if kinds[p] == kind]
        print(f"{title}:")
        for p in group:
            print(f"  {p.name}")
    return 0


def _schema(args: argparse.Namespace) -> int:
    from mfv_jsb.studies.json_schema import schema_text
    sys.stdout.write(schema_text(args.kind))
    return 0


def _export(args: argparse.Namespace) -> int:
    from mfv_jsb.results.acmi import export_acmi, read_run
    read_run(Path(args.run))                       # a JSBSim run folder, before writing anything
    out = Path(args.out) if args.out else Path(args.run) / "replay.acmi"
    check_writable(out.parent, "--out")
    path = export_acmi(Path(args.run), out, args.every)
    print(f"{path}: Tacview ACMI 2.2, 1 logged row in {args.every} and the last")
    return 0


def _trim(args: argparse.Namespace) -> int:
    from mfv_jsb.vehicle.aero import load_aircraft
    from mfv_jsb.vehicle.model import ReducedModel
    from mfv_jsb.plants import jsbsim

    gamma = math.radians(args.gamma_deg)
    _enter_tier(args)
    if args.plant == "jsbsim":
        tr = jsbsim.trim(args.V, args.h, args.xi, gamma)
    else:
        tr = ReducedModel(load_aircraft()).trim(args.V, args.h, args.xi, gamma)
    print(json.dumps(tr.as_dict(), indent=2))
    return 0


def _modes(args: argparse.Namespace) -> int:
    from mfv_jsb.studies.modes import modes_main
    check_writable(Path(args.out))
    _enter_tier(args)
    return modes_main(Path(args.out), tuple(args.xi), args.V, args.h)


def _bench(args: argparse.Namespace) -> int:
    from mfv_jsb.bench import bench_main
    return bench_main(args)


def _campaign(args: argparse.Namespace) -> int:
    import importlib

    from mfv_jsb.campaign.runner import campaign_progress, fly_campaign
    from mfv_jsb.campaign.spec import load_campaign
    from mfv_jsb.results.breaches import BREACHED, FLEW

    campaign = load_campaign(_scenario_path(args.file), plant_override=args.plant)
    check_writable(Path(args.out))
    try:
        # the summary's imports (matplotlib: about 0.5 s) while the workers fly
        outcome = fly_campaign(campaign, Path(args.out), workers=args.workers, scheduler=args.scheduler,
                               resume=args.resume, max_samples=args.max_samples, plant=args.plant,
                               progress=campaign_progress(),
                               while_flying=lambda: importlib.import_module("mfv_jsb.campaign.summary"))
    except KeyboardInterrupt:
        print(f"mfv-jsb campaign: interrupted; the rows written are kept in {Path(args.out) / campaign.name}: "
              "continue with --resume", file=sys.stderr)
        return 130
    from mfv_jsb.campaign.summary import finish_campaign

    rows = finish_campaign(campaign, outcome, figures=not args.no_figures)  # then complete.json
    failed = sum(r["status"] not in FLEW for r in rows)
    breached = sum(r["status"] == BREACHED for r in rows)
    print(f"{campaign.name}: {outcome.done}/{outcome.total} samples, {len(rows)} rows "
          f"({outcome.written} now, {failed} did not fly their whole duration, {breached} breached)")
    if not outcome.complete:
        print(f"{outcome.total - outcome.done} samples to go: continue with --resume")
    print(f"summary: {outcome.campaign_dir / 'summary.md'}")
    return 0


def _frontier(args: argparse.Namespace) -> int:
    from mfv_jsb.frontier.run import fly_frontier, load_frontier

    fr = load_frontier(_scenario_path(args.file))
    check_writable(Path(args.out))
    try:
        d = fly_frontier(fr, Path(args.out), workers=args.workers, scheduler=args.scheduler,
                         resume=args.resume, progress=lambda s: print(s, file=sys.stderr, flush=True))
    except KeyboardInterrupt:
        print(f"mfv-jsb frontier: interrupted; what was flown is kept in {Path(args.out) / fr.name}: "
              "continue with --resume", file=sys.stderr)
        return 130
    print(f"{fr.name}: {len(fr.points)} point(s) x {len(fr.arms)} arm(s) x {len(fr.channels)} channel(s); "
          f"summary: {d / 'summary.md'}")
    return 0


def _rerun(args: argparse.Namespace) -> int:
    from mfv_jsb.campaign.runner import read_manifest, rerun

    read_manifest(Path(args.dir))                     # a campaign folder, before creating anything
    check_writable(Path(args.out) if args.out else Path(args.dir) / "rerun")
    out = rerun(Path(args.dir), args.sample, Path(args.out) if args.out else None, workers=args.workers,
                figures=not args.no_figures)
    for line in out.mismatches:
        print(f"mismatch: {line}")
    print(f"sample {args.sample}: {'matches' if out.matches else 'DIFFERS FROM'} the campaign rows; "
          f"files in {out.rerun_dir}")
    return 0 if out.matches else 1


def _tune(args: argparse.Namespace) -> int:
    from mfv_jsb.progress import progress_bar
    from mfv_jsb.studies.tune import tune
    from mfv_jsb.studies.tune_spec import load_tuning

    tuning = load_tuning(_scenario_path(args.file))
    check_writable(Path(args.out) / tuning.name)
    bar = progress_bar()
    progress = None if bar is None else (lambda done, total, best: bar(done, total, f"generations, best J {best:.6g}"))
    try:
        out = tune(tuning, Path(args.out), generations=args.generations, resume=args.resume,
                   workers=args.workers, scheduler=args.scheduler, progress=progress)
    except KeyboardInterrupt:
        print(f"mfv-jsb tune: interrupted; the completed generations are kept in {Path(args.out) / tuning.name}: "
              "continue with --resume", file=sys.stderr)
        return 130
    s = out.state
    print(f"{tuning.name}: {s.generation} generation(s); objective baseline {s.baseline['objective']:.6g}, "
          f"tuned {s.best['objective']:.6g}")
    for plant, v in out.validation.items():
        c = {tag: v["arms"][tag]["all cases"]["compliant"]["both"] for tag in ("baseline", "tuned")}
        print(f"  held-out {plant} ({v['samples']} samples): inside ±mu baseline {c['baseline']['k']}/"
              f"{c['baseline']['n']}, tuned {c['tuned']['k']}/{c['tuned']['n']}")
    print(f"summary: {out.tune_dir / 'summary.md'}; preset file: {out.tune_dir / 'tuned.yaml'}")
    return 0


#: Largest time-step divisor ``mfv-jsb timestep`` takes (the plant-step caps bound it further).
MAX_FACTOR = 1000
def max_workers() -> int:
    """The largest ``--workers``: :data:`~mfv_jsb.results.forked.MAX_WORKERS_PER_CORE` per core
    this process may run on."""
    from mfv_jsb.results.forked import MAX_WORKERS_PER_CORE, cores
    return MAX_WORKERS_PER_CORE * cores()


def _workers(text: str) -> int:
    most = max_workers()
    try:
        return positive_int(text, most)
    except argparse.ArgumentTypeError as exc:
        from mfv_jsb.results.forked import MAX_WORKERS_PER_CORE
        raise argparse.ArgumentTypeError(f"{exc} ({MAX_WORKERS_PER_CORE} per core here; "
                                         "for more, a cluster: --scheduler)") from None


def _folder(text: str) -> str:
    """An argparse type: an output folder's name (not empty: that would be the current folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a folder, got an empty name (use . for the current folder)")
    if "\0" in text:
        raise argparse.ArgumentTypeError("a folder name cannot hold a NUL character")
    return text


def _factor(text: str) -> int:
    return positive_int(text, MAX_FACTOR)


def _real(check, what: str):
    """An argparse type: a finite number for which ``check`` is true (``what`` says what it must be)."""
    def read(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not math.isfinite(value) or not check(value):
            raise argparse.ArgumentTypeError(f"{what}, got {text}")
        return value
    return read


def _altitude(text: str) -> float:
    from mfv_jsb.vehicle.atmosphere import altitude_problem
    value = _real(lambda h: h > 0.0, "must be above the ground (> 0 m)")(text)
    problem = altitude_problem(value)
    if problem:
        raise argparse.ArgumentTypeError(problem)
    return value


_SPEED = _real(lambda v: v > 0.0, "must be > 0 m/s")
_XI = _real(lambda x: 0.0 <= x <= 1.0, "must be in [0, 1]")
_ANGLE = _real(lambda g: abs(g) < 90.0, "must be inside (-90, 90) deg")


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors on stderr (exit code 2), like every other bad input."""

    def error(self, message: str) -> None:     # noqa: D102 - argparse's hook
        self.exit(2, f"{self.prog}: {message} (see {self.prog} --help)\n")


def _parser() -> argparse.ArgumentParser:
    verbose = _Parser(add_help=False)
    verbose.add_argument("-v", "--verbose", action="store_true", default=argparse.SUPPRESS,
                         help="show JSBSim's log messages")
    p = _Parser(prog="mfv-jsb", description=__doc__)
    p.add_argument("-v", "--verbose", action="store_true", help="show JSBSim's log messages")
    p.add_argument("--version", action="version", version=f"%(prog)s {mfv_jsb.__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND", help="one of:",
                           parser_class=lambda **kw: _Parser(parents=[verbose], **kw))

    r = sub.add_parser("run", help="fly every run of a scenario file and write results and figures")
    r.add_argument("file", nargs="?", default=None,
                   help=f"scenario YAML (default: the shipped {DEFAULT_SCENARIO})")
    r.add_argument("--plant", choices=("jsbsim", "reduced", "both"), default=None,
                   help="override every run's plant (both: fly each run on both plants)")
    r.add_argument("--out", type=_folder, default="runs", help="output folder (default runs/)")
    r.add_argument("--force", action="store_true",
                   help="replace the files of an OUT/<study> folder that is not marked as a study's")
    r.add_argument("--no-figures", action="store_true",
                   help="write the data and summaries without drawing figures (most of a short run's time)")
    r.add_argument("--workers", type=_workers, default=None,
                   help="processes flying the runs (default: one per run, at most 4 per core; 1: one after another)")
    r.add_argument("--duration", type=float, default=None, metavar="S",
                   help="cut every run longer than S seconds to S (a quick smoke run; recorded in "
                        "scenario.resolved.yaml; a whole number of control steps)")
    r.add_argument("--figure-titles", choices=("full", "none"), default="full",
                   help="none: figures without their titles (Fig. N ... (study)), for a paper's own captions")
    r.set_defaults(func=_run)

    v = sub.add_parser("validate", help="check a scenario or campaign file without flying it")
    v.add_argument("file", help="scenario or campaign YAML (a path, or the name of a shipped one)")
    v.set_defaults(func=_validate)

    w = sub.add_parser("warm", help="compile the loops of each FILE (default: of every shipped study, "
                                    "both plants) ahead, so that no run waits for the compiler")
    w.add_argument("file", nargs="*", default=[], help="scenario YAMLs whose loops to compile (default: the shipped)")
    w.add_argument("--plant", choices=("jsbsim", "reduced", "both"), default=None,
                   help="compile each FILE's runs for this plant (both: for each; default: the plants they name)")
    w.set_defaults(func=_warm)

    ls = sub.add_parser("list", help="list controllers, their presets and shipped scenarios")
    ls.set_defaults(func=_list)

    sc = sub.add_parser("schema", help="print the JSON Schema (draft 2020-12) of a scenario, campaign or "
                                       "tuning file, for editors (yaml-language-server)")
    sc.add_argument("kind", choices=("scenario", "campaign", "tune", "frontier"), help="the file kind")
    sc.set_defaults(func=_schema)

    ex = sub.add_parser("export", help="write a JSBSim run as a Tacview ACMI 2.2 file (a 3-D replay)")
    ex.add_argument("run", metavar="RUN_FOLDER", help="a run's folder (OUT/<study>/<run>) written by mfv-jsb run")
    ex.add_argument("--acmi", action="store_true", required=True, help="Tacview ACMI 2.2 text (the one format)")
    ex.add_argument("--out", default=None, metavar="FILE", help="the file (default RUN_FOLDER/replay.acmi)")
    ex.add_argument("--every", type=positive_int, default=10, metavar="N",
                    help="keep every N-th logged row, and the last (default 10: 10 frames/s at 0.01 s)")
    ex.set_defaults(func=_export)

    t = sub.add_parser("trim", help="trim the vehicle and print alpha, theta, elevator, throttle as JSON")
    t.add_argument("--plant", choices=("reduced", "jsbsim"), default="reduced",
                   help="the paper's reduced model or JSBSim's own trim (default reduced)")
    t.add_argument("--V", type=_SPEED, default=50.0, help="airspeed, m/s (default 50)")
    t.add_argument("--h", type=_altitude, default=3000.0, help="altitude above sea level, m (default 3000)")
    t.add_argument("--xi", type=_XI, default=0.0, help="span deformation in [0, 1] (default 0)")
    t.add_argument("--gamma-deg", type=_ANGLE, default=0.0, help="flight-path angle, deg (default 0)")
    t.set_defaults(func=_trim)

    m = sub.add_parser("modes", help="trims, linearisations, longitudinal and lateral-directional modes "
                                     "across xi (both plants; the Navion book check)")
    m.add_argument("--xi", type=_XI, nargs="+", default=[0.0, 0.25, 0.5, 0.75, 1.0],
                   help="span deformations in [0, 1] to trim and linearise at (default 0 0.25 0.5 0.75 1)")
    m.add_argument("--V", type=_SPEED, default=50.0, help="airspeed, m/s (default 50)")
    m.add_argument("--h", type=_altitude, default=3000.0, help="altitude, m (default 3000)")
    m.add_argument("--out", type=_folder, default="runs/modes", help="output folder (default runs/modes)")
    m.set_defaults(func=_modes)

    ts = sub.add_parser("timestep", help="fly a scenario at dt, dt/2, dt/4 on both plants, the plant "
                        "step alone and both steps divided; max tracking errors against the step")
    ts.add_argument("file", nargs="?", default=None,
                    help=f"scenario YAML (default: the shipped {DEFAULT_SCENARIO})")
    ts.add_argument("--factors", type=_factor, nargs="+", default=[1, 2, 4],
                    help=f"divisors of dt_plant_s (and, in the second set, dt_control_s), 1 to {MAX_FACTOR} (default 1 2 4)")
    ts.add_argument("--out", type=_folder, default="runs", help="output folder (default runs/; files in OUT/timestep/<study>/)")
    ts.set_defaults(func=_timestep)

    c = sub.add_parser("campaign", help="fly a Monte Carlo campaign: dispersed faults and uncertainty, "
                                        "results streamed to one CSV, summary and figures")
    c.add_argument("file", help="campaign YAML (scenarios/campaign-*.yaml)")
    c.add_argument("--plant", choices=("reduced", "jsbsim"), default=None,
                   help="override every arm's plant (default: the campaign's, else the base scenario's)")
    c.add_argument("--workers", type=_workers, default=None,
                   help="local worker processes (default: the cores)")
    c.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="a Dask distributed scheduler, e.g. tcp://host:8786 (pip install 'mfv-jsb[cluster]')")
    c.add_argument("--out", type=_folder, default="runs", help="output folder (default runs/; files in OUT/<campaign>/)")
    c.add_argument("--resume", action="store_true",
                   help="complete an interrupted campaign without redoing finished samples")
    c.add_argument("--max-samples", type=positive_int, default=None, metavar="N",
                   help="fly at most N of the missing samples now (--resume continues)")
    c.add_argument("--no-figures", action="store_true",
                   help="write the summary without its figures (summary.md then has no Figures section)")
    c.set_defaults(func=_campaign)

    fr = sub.add_parser("frontier", help="the tightest envelope a controller holds across realism "
                                         "intensities, beside the oracle's (docs/frontier.md)")
    fr.add_argument("file", help="frontier YAML (scenarios/frontier-*.yaml)")
    fr.add_argument("--out", default="runs", help="output folder (default runs/; files in OUT/<frontier>/)")
    fr.add_argument("--workers", type=positive_int, default=None, help="local worker processes (default: the cores)")
    fr.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="a Dask distributed scheduler, e.g. tcp://host:8786 (pip install 'mfv-jsb[cluster]')")
    fr.add_argument("--resume", action="store_true",
                    help="complete an interrupted frontier without redoing what was flown")
    fr.set_defaults(func=_frontier)

    rr = sub.add_parser("rerun", help="fly one sample of a campaign again in full detail "
                                      "(time series, metrics, figures) and compare with its rows")
    rr.add_argument("dir", help="the campaign folder (OUT/<campaign>)")
    rr.add_argument("sample", type=int, help="sample index (0 to samples - 1)")
    rr.add_argument("--out", type=_folder, default=None, help="output folder (default DIR/rerun; files in OUT/sample-N/)")
    rr.add_argument("--workers", type=_workers, default=None,
                    help="processes flying the sample's arms (default: the cores, at most one per arm; 1: in order)")
    rr.add_argument("--no-figures", action="store_true",
                    help="write the sample's files and summary without its figures")
    rr.set_defaults(func=_rerun)

    tu = sub.add_parser("tune", help="tune a controller's gains on the batched reduced model over dispersed "
                                     "training samples; validate on held-out samples and JSBSim")
    tu.add_argument("file", help="tuning YAML (scenarios/tune-*.yaml)")
    tu.add_argument("--out", type=_folder, default="runs", help="output folder (default runs/; files in OUT/<name>/)")
    tu.add_argument("--generations", type=positive_int, default=None, metavar="N",
                    help="generations to complete in all (default: the file's optimizer.generations)")
    tu.add_argument("--resume", action="store_true",
                    help="continue a tuning in OUT/<name>/ from its last completed generation")
    tu.add_argument("--workers", type=_workers, default=None,
                    help="local worker processes (default: the cores; 1: this process)")
    tu.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="a Dask distributed scheduler, e.g. tcp://host:8786 (pip install 'mfv-jsb[cluster]')")
    tu.set_defaults(func=_tune)

    from mfv_jsb.bench import add_arguments as bench_arguments
    b = sub.add_parser("bench", help="measure speed side by side: JSBSim floor, closed loops, "
                                     "batches, paper study, memory")
    bench_arguments(b)
    b.set_defaults(func=_bench)
    return p


def _input_errors() -> tuple[type[Exception], ...]:
    """The errors that are bad input (one stderr line, exit code 2).

    [choice] ``CampaignError`` only once its module is imported (none can be raised before):
    the commands that fly no campaign do not import the campaign code (``run`` saves its import).
    """
    spec, acmi = sys.modules.get("mfv_jsb.campaign.spec"), sys.modules.get("mfv_jsb.results.acmi")
    return (ScenarioError, TrimError, OutputError, FolderError, RootError) + ((spec.CampaignError,) if spec else ()) \
        + ((acmi.ExportError,) if acmi else ())


def _exit_now(code: int) -> None:
    """End the process with ``code`` at once, its output and log flushed.

    [choice] After any command run as the program: every file it wrote is closed by then
    (written in with-blocks or atomically, forked figure workers and campaign pools joined), and
    the interpreter's own teardown (numba's compiled code and LLVM, scipy, matplotlib) took 0.8 s
    of a campaign's wall at load 5 and 0.3-0.8 s of ``mfv-jsb run``'s, and writes nothing
    (measured: 0.03 s without it). atexit handlers do not run: a tool that needs them (coverage
    of the CLI in a subprocess) calls :func:`main` with its arguments instead.
    """
    for stream in (sys.stdout, sys.stderr):
        if stream is not None:           # None when the program was started with it closed
            stream.flush()
    logging.shutdown()
    os._exit(code)


#: The errors of a write that found no room (exit code 1: the command ended early, its folder incomplete).
FULL_DISK = (errno.ENOSPC, errno.EDQUOT)


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code (0 done, 1 a run ended early or breached, 2 bad input).

    Run as the program (no ``argv``), a command that returns ends the process here
    (:func:`_exit_now`); a call with ``argv`` returns the code, its process back on the tier
    it was on (a command picks its own, :func:`_enter_tier`; one left on the Python path made
    whatever that process flew next about 30 x slower).
    """
    args = _parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        if os.environ.get("MFV_JSB_ROOT"):
            project_root()               # a bad override is bad input, before anything is read
        with nullcontext() if argv is None else jit.tier_kept():
            code = args.func(args)
        if sys.stdout is not None:       # a closed pipe shows here, not at interpreter exit
            sys.stdout.flush()
    except _input_errors() as exc:
        print(f"mfv-jsb {args.command}: {exc}", file=sys.stderr)   # bad input; other errors are
        code = 2                                                   # bugs and keep their traceback
    except BrokenPipeError:              # the reader left (`mfv-jsb list | head`): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        code = 0
    except OSError as exc:
        if exc.errno not in FULL_DISK:
            raise
        where = exc.filename or getattr(args, "out", None) or "the output folder"
        print(f"mfv-jsb {args.command}: cannot write {where}: {exc.strerror or exc}; the results are "
              "incomplete (no complete.json): free space and run again", file=sys.stderr)
        code = 1
    if argv is None:
        _exit_now(code)
    return code


if __name__ == "__main__":
    sys.exit(main())
