"""Closed-loop comparison of the two plants (issue "High-fidelity vs reduced model"), and the
time-step study.

:func:`compare_outcomes` takes one study flown on JSBSim and on the reduced model (Eq. 1) and,
for every run both have (same run name), puts both time series on a common time grid, measures
how far the states and the applied inputs are apart and how the tracking metrics differ, and
writes ``compare.md``, ``compare.json`` and overlay figures. On the command line
(``mfv-jsb run --plant both``) the folder is ``OUT/compare/<study>/``, beside
``OUT/jsbsim/<study>/`` and ``OUT/reduced/<study>/`` (:func:`compare_main`).

Common grid: the logged times of the run with the coarser logging step, restricted to the time
both runs flew; both series are linearly interpolated onto it (with the same dt and logging
step that is the shared ``t`` itself, unchanged). When one run stopped early, only the overlap
is compared, the tracking metrics of *both* runs are recomputed over that overlap, and the run's
``note`` says so. Differences are always JSBSim minus reduced; statistics use the finite samples.

``compare.json`` keys:

- ``study``: study name; ``difference``: ``"jsbsim - reduced"``;
  ``summaries``: {plant: path of that plant's ``summary.md``};
- ``runs``: {run name: {
    ``status``: {plant: status}, ``t_end_s``: {plant: last logged time},
    ``overlap_s``: [t_start, t_end] compared, ``samples``: points of the common grid,
    ``truncated``: true when a run stopped before the other (only the overlap compared),
    ``note``: plain text (empty when the whole runs were compared),
    ``series``: {column: {``max_abs``, ``rms``, ``t_at_max_s``}} for the columns of
    :data:`SERIES` (units as in ``timeseries.csv``: m/s, deg, deg/s, m, throttle fraction),
    ``metrics``: {metric: {``jsbsim``, ``reduced``, ``diff``}} for :data:`TRACKING_METRICS`
    (dotted paths into ``metrics.json``) and ``recovery_s@<t>s <actuator> <kind>`` per fault
    event (None where a value is None),
    ``effects``: {plant: realism effects that plant models} (only when the run has any on),
    ``figures``: overlay PNGs relative to the folder, each with its PDF beside it}};
- ``only_on``: {plant: run names flown on that plant only}.

:func:`timestep_study` flies every run of a study at dt, dt/2, dt/4 on both plants, twice: the
plant step alone divided (the control step held: does the plant's integration converge?) and
both steps divided (adds the controller's own sample rate, part of the controller rather than of
the integration); :func:`write_timestep_study` writes ``timestep.md`` and ``timestep.json``
(keys in its docstring); :func:`timestep_main` is the command.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from mfv_jsb.realism.blocks import effects_by_plant
from mfv_jsb.results.forked import run_forked
from mfv_jsb.results.metrics import metric_at
from mfv_jsb.results.plots import (Panel, decimate, draw_envelope, draw_faults, draw_limits, new_figure,
                                   pixel_columns, run_colours, markdown_figure, run_label, single_line,
                                   write_figure)
from mfv_jsb.results.report import atomic_write_text, fmt_number, markdown_table, to_json
from mfv_jsb.studies.scenario import Study
from mfv_jsb.loop.simulate import RunResult, run
from mfv_jsb.studies.study import StudyOutcome, metrics_of

__all__ = ["DIVISIONS", "OVERLAYS", "SERIES", "TIMESTEP_METRICS", "TRACKING_METRICS", "compare_main",
           "compare_outcomes", "compare_runs", "overlay_figure", "timestep_main", "timestep_study",
           "write_timestep_study"]

PLANTS = ("jsbsim", "reduced")
#: Time-series columns compared: states, then the applied (post-fault, post-limit) inputs.
SERIES = ("V", "alpha_deg", "theta_deg", "q_dps", "h", "de_deg", "throttle")
#: Tracking metrics compared (dotted paths into metrics.json).
TRACKING_METRICS = ("max_abs_e1_deg", "max_abs_e2", "rms_e1_deg", "rms_e2",
                    "envelope.e1.plotted", "envelope.e1.guaranteed",
                    "envelope.e2.plotted", "envelope.e2.guaranteed",
                    "max_abs_h_err", "max_abs_h_err_after_70s")
#: Metrics of the time-step study.
TIMESTEP_METRICS = ("max_abs_e1_deg", "max_abs_e2", "rms_e1_deg", "rms_e2", "max_abs_h_err")
#: What the time-step study divides by each factor: ``plant``, the plant step alone (the control
#: step held, so only the plant's integration changes: its convergence), and ``both``, the plant
#: and the control step (adds the sensitivity of a discrete controller to its own rate).
DIVISIONS = ("plant", "both")
_STYLE = {"jsbsim": ("-", "JSBSim 6-DOF (solid)"), "reduced": ("--", "reduced, Eq. 1 (dashed)")}


#: Overlay figures per run: key (file ``<run>_<key>.png``), title, panels (plots.Panel; only
#: the first column of each is drawn, and its difference beside it).
OVERLAYS = (
    ("states", "States", (
        Panel("V [m/s]", single_line("V")), Panel("h [m]", single_line("h")),
        Panel("theta [deg]", single_line("theta_deg")), Panel("alpha [deg]", single_line("alpha_deg")),
        Panel("q [deg/s]", single_line("q_dps")))),
    ("errors", "Tracking errors and prescribed envelopes", (
        Panel("e1 = theta - theta_d [deg]", single_line("e1_deg"), envelope=0),
        Panel("e2 = V - V_d [m/s]", single_line("e2"), envelope=1))),
    ("inputs", "Applied inputs (after faults and limits)", (
        Panel("delta_e [deg]", single_line("de_deg"), limits="elevator"),
        Panel("throttle [-]", single_line("throttle"), limits="throttle"))),
)


# ----------------------------------------------------------------------------- one run

def _t(result: RunResult) -> np.ndarray:
    return np.asarray(result.series["t"], dtype=float)


def _common_grid(a: RunResult, b: RunResult) -> np.ndarray:
    """The coarser run's logged times inside the time both runs flew (module docstring)."""
    ta, tb = _t(a), _t(b)
    if ta.size < 2 or tb.size < 2:
        return np.empty(0)
    coarse = ta if np.median(np.diff(ta)) >= np.median(np.diff(tb)) else tb
    eps = 1e-9 * max(1.0, abs(coarse[-1]))
    t0, t1 = max(ta[0], tb[0]), min(ta[-1], tb[-1])
    return coarse[(coarse >= t0 - eps) & (coarse <= t1 + eps)]


def _on_grid(result: RunResult, column: str, grid: np.ndarray) -> np.ndarray:
    return np.interp(grid, _t(result), np.asarray(result.series[column], dtype=float))


def _until(result: RunResult, t_end: float) -> RunResult:
    """``result`` with its samples after ``t_end`` dropped."""
    keep = _t(result) <= t_end + 1e-9 * max(1.0, abs(t_end))
    return replace(result, series={k: np.asarray(v)[keep] for k, v in result.series.items()})


def _stats(diff: np.ndarray, grid: np.ndarray) -> dict[str, float | None]:
    ok = np.isfinite(diff)
    if not ok.any():
        return {"max_abs": None, "rms": None, "t_at_max_s": None}
    d, t = np.abs(diff[ok]), grid[ok]
    i = int(np.argmax(d))
    return {"max_abs": float(d[i]), "rms": math.sqrt(float(np.mean(d * d))), "t_at_max_s": float(t[i])}


def _metric_values(m: Mapping[str, Any]) -> dict[str, float | None]:
    values = {path: metric_at(m, path) for path in TRACKING_METRICS}
    for r in m["recovery"]:
        values[f"recovery_s@{r['t']:g}s {r['actuator']} {r['kind']}"] = r["recovery_s"]
    return values


def _metric_diffs(mj: Mapping[str, Any], mr: Mapping[str, Any]) -> dict[str, dict]:
    vj, vr = _metric_values(mj), _metric_values(mr)
    return {k: {"jsbsim": vj[k], "reduced": vr.get(k),
                "diff": None if vj[k] is None or vr.get(k) is None else vj[k] - vr[k]}
            for k in vj}


def compare_runs(jsbsim: RunResult, reduced: RunResult) -> dict[str, Any]:
    """Differences of one run flown on both plants (one ``runs`` entry of compare.json).

    Parameters
    ----------
    jsbsim, reduced : RunResult
        The same run on each plant.

    Returns
    -------
    dict
        ``status``, ``t_end_s``, ``overlap_s``, ``samples``, ``truncated``, ``note``, ``series``,
        ``metrics`` (module docstring); no ``figures``.
    """
    pair = {"jsbsim": jsbsim, "reduced": reduced}
    grid = _common_grid(jsbsim, reduced)
    t_end = {p: float(_t(r)[-1]) if _t(r).size else None for p, r in pair.items()}
    if grid.size == 0:
        return {"status": {p: r.status for p, r in pair.items()}, "t_end_s": t_end,
                "overlap_s": None, "samples": 0, "truncated": True,
                "note": "fewer than two samples on a plant: nothing to compare",
                "series": {}, "metrics": {}}
    t0, t1 = float(grid[0]), float(grid[-1])
    truncated = any(abs(t - t1) > 1e-9 * max(1.0, t1) for t in t_end.values())
    note = ""
    if truncated:
        early = min(pair, key=lambda p: t_end[p])
        note = (f"{early} stopped at {t_end[early]:g} s ({pair[early].status}); "
                f"compared over the overlap {t0:g}-{t1:g} s, metrics of both recomputed over it")
    series = {c: _stats(_on_grid(jsbsim, c, grid) - _on_grid(reduced, c, grid), grid) for c in SERIES}
    mj, mr = (metrics_of(_until(r, t1)) for r in (jsbsim, reduced))
    out = {"status": {p: r.status for p, r in pair.items()}, "t_end_s": t_end,
           "overlap_s": [t0, t1], "samples": int(grid.size), "truncated": truncated,
           "note": note, "series": series, "metrics": _metric_diffs(mj, mr)}
    if jsbsim.spec.realism.effects:          # which realism effects each plant models (issue 12)
        out["effects"] = effects_by_plant(jsbsim.spec.realism)
    return out


# ----------------------------------------------------------------------------- figures

def overlay_figure(key: str, jsbsim: RunResult, reduced: RunResult, title: bool = True) -> Figure:
    """One overlay figure of :data:`OVERLAYS` for a run: left both plants (JSBSim solid,
    reduced dashed), right their difference JSBSim minus reduced on the common grid; without its
    title when ``title`` is False (``--figure-titles none``).

    Returns
    -------
    matplotlib.figure.Figure
        With an Agg canvas attached.
    """
    _, heading, panels = next(o for o in OVERLAYS if o[0] == key)
    results = (jsbsim, reduced)
    colours = run_colours(2)
    grid = _common_grid(jsbsim, reduced)
    width = 13.0
    fig = new_figure(width, 1.6 + 2.6 * len(panels))
    bins = pixel_columns(width)          # min/max spans narrower than a pixel, as a study's figures
    axes = fig.subplots(len(panels), 2, sharex=True, squeeze=False,
                        gridspec_kw={"width_ratios": (3, 2)})
    for row, ((ax, ax_diff), panel) in enumerate(zip(axes, panels)):
        column = panel.lines[0][0]
        handles = []
        for plant, r, c in zip(PLANTS, results, colours):
            ls, label = _STYLE[plant]
            ax.plot(*decimate(_t(r), np.asarray(r.series[column], float), bins), ls=ls, lw=1.3,
                    color=c, zorder=4)
            handles.append(Line2D([], [], ls=ls, color=c, label=label))
        if panel.envelope is not None:   # [choice] zoomed: the plants differ at the errors' scale
            handles += draw_envelope(ax, results, colours, panel.envelope, zoom=True,
                                     names=("JSBSim", "reduced"))
        if panel.limits:
            handles += draw_limits(ax, results, panel.limits, [column])
        ax.set_ylabel(panel.ylabel)
        ax.legend(handles=handles, fontsize=7, loc="best", framealpha=0.85)
        ax_diff.plot(*decimate(grid, _on_grid(jsbsim, column, grid) - _on_grid(reduced, column, grid), bins),
                     lw=1.0, color="0.2")
        for a in (ax, ax_diff):
            draw_faults(a, results, labelled=row == 0)
        name, unit = panel.ylabel.split(" = ")[0].split(" [")[0], panel.ylabel[panel.ylabel.rfind("["):]
        ax_diff.set_ylabel(f"Δ {name} {unit}")
        for a in (ax, ax_diff):
            a.grid(True, lw=0.4, alpha=0.5)
    axes[0][1].set_title("JSBSim minus reduced", fontsize=9)
    for a in axes[-1]:
        a.set_xlabel("t [s]")
        a.set_xlim(left=0.0)
    if title:
        fig.suptitle(f"{heading}: {run_label(jsbsim)}, JSBSim vs reduced model", fontsize=11)
    return fig


# ----------------------------------------------------------------------------- a study

def _triple(m: Mapping[str, Any] | None) -> str:
    return "—" if m is None else f"{fmt_number(m['jsbsim'])} / {fmt_number(m['reduced'])} / {fmt_number(m['diff'])}"


def _compare_md(doc: Mapping[str, Any]) -> str:
    runs = doc["runs"]
    names = list(runs)
    md = [f"# {doc['study']}: JSBSim vs reduced model (closed loop)", "",
          "Differences are JSBSim minus reduced, on a common time grid "
          "(`compare.json` has every number). Summaries: "
          + ", ".join(f"[{p}]({path})" for p, path in doc["summaries"].items()) + ".", ""]
    for stat, what in (("max_abs", "Maximum"), ("rms", "RMS")):
        md += [f"## {what} |difference| of states and applied inputs", ""]
        md += markdown_table(["run", "compared [s]", *SERIES],
                     [[n, fmt_number(runs[n]["overlap_s"] and runs[n]["overlap_s"][1]),
                       *(fmt_number(runs[n]["series"].get(c, {}).get(stat)) for c in SERIES)]
                      for n in names])
        md.append("")
    md += ["Units: V m/s, angles deg, q deg/s, h m, throttle fraction.", "",
           "## Tracking metrics: JSBSim / reduced / difference", ""]
    metrics = list(dict.fromkeys(k for n in names for k in runs[n]["metrics"]))
    md += markdown_table(["metric", *names], [[k, *(_triple(runs[n]["metrics"].get(k)) for n in names)]
                                      for k in metrics])
    effects = [[n, *(", ".join(runs[n]["effects"][p]) or "none" for p in PLANTS)]
               for n in names if runs[n].get("effects")]
    if effects:
        md += ["", "## Realism effects each plant models", "",
               *markdown_table(["run", *PLANTS], effects)]
    notes = [f"{n}: {runs[n]['note']}." for n in names if runs[n]["note"]]
    notes += [f"Flown on {p} only (not compared): {', '.join(rs)}."
              for p, rs in doc["only_on"].items() if rs]
    if notes:
        md += ["", "## Notes", "", *(f"- {x}" for x in notes)]
    md += ["", "## Figures", "", "JSBSim solid, reduced dashed; right column the difference.", ""]
    md += [line for n in names for f in runs[n]["figures"] for line in markdown_figure(f)]
    return "\n".join(md) + "\n"


def compare_outcomes(jsbsim: StudyOutcome, reduced: StudyOutcome, out_dir: Path,
                     figures: bool = True, titles: bool = True) -> tuple[Path, Path]:
    """Compare a study flown on both plants; write ``compare.md``, ``compare.json``, figures.

    Parameters
    ----------
    jsbsim, reduced : StudyOutcome
        The same study flown on each plant (:func:`mfv_jsb.studies.study.fly_study`). Runs are paired
        by name; runs on one plant only are listed, not compared.
    out_dir : Path
        Folder of the comparison (created if needed); figures go to ``out_dir/figures`` as
        ``<run>_states.png``, ``<run>_errors.png``, ``<run>_inputs.png``, each with its PDF
        copy (:func:`mfv_jsb.results.plots.write_figure`). The command line
        uses ``OUT/compare/<study>``.
    figures : bool
        Draw the overlays (forked, one worker per core: :func:`mfv_jsb.results.forked.run_forked`);
        False (``--no-figures``) lists none.
    titles : bool
        Give the overlays their titles (False: ``--figure-titles none``).

    Returns
    -------
    (Path, Path)
        ``compare.md`` and ``compare.json`` (keys in the module docstring). Every file is
        written atomically.
    """
    out_dir = Path(out_dir)
    by_plant = {"jsbsim": {r.spec.name: r for r in jsbsim.results},
                "reduced": {r.spec.name: r for r in reduced.results}}
    names = [n for n in by_plant["jsbsim"] if n in by_plant["reduced"]]
    runs, jobs = {}, []

    def overlay(key: str, pair: tuple[RunResult, RunResult], png: Path) -> Callable[[], object]:
        return lambda: write_figure(overlay_figure(key, *pair, title=titles), png)

    for name in names:
        pair = (by_plant["jsbsim"][name], by_plant["reduced"][name])
        entry = compare_runs(*pair)
        pngs = [out_dir / "figures" / f"{name}_{key}.png" for key, _, _ in OVERLAYS] if figures else []
        jobs += [overlay(key, pair, png) for (key, _, _), png in zip(OVERLAYS, pngs)]
        entry["figures"] = [os.path.relpath(f, out_dir) for f in pngs]
        runs[name] = entry
    run_forked(jobs)
    doc = {"study": jsbsim.study_dir.name, "difference": "jsbsim - reduced",
           "summaries": {p: os.path.relpath(o.study_dir / "summary.md", out_dir)
                         for p, o in zip(PLANTS, (jsbsim, reduced))},
           "runs": runs,
           "only_on": {p: [n for n in by_plant[p] if n not in names] for p in PLANTS}}
    return (atomic_write_text(out_dir / "compare.md", _compare_md(doc)),
            atomic_write_text(out_dir / "compare.json", to_json(doc)))


def compare_main(jsbsim: StudyOutcome, reduced: StudyOutcome, out: Path, figures: bool = True,
                 titles: bool = True) -> int:
    """``mfv-jsb run --plant both``, after both flights: compare into ``out/compare/<study>``.

    Prints one line per run (largest theta, V, h differences) and the path of ``compare.md``.

    Returns
    -------
    int
        0 (the flights' own status decides the exit code).
    """
    md, js = compare_outcomes(jsbsim, reduced, Path(out) / "compare" / jsbsim.study_dir.name, figures, titles)
    for name, r in json.loads(js.read_text())["runs"].items():
        s = r["series"]
        if not s:                        # a run that stopped at its first step on a plant
            print(f"{name} JSBSim vs reduced: {r['note']}")
            continue
        print(f"{name} JSBSim vs reduced: max|Δtheta| {fmt_number(s['theta_deg']['max_abs'])} deg, "
              f"max|ΔV| {fmt_number(s['V']['max_abs'])} m/s, max|Δh| {fmt_number(s['h']['max_abs'])} m"
              + (f" ({r['note']})" if r["note"] else ""))
    print(f"comparison: {md}")
    return 0


# ----------------------------------------------------------------------------- time steps

def timestep_study(
    study: Study,
    factors: Sequence[int] = (1, 2, 4),
    plants: Sequence[str] = PLANTS,
    progress: Callable[[int, int, RunResult], None] | None = None,
    divisions: Sequence[str] = DIVISIONS,
) -> dict[str, Any]:
    """Fly every run of ``study`` at dt / factor on each plant; its maximum tracking errors.

    Parameters
    ----------
    study : Study
        The runs; their plant is replaced by each of ``plants``.
    factors : sequence of int
        Divisors of the steps (the logging stride, in control steps, is kept: with the control
        step divided, finer steps log more samples).
    plants : sequence of {"jsbsim", "reduced"}
    progress : callable, optional
        Called after each flight with (index, count, result).
    divisions : sequence of {"plant", "both"}
        What each factor divides (:data:`DIVISIONS`): ``plant``, ``dt_plant_s`` alone, or
        ``both``, ``dt_plant_s`` and ``dt_control_s``. Factor 1 is flown once for all.

    Returns
    -------
    dict
        ``study``, ``factors``, ``plants``, ``divisions``, ``metrics`` (:data:`TIMESTEP_METRICS`)
        and ``runs``: {run: {plant: {division: [one entry per factor: ``factor``,
        ``dt_plant_s``, ``dt_control_s``, ``status``, ``t_end_s``, ``values`` {metric: value},
        ``change_vs_finest`` {metric: value minus the value at the largest factor of that
        division}]}}}.
    """
    factors = sorted(set(int(f) for f in factors))
    if not factors or factors[0] < 1:
        raise ValueError(f"factors must be integers >= 1, got {factors}")
    divisions = list(dict.fromkeys(divisions))
    unknown = [d for d in divisions if d not in DIVISIONS]
    if unknown or not divisions:
        raise ValueError(f"divisions must be some of {DIVISIONS}, got {divisions}")
    out: dict[str, Any] = {"study": study.name, "factors": factors, "plants": list(plants),
                           "divisions": divisions, "metrics": list(TIMESTEP_METRICS), "runs": {}}
    steps = {(d, f) for d in divisions for f in factors}
    flights = {(f, 1 if f == 1 or d == "plant" else f) for d, f in steps}
    count, done = len(study.runs) * len(plants) * len(flights), 0
    for spec in study.runs:
        per_plant = out["runs"].setdefault(spec.name, {})
        for plant in plants:
            flown: dict[tuple[int, int], dict[str, Any]] = {}
            for fp, fc in sorted(flights):
                dtp, dtc = spec.dt_plant_s / fp, spec.dt_control_s / fc
                result = run(replace(spec, plant=plant, dt_plant_s=dtp, dt_control_s=dtc))
                m = metrics_of(result)
                flown[fp, fc] = {"dt_plant_s": dtp, "dt_control_s": dtc, "status": result.status,
                                 "t_end_s": float(_t(result)[-1]) if _t(result).size else None,
                                 "values": {k: m[k] for k in TIMESTEP_METRICS}}
                done += 1
                if progress:
                    progress(done, count, result)
            per_division = per_plant.setdefault(plant, {})
            for d in divisions:
                entries = [{"factor": f, **flown[f, 1 if d == "plant" else f]} for f in factors]
                finest = entries[-1]["values"]
                for e in entries:
                    e["change_vs_finest"] = {k: None if v is None or finest[k] is None else v - finest[k]
                                             for k, v in e["values"].items()}
                per_division[d] = entries
    return out


_DIVIDED = {"plant": "plant step divided, control step held", "both": "plant and control step divided"}


def _timestep_md(ts: Mapping[str, Any]) -> str:
    keys = ts["metrics"]
    md = [f"# {ts['study']}: tracking errors against the time step", "",
          f"Every run flown with its steps divided by {ts['factors']}: "
          + "; ".join(f"`{d}`, {_DIVIDED[d]}" for d in ts["divisions"])
          + " (`plant` alone measures the plant's integration; `both` adds the controller's own "
          "sample rate). Δ = value minus the value at the finest step of the same division.", ""]
    for name, per_plant in ts["runs"].items():
        md += [f"## {name}", ""]
        rows = [[plant, d, fmt_number(e["dt_plant_s"]), fmt_number(e["dt_control_s"]), e["status"],
                 *(f"{fmt_number(e['values'][k])} (Δ {fmt_number(e['change_vs_finest'][k])})" for k in keys)]
                for plant, per_division in per_plant.items() for d, entries in per_division.items()
                for e in entries]
        md += markdown_table(["plant", "divided", "dt_plant [s]", "dt_control [s]", "status", *keys],
                             rows) + [""]
    return "\n".join(md)


def write_timestep_study(ts: Mapping[str, Any], out_dir: Path) -> tuple[Path, Path]:
    """Write :func:`timestep_study`'s result as ``timestep.md`` and ``timestep.json`` (atomic).

    Returns
    -------
    (Path, Path)
        ``out_dir/timestep.md`` and ``out_dir/timestep.json`` (the dict as returned).
    """
    out_dir = Path(out_dir)
    return (atomic_write_text(out_dir / "timestep.md", _timestep_md(ts)),
            atomic_write_text(out_dir / "timestep.json", to_json(ts)))


def timestep_main(study: Study, out: Path, factors: Sequence[int] = (1, 2, 4),
                  progress: Callable[[int, int, RunResult], None] | None = None) -> int:
    """``mfv-jsb timestep``: the study into ``out/timestep/<study>``; prints the table.

    Returns
    -------
    int
        0, or 1 when a flight ended early.
    """
    ts = timestep_study(study, factors, progress=progress)
    md, _ = write_timestep_study(ts, Path(out) / "timestep" / study.name)
    print(md.read_text(), end="")
    flights = [e for per_plant in ts["runs"].values() for per_division in per_plant.values()
               for es in per_division.values() for e in es]
    return 0 if all(e["status"] == "ok" for e in flights) else 1
