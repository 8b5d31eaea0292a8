"""Writing results: one run's files and a study's summary (design.md "Contracts").

Per run (``DIR/<study>/<run>/``): ``timeseries.csv``, ``metrics.json``,
``scenario.resolved.yaml``, ``events.json``. Per study (``DIR/<study>/``): ``summary.md``,
``summary.json`` and ``figures/*.png`` with a PDF copy of each (:mod:`mfv_jsb.results.plots`).

Every file goes through :func:`~mfv_jsb.results.atomic.atomic_write_bytes` (re-exported here):
an interrupted run leaves either the previous file or none, never a truncated one that looks
complete.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml

import mfv_jsb
from mfv_jsb.control.registry import source
from mfv_jsb.mission.faults import BIAS, LOE
from mfv_jsb.results.breaches import (estimate_intervals, guaranteed_bands, interval_event,
                                     outside_intervals)
from mfv_jsb.results.atomic import atomic_write_bytes, atomic_write_text
from mfv_jsb.results.csv_text import csv_rows
from mfv_jsb.results.metrics import paper_comparison
from mfv_jsb.loop.simulate import COLUMNS, RunResult

__all__ = [
    "RUN_FILES",
    "SCENARIO2_CONTROLLERS",
    "atomic_write_bytes",
    "atomic_write_text",
    "study_kind",
    "summary",
    "write_run",
    "write_study",
]

#: The files of one run's folder (:func:`write_run`).
RUN_FILES = ("timeseries.csv", "metrics.json", "scenario.resolved.yaml", "events.json")
#: The three controllers of the paper's Scenario 2 comparison.
SCENARIO2_CONTROLLERS = ("smc_ppc", "smc", "smc_rl")
_MISSING = "—"
_SHORT_KINDS = {LOE: "LOE", BIAS: "bias"}


# ---------------------------------------------------------------------------
# Plain values for JSON / YAML

def plain_data(obj: Any, finite: bool = True) -> Any:
    """Nested plain Python values: dataclasses -> dicts, tuples -> lists, numpy -> Python,
    paths and enums -> strings; with ``finite``, non-finite floats -> None (JSON has no NaN
    or inf; YAML has, and keeps e.g. an onset ``.inf`` = never)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: plain_data(getattr(obj, f.name), finite) for f in dataclasses.fields(obj)}
    if isinstance(obj, Mapping):
        return {str(k): plain_data(v, finite) for k, v in obj.items()}
    if isinstance(obj, tuple) and hasattr(obj, "_asdict"):
        return plain_data(obj._asdict(), finite)
    if isinstance(obj, (list, tuple, set, frozenset)):
        return [plain_data(v, finite) for v in obj]
    if isinstance(obj, np.ndarray):
        return plain_data(obj.tolist(), finite)
    if isinstance(obj, np.generic):
        return plain_data(obj.item(), finite)
    if isinstance(obj, float):
        return obj if math.isfinite(obj) or not finite else None
    if isinstance(obj, (Path, enum.Enum)):
        return str(obj.value if isinstance(obj, enum.Enum) else obj)
    return obj


def to_json(obj: Any) -> str:
    """Indented JSON of :func:`plain_data` (non-finite floats as null)."""
    return json.dumps(plain_data(obj), indent=2, allow_nan=False) + "\n"


# ---------------------------------------------------------------------------
# One run

def _timeseries_csv(series: Mapping[str, np.ndarray]) -> str:
    missing = [c for c in COLUMNS if c not in series]
    if missing:
        raise ValueError(f"series is missing column(s) {missing}")
    columns = COLUMNS + tuple(c for c in series if c not in COLUMNS)   # block outputs append
    table = np.column_stack([np.asarray(series[c], dtype=float) for c in columns]) \
        if len(series[COLUMNS[0]]) else np.empty((0, len(columns)))
    # The bytes np.savetxt(fmt="%.9g") writes (tests/test_report.py holds them equal), compiled
    return ",".join(columns) + "\n" + csv_rows(table)


def write_run(
    run_dir: Path | str,
    result: RunResult,
    metrics: Mapping[str, Any],
    resolved_run: Mapping[str, Any],
    *,
    seed: int | None = None,
) -> list[Path]:
    """Write one run's files into ``run_dir`` (created if needed).

    Parameters
    ----------
    run_dir : path-like
        The run's folder, ``DIR/<study>/<run>``.
    result : RunResult
        The run (its ``series`` and ``events`` are written).
    metrics : mapping
        From :func:`mfv_jsb.results.metrics.compute_metrics`.
    resolved_run : mapping
        The fully resolved run description (defaults filled in) for
        ``scenario.resolved.yaml``. ``controller_source`` (where the controller's code came
        from and its sha256, :func:`mfv_jsb.control.registry.source`; also in ``metrics.json``),
        ``package_version``, ``jsbsim_version`` and ``seed`` are added unless it already has them.
    seed : int, optional
        The run's seed, recorded when ``resolved_run`` has none (None = deterministic run).

    Returns
    -------
    list of Path
        ``timeseries.csv``, ``metrics.json``, ``scenario.resolved.yaml``, ``events.json``.
    """
    import jsbsim  # the version recorded is the one installed, whichever plant flew

    run_dir = Path(run_dir)
    origin = source(result.spec.controller, result.spec.search_path)   # the code that flew, by hash
    metrics = {**metrics, "controller_source": origin}
    resolved = plain_data(dict(resolved_run), finite=False)
    resolved.setdefault("controller_source", origin)
    resolved.setdefault("package_version", mfv_jsb.__version__)
    resolved.setdefault("jsbsim_version", jsbsim.__version__)
    resolved.setdefault("seed", seed)
    events = [{"t": float(e.t), "kind": e.kind, "detail": e.detail} for e in result.events]
    events += [interval_event(iv) for iv in
               outside_intervals(result.series, guaranteed_bands(result.spec))
               + estimate_intervals(result.series)]
    events.sort(key=lambda e: e["t"])           # stable: at equal times the run's events first
    files = {
        "timeseries.csv": _timeseries_csv(result.series),
        "metrics.json": to_json(metrics),
        "scenario.resolved.yaml": yaml.safe_dump(resolved, sort_keys=False, allow_unicode=True),
        "events.json": to_json(events),
    }
    return [atomic_write_text(run_dir / name, text) for name, text in files.items()]


# ---------------------------------------------------------------------------
# A study

def study_kind(results: Sequence[RunResult]) -> Literal["scenario1", "scenario2"] | None:
    """Which paper comparison a study's runs make (paper-model.md section 11).

    Returns
    -------
    {"scenario1", "scenario2"} or None
        ``"scenario2"`` when the runs are the three controllers SMC+PPC, SMC and SMC-RL, one
        run each, under the same faults; ``"scenario1"`` when every run flies SMC+PPC and
        the runs differ in their fault sets (several fault cases); None otherwise.
    """
    if not results:
        return None
    controllers = [r.spec.controller for r in results]
    faults = {r.spec.faults for r in results}
    if sorted(controllers) == sorted(SCENARIO2_CONTROLLERS) and len(faults) == 1:
        return "scenario2"
    if set(controllers) == {"smc_ppc"} and len(faults) == len(results) >= 2:
        return "scenario1"
    return None


def fmt_number(x: Any) -> str:
    """3 significant digits; None as a dash."""
    if x is None:
        return _MISSING
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return str(x)
    if isinstance(x, int):
        return str(x)
    return f"{x:.3g}" if math.isfinite(x) else str(x)


def _pct(fraction: float | None) -> str:
    """A fraction as a percentage, 3 significant digits; never rounds a shortfall up to 100 %."""
    if fraction is None:
        return _MISSING
    text = f"{100.0 * fraction:.3g}"
    if fraction < 1.0 and float(text) >= 100.0:
        text = ">99.9"
    return f"{text} %"


def _span(lo: float | None, hi: float | None) -> str:
    return _MISSING if lo is None and hi is None else f"[{fmt_number(lo)}, {fmt_number(hi)}]"


def _recovery_text(recovery: Sequence[Mapping[str, Any]]) -> str:
    if not recovery:
        return _MISSING
    def one(r: Mapping[str, Any]) -> str:
        value = _MISSING if r["recovery_s"] is None else f"{fmt_number(r['recovery_s'])} s"
        kind = _SHORT_KINDS.get(r["kind"], r["kind"])
        return f"{fmt_number(r['t'])} s {r['actuator']} {kind}: {value}"
    return "; ".join(one(r) for r in recovery)


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]],
                   numeric: bool = False) -> list[str]:
    """Lines of a markdown table (``|`` in cells escaped); ``numeric`` right-aligns the columns."""
    def line(cells: Sequence[Any]) -> str:
        return "| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |"
    rule = "---:" if numeric else "---"
    return [line(header), "|" + "|".join(rule for _ in header) + "|"] + [line(r) for r in rows]


#: Metrics tables of summary.md: (title, [(column header, cell(metrics) -> str)]).
_METRIC_TABLES = (
    ("Tracking and envelopes", (
        ("status", lambda m: m["status"]),
        ("max |e1| [deg]", lambda m: fmt_number(m["max_abs_e1_deg"])),
        ("max |e2| [m/s]", lambda m: fmt_number(m["max_abs_e2"])),
        ("RMS e1 [deg]", lambda m: fmt_number(m["rms_e1_deg"])),
        ("RMS e2 [m/s]", lambda m: fmt_number(m["rms_e2"])),
        ("e1 in ±mu1", lambda m: _pct(m["envelope"]["e1"]["plotted"])),
        ("e1 in guaranteed band", lambda m: _pct(m["envelope"]["e1"]["guaranteed"])),
        ("e2 in ±mu2", lambda m: _pct(m["envelope"]["e2"]["plotted"])),
        ("e2 in guaranteed band", lambda m: _pct(m["envelope"]["e2"]["guaranteed"])),
    )),
    ("Inputs, states, altitude and recovery", (
        ("delta_e range [deg]", lambda m: _span(m["de_min_deg"], m["de_max_deg"])),
        ("throttle range [-]", lambda m: _span(m["throttle_min"], m["throttle_max"])),
        ("alpha range [deg]", lambda m: _span(m["alpha_min_deg"], m["alpha_max_deg"])),
        ("q range [deg/s]", lambda m: _span(m["q_min_dps"], m["q_max_dps"])),
        ("max |h - h_d| [m]", lambda m: fmt_number(m["max_abs_h_err"])),
        ("after 70 s [m]", lambda m: fmt_number(m["max_abs_h_err_after_70s"])),
        ("recovery after faults", lambda m: _recovery_text(m["recovery"])),
    )),
)

#: The lateral table, of the runs with lateral metrics (:func:`mfv_jsb.results.metrics.lateral_metrics`).
_LATERAL_TABLE = ("Lateral-directional (6-DOF plant)", (
    ("max |phi| [deg]", lambda m: fmt_number(m["max_abs_phi_deg"])),
    ("max |beta| [deg]", lambda m: fmt_number(m["max_abs_beta_deg"])),
    ("aileron range [deg]", lambda m: _span(m["da_min_deg"], m["da_max_deg"])),
    ("rudder range [deg]", lambda m: _span(m["dr_min_deg"], m["dr_max_deg"])),
))


def _scenario2_roles(results: Sequence[RunResult]) -> dict[str, str]:
    return {r.spec.controller: r.spec.name for r in results}


def summary(
    study_name: str,
    results: Sequence[RunResult],
    metrics_by_run: Mapping[str, Mapping[str, Any]],
    paper_rows: Sequence[Mapping[str, Any]] | None = None,
    notes: Sequence[str] = (),
    *,
    figures: Sequence[Path | str] = (),
) -> tuple[str, dict]:
    """A study's summary: markdown text and the same content as plain data.

    Parameters
    ----------
    study_name : str
    results : sequence of RunResult
        The study's runs, in the order the tables list them.
    metrics_by_run : mapping run name -> metrics dict
        From :func:`mfv_jsb.results.metrics.compute_metrics`, one per run of ``results``.
    paper_rows : sequence of dict, optional
        Rows of :func:`mfv_jsb.results.metrics.paper_comparison` (``quantity``, ``paper``,
        ``this_study``). None: built from the runs when :func:`study_kind` recognises
        the study (scenario 2 roles are taken from the run controllers); otherwise no table.
    notes : sequence of str
        Free-text findings, one paragraph each (e.g. where the results contradict the paper).
    figures : sequence of path-like
        Figure PNGs to embed (as given, typically relative to the study folder), each with
        a link to its vector copy (:func:`mfv_jsb.results.plots.markdown_figure`).

    Returns
    -------
    markdown : str
        ``summary.md``: runs, metrics tables, "paper reports / this study", notes, figures
        (embedded as Markdown images).
    data : dict
        ``summary.json``: study, kind, runs (controller, plant, status, message, metrics),
        paper_comparison, notes, figures.
    """
    missing = [r.spec.name for r in results if r.spec.name not in metrics_by_run]
    if missing:
        raise ValueError(f"metrics_by_run has no metrics for run(s) {missing}")
    kind = study_kind(results)
    if paper_rows is None and kind is not None:
        roles = _scenario2_roles(results) if kind == "scenario2" else None
        paper_rows = paper_comparison(kind, {r.spec.name: metrics_by_run[r.spec.name] for r in results},
                                      roles=roles)
    paper_rows = [dict(row) for row in paper_rows or ()]
    figures = [str(f) for f in figures]

    md = [f"# {study_name}", ""]
    md += [f"Comparison: {kind or 'none (not a paper scenario)'}; {len(results)} run(s).", ""]
    md += markdown_table(("run", "controller", "plant", "faults (onsets)", "status", "message"),
                 [(r.spec.name, r.spec.controller, r.spec.plant,
                   _onsets(r), r.status, r.message) for r in results])
    lateral = [r for r in results if "max_abs_phi_deg" in metrics_by_run[r.spec.name]]
    for title, cells in _METRIC_TABLES + ((_LATERAL_TABLE,) if lateral else ()):
        md += ["", f"## {title}", ""]
        md += markdown_table(("run",) + tuple(h for h, _ in cells),
                     [(r.spec.name,) + tuple(cell(metrics_by_run[r.spec.name]) for _, cell in cells)
                      for r in (lateral if title == _LATERAL_TABLE[0] else results)])
    md += ["", "Fractions are of logged samples. Guaranteed band: (-delta_lo mu, delta_hi mu). "
           f"Recovery: seconds after each fault onset; {_MISSING} = not recovered before the next "
           "event or the end of the run (criterion in mfv_jsb/results/metrics.py)."]
    if paper_rows:
        md += ["", "## Paper reports / this study", ""]
        md += markdown_table(("quantity", "paper reports", "this study"),
                     [(row["quantity"], row["paper"], fmt_number(row["this_study"])) for row in paper_rows])
    if notes:
        md += ["", "## Notes", ""]
        for note in notes:
            md += [note, ""]
        md.pop()
    if figures:
        from mfv_jsb.results.plots import markdown_figure   # matplotlib only where figures are
        md += ["", "## Figures", ""]
        md += [line for f in figures for line in markdown_figure(Path(f).as_posix())][:-1]
    markdown = "\n".join(md) + "\n"

    data = {
        "study": study_name,
        "kind": kind,
        "runs": {r.spec.name: {"controller": r.spec.controller, "plant": r.spec.plant,
                               "status": r.status, "message": r.message,
                               "metrics": plain_data(metrics_by_run[r.spec.name])}
                 for r in results},
        "paper_comparison": plain_data(paper_rows),
        "notes": list(notes),
        "figures": figures,
    }
    return markdown, data


def _onsets(result: RunResult) -> str:
    times = sorted({e.t for e in result.events if e.kind == "fault"})
    return "healthy" if not times else ", ".join(f"{t:g} s" for t in times)


def write_study(
    study_dir: Path | str,
    study_name: str,
    results: Sequence[RunResult],
    metrics_by_run: Mapping[str, Mapping[str, Any]],
    paper_rows: Sequence[Mapping[str, Any]] | None = None,
    notes: Sequence[str] = (),
    *,
    figures: Sequence[Path | str] | None = None,
    titles: bool = True,
) -> tuple[Path, Path]:
    """Write ``summary.md`` and ``summary.json`` into ``study_dir`` (and the figures).

    Parameters
    ----------
    study_dir : path-like
        ``DIR/<study>``.
    study_name, results, metrics_by_run, paper_rows, notes
        As for :func:`summary`.
    figures : sequence of path-like, optional
        Figure files already written. None (default): draw them now with
        :func:`mfv_jsb.results.plots.study_figures` into ``study_dir/figures``, numbered as
        :func:`study_kind` says. Pass ``()`` for no figures.
    titles : bool
        Give the figures drawn here their titles (False: none, for publication copies).

    Returns
    -------
    (Path, Path)
        ``summary.md`` and ``summary.json``.
    """
    study_dir = Path(study_dir)
    if figures is None:
        from mfv_jsb.results.plots import study_figures
        figures = study_figures(results, study_dir / "figures", study_kind(results),
                                study_name=study_name, titles=titles)
    rel = [os.path.relpath(Path(f), study_dir) for f in figures]
    markdown, data = summary(study_name, results, metrics_by_run, paper_rows, notes, figures=rel)
    return (atomic_write_text(study_dir / "summary.md", markdown),
            atomic_write_text(study_dir / "summary.json", to_json(data)))
