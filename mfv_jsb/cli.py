"""The ``mfv-jsb`` command: run, validate, list, trim, modes, timestep, bench, campaign, rerun."""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys
from pathlib import Path

from mfv_jsb.campaign.runner import CampaignError
from mfv_jsb.vehicle.model import TrimError
from mfv_jsb.studies.scenario import ScenarioError

#: The main job's embedded default: the paper's controller comparison (Scenario 2) on JSBSim.
DEFAULT_SCENARIO = "scenario2.yaml"


def _scenario_path(name: str | None) -> Path:
    """A scenario file as given, or by name from the project's scenarios/ folder."""
    if name is None:
        name = DEFAULT_SCENARIO
    p = Path(name)
    if p.exists() or p.parent != Path("."):
        return p
    from mfv_jsb.vehicle.paths import project_root
    shipped = project_root() / "scenarios" / p.name
    return shipped if shipped.exists() else p


def _load(args: argparse.Namespace, plant: str | None = None):
    from mfv_jsb.studies.scenario import load_study
    return load_study(_scenario_path(args.file), plant_override=plant)


def _metric(value: float | None, unit: str) -> str:
    return "n/a" if value is None else f"{value:.3g} {unit}"


def _run(args: argparse.Namespace) -> int:
    from mfv_jsb.studies.study import check_start, fly_study, terminal_progress

    plants = ("jsbsim", "reduced") if args.plant == "both" else (args.plant,)
    studies = [_load(args, p) for p in plants]      # validate everything before writing
    for study in studies:
        check_start(study)
    code, outcomes = 0, []
    for plant, study in zip(plants, studies):
        out = Path(args.out) / plant if args.plant == "both" else Path(args.out)
        outcome = fly_study(study, out, progress=terminal_progress())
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
        compare_main(*outcomes, Path(args.out))
    return code


def _timestep(args: argparse.Namespace) -> int:
    from mfv_jsb.studies.compare import timestep_main
    from mfv_jsb.studies.study import terminal_progress
    return timestep_main(_load(args), Path(args.out), tuple(args.factors), progress=terminal_progress())


def _validate(args: argparse.Namespace) -> int:
    from mfv_jsb.studies.scenario import read_yaml
    path = _scenario_path(args.file)
    data = read_yaml(path)
    if isinstance(data, dict) and "campaign" in data:
        from mfv_jsb.campaign.spec import load_campaign
        c = load_campaign(path)
        print(f"{args.file}: ok, campaign {c.name!r}: {c.samples} samples x {len(c.study.runs)} arm(s), "
              f"{len(c.dispersions)} dispersed parameter(s)")
        return 0
    study = _load(args)
    from mfv_jsb.studies.study import check_start
    check_start(study)
    print(f"{args.file}: ok, study {study.name!r} with {len(study.runs)} run(s): "
          + ", ".join(f"{r.name} ({r.controller}, {r.plant})" for r in study.runs))
    return 0


def _list(args: argparse.Namespace) -> int:
    from mfv_jsb.vehicle.paths import project_root
    from mfv_jsb.studies.scenario import list_presets
    from mfv_jsb.control.registry import registered
    print("controllers (registered; a scenario may also name module:Class or file.py:Class):")
    for name, cls in registered().items():
        paths = "/".join(k for k, v in (("compiled", cls.kernel), ("python", cls.step)) if v)
        print(f"  {name} [{paths}]: {cls.description}; parameters "
              f"{', '.join(p.name for p in cls.parameters())}")
    print("presets:")
    for ctrl, names in list_presets().items():
        print(f"  {ctrl}: {', '.join(names)}")
    import yaml
    files = sorted((project_root() / "scenarios").glob("*.yaml"))
    campaigns = [p for p in files if "campaign" in (yaml.safe_load(p.read_text()) or {})]
    for title, group in (("scenarios", [p for p in files if p not in campaigns]), ("campaigns", campaigns)):
        print(f"{title}:")
        for p in group:
            print(f"  {p.name}")
    return 0


def _trim(args: argparse.Namespace) -> int:
    from mfv_jsb.vehicle.aero import load_aircraft
    from mfv_jsb.vehicle.model import ReducedModel
    from mfv_jsb.plants import jsbsim

    gamma = math.radians(args.gamma_deg)
    if args.plant == "jsbsim":
        tr = jsbsim.trim(args.V, args.h, args.xi, gamma)
    else:
        tr = ReducedModel(load_aircraft()).trim(args.V, args.h, args.xi, gamma)
    print(json.dumps(tr.as_dict(), indent=2))
    return 0


def _modes(args: argparse.Namespace) -> int:
    from mfv_jsb.studies.modes import modes_main
    return modes_main(Path(args.out), tuple(args.xi), args.V, args.h)


def _bench(args: argparse.Namespace) -> int:
    from mfv_jsb.bench import bench_main
    return bench_main(args)


def _campaign(args: argparse.Namespace) -> int:
    from mfv_jsb.campaign.runner import campaign_progress, fly_campaign, read_results, columns
    from mfv_jsb.campaign.spec import load_campaign
    from mfv_jsb.campaign.summary import write_summary

    campaign = load_campaign(_scenario_path(args.file), plant_override=args.plant)
    try:
        outcome = fly_campaign(campaign, Path(args.out), workers=args.workers, scheduler=args.scheduler,
                               resume=args.resume, max_samples=args.max_samples, plant=args.plant,
                               progress=campaign_progress())
    except KeyboardInterrupt:
        print(f"mfv-jsb campaign: interrupted; the rows written are kept in {Path(args.out) / campaign.name}: "
              "continue with --resume", file=sys.stderr)
        return 130
    rows, _ = read_results(outcome.campaign_dir / "results.csv", columns(campaign))
    write_summary(campaign, outcome.campaign_dir, rows)
    failed = sum(r["status"] != "ok" for r in rows)
    print(f"{campaign.name}: {outcome.done}/{outcome.total} samples, {len(rows)} rows "
          f"({outcome.written} now, {failed} did not fly their whole duration)")
    if not outcome.complete:
        print(f"{outcome.total - outcome.done} samples to go: continue with --resume")
    print(f"summary: {outcome.campaign_dir / 'summary.md'}")
    return 0


def _rerun(args: argparse.Namespace) -> int:
    from mfv_jsb.campaign.runner import rerun

    out = rerun(Path(args.dir), args.sample, Path(args.out) if args.out else None)
    for line in out.mismatches:
        print(f"mismatch: {line}")
    print(f"sample {args.sample}: {'matches' if out.matches else 'DIFFERS FROM'} the campaign rows; "
          f"files in {out.rerun_dir}")
    return 0 if out.matches else 1


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got {text}")
    return value


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="mfv-jsb", description=__doc__)
    p.add_argument("-v", "--verbose", action="store_true", help="show JSBSim's log messages")
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="fly every run of a scenario file and write results and figures")
    r.add_argument("file", nargs="?", default=None,
                   help=f"scenario YAML (default: the shipped {DEFAULT_SCENARIO})")
    r.add_argument("--plant", choices=("jsbsim", "reduced", "both"), default=None,
                   help="override every run's plant (both: fly each run on both plants)")
    r.add_argument("--out", default="runs", help="output folder (default runs/)")
    r.set_defaults(func=_run)

    v = sub.add_parser("validate", help="check a scenario or campaign file without flying it")
    v.add_argument("file")
    v.set_defaults(func=_validate)

    ls = sub.add_parser("list", help="list controllers, their presets and shipped scenarios")
    ls.set_defaults(func=_list)

    t = sub.add_parser("trim", help="trim the vehicle and print alpha, theta, elevator, throttle as JSON")
    t.add_argument("--plant", choices=("reduced", "jsbsim"), default="reduced")
    t.add_argument("--V", type=float, default=50.0, help="airspeed, m/s (default 50)")
    t.add_argument("--h", type=float, default=3000.0, help="altitude above sea level, m (default 3000)")
    t.add_argument("--xi", type=float, default=0.0, help="span deformation in [0, 1] (default 0)")
    t.add_argument("--gamma-deg", type=float, default=0.0, help="flight-path angle, deg (default 0)")
    t.set_defaults(func=_trim)

    m = sub.add_parser("modes", help="trims, linearisations and modes of both plants across xi")
    m.add_argument("--xi", type=float, nargs="+", default=[0.0, 0.25, 0.5, 0.75, 1.0])
    m.add_argument("--V", type=float, default=50.0, help="airspeed, m/s (default 50)")
    m.add_argument("--h", type=float, default=3000.0, help="altitude, m (default 3000)")
    m.add_argument("--out", default="runs/modes", help="output folder (default runs/modes)")
    m.set_defaults(func=_modes)

    ts = sub.add_parser("timestep", help="fly a scenario at dt, dt/2, dt/4 on both plants; "
                        "max tracking errors against the step")
    ts.add_argument("file", nargs="?", default=None,
                    help=f"scenario YAML (default: the shipped {DEFAULT_SCENARIO})")
    ts.add_argument("--factors", type=_positive_int, nargs="+", default=[1, 2, 4],
                    help="divisors of dt_plant_s and dt_control_s (default 1 2 4)")
    ts.add_argument("--out", default="runs", help="output folder (default runs/; files in OUT/timestep/<study>/)")
    ts.set_defaults(func=_timestep)

    c = sub.add_parser("campaign", help="fly a Monte Carlo campaign: dispersed faults and uncertainty, "
                                        "results streamed to one CSV, summary and figures")
    c.add_argument("file", help="campaign YAML (scenarios/campaign-*.yaml)")
    c.add_argument("--plant", choices=("reduced", "jsbsim"), default=None,
                   help="override every arm's plant (default: the campaign's, else the base scenario's)")
    c.add_argument("--workers", type=_positive_int, default=None,
                   help="local worker processes (default: the cores)")
    c.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="a Dask distributed scheduler, e.g. tcp://host:8786 (pip install 'mfv-jsb[cluster]')")
    c.add_argument("--out", default="runs", help="output folder (default runs/; files in OUT/<campaign>/)")
    c.add_argument("--resume", action="store_true",
                   help="complete an interrupted campaign without redoing finished samples")
    c.add_argument("--max-samples", type=_positive_int, default=None, metavar="N",
                   help="fly at most N of the missing samples now (--resume continues)")
    c.set_defaults(func=_campaign)

    rr = sub.add_parser("rerun", help="fly one sample of a campaign again in full detail "
                                      "(time series, metrics, figures) and compare with its rows")
    rr.add_argument("dir", help="the campaign folder (OUT/<campaign>)")
    rr.add_argument("sample", type=int, help="sample index")
    rr.add_argument("--out", default=None, help="output folder (default DIR/rerun; files in OUT/sample-N/)")
    rr.set_defaults(func=_rerun)

    from mfv_jsb.bench import add_arguments as bench_arguments
    b = sub.add_parser("bench", help="measure speed side by side: JSBSim floor, closed loops, "
                                     "batches, paper study, memory")
    bench_arguments(b)
    b.set_defaults(func=_bench)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code (0 done, 1 a run ended early, 2 bad input)."""
    args = _parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return args.func(args)
    except ScenarioError as exc:
        print(f"mfv-jsb {args.command}: {exc}", file=sys.stderr)
        return 2
    except (TrimError, CampaignError) as exc:     # bad input found past the schema; other errors
        print(f"mfv-jsb {args.command}: {exc}", file=sys.stderr)   # are bugs and keep their traceback
        return 2


if __name__ == "__main__":
    sys.exit(main())
