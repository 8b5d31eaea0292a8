"""A campaign's summary: envelope compliance per arm, error percentiles, worst samples, figures.

``OUT/<campaign>/summary.md`` and ``summary.json`` (keys: ``campaign``, ``samples``,
``samples_done``, ``seed``, ``plant``, ``dispersions``, ``arms.<arm>.{rows, statuses,
compliance.<band>.<channel>.{k, n, rate, ci95}, percentiles.<metric>.<p>, worst.<metric>}``,
``failures``, ``breached``, ``figures``) and ``figures/``: ``max_errors_hist.png`` (histograms of the maximum
errors per arm) and ``vs_<parameter>.png`` (maximum errors against each dispersed parameter),
each with its PDF copy beside it, drawn by forked workers (one per core,
:func:`mfv_jsb.results.forked.run_forked`); summary.md embeds the PNGs.

Compliance of a row [choice]: the run flew its whole duration (status ``ok``, or ``breached``
on another channel) and its error stayed inside the band at every logged step: ``plotted`` = +-mu(t), the paper's envelope;
``guaranteed`` = (-delta_lo mu, delta_hi mu), the PPC guarantee. Channel ``both`` asks it of
e1 and e2 together. Rows with status ``error`` (the sample could not be set up, e.g. no trim
exists) are left out of the denominators and counted apart; rows with status ``breached`` (flown
to the end through a funnel breach, ``breach_rule: saturate``) count as not compliant on the
channel that breached (and on ``both``). The interval is Wilson's score
interval at 95 % (z = 1.96), which stays inside [0, 1] and is sound for rates near 0 or 1.
Percentiles are over the rows that flew their whole duration (``ok`` and ``breached``).
Statuses and fractions are of the TRUE errors (the loop's ``judge`` block and the logged
``truth`` errors), never of what a controller measures or reports.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping, Sequence
from functools import partial
from pathlib import Path
from statistics import NormalDist
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure

from mfv_jsb.campaign.runner import (ERROR, KEYS, RESULTS, CampaignOutcome, columns, read_results)
from mfv_jsb.campaign.spec import Campaign, Fixed
from mfv_jsb.loop.simulate import controller_of
from mfv_jsb.results.breaches import BREACHED, FLEW
from mfv_jsb.results.labels import run_name
from mfv_jsb.results.forked import run_forked
from mfv_jsb.results.plots import figure_files, markdown_figure, new_figure, write_figure
from mfv_jsb.results.outdir import claim, write_complete
from mfv_jsb.results.report import atomic_write_text, plain_data

CONFIDENCE = 0.95
PERCENTILES = (50, 90, 95, 99, 100)
ERRORS = (("max_abs_e1_deg", "max abs(e1) [deg]"), ("max_abs_e2", "max abs(e2) [m/s]"))
CHANNELS = {"both": ("e1", "e2"), "e1": ("e1",), "e2": ("e2",)}
N_WORST = 5
DPI = 110


def wilson(k: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Wilson score interval of a rate k / n (``(nan, nan)`` for n = 0), no continuity correction.

    [choice] The closed form (Wilson 1927), not ``scipy.stats.binomtest(...).proportion_ci``:
    the same interval to 1e-15 (tests/test_campaign.py checks it against scipy), without the
    2-3 s that importing ``scipy.stats`` added to every campaign and frontier summary.
    """
    if n == 0:
        return math.nan, math.nan
    z = NormalDist().inv_cdf(0.5 + confidence / 2.0)
    p, z2 = k / n, z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z / (1 + z2 / n) * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    # at k = 0 and k = n the bounds are exactly 0 and 1 (rounding could leave 1 - 1e-16)
    return (0.0 if k == 0 else centre - half), (1.0 if k == n else centre + half)


def typed(row: Mapping[str, str]) -> dict[str, Any]:
    """A results row with numbers as numbers (empty -> NaN)."""
    out: dict[str, Any] = {}
    for key, text in row.items():
        if key in ("arm", "controller", "plant", "status", "message"):
            out[key] = text
        elif key in ("sample", "seed"):
            out[key] = int(text)
        else:
            out[key] = float(text) if text else math.nan
    return out


def _compliant(row: Mapping[str, Any], band: str, channels: Sequence[str]) -> bool:
    # flown to the end (ok, or breached on some channel) and inside on these channels: a run
    # breached by e2 alone still kept e1 (it was counted as losing both)
    return row["status"] in FLEW and all(row[f"frac_{band}_{ch}"] == 1.0 for ch in channels)


def _arm(rows: list[dict[str, Any]], parameters: Sequence[str]) -> dict[str, Any]:
    statuses: dict[str, int] = {}
    for r in rows:
        statuses[r["status"]] = statuses.get(r["status"], 0) + 1
    judged = [r for r in rows if r["status"] != ERROR]
    compliance = {}
    for band in ("plotted", "guaranteed"):
        compliance[band] = {}
        for name, chans in CHANNELS.items():
            k, n = sum(_compliant(r, band, chans) for r in judged), len(judged)
            compliance[band][name] = {"k": k, "n": n, "rate": k / n if n else math.nan,
                                      "ci95": wilson(k, n)}
    flown = [r for r in rows if r["status"] in FLEW]
    percentiles = {m: {f"p{p}": float(np.percentile([r[m] for r in flown], p)) if flown else math.nan
                       for p in PERCENTILES} for m, _ in ERRORS}
    worst = {m: [{k: r[k] for k in ("sample", "seed", "status", m, *parameters)}
                 for r in sorted((r for r in judged if math.isfinite(r[m])), key=lambda r: -r[m])[:N_WORST]]
             for m, _ in ERRORS}
    return {"rows": len(rows), "statuses": statuses, "compliance": compliance,
            "percentiles": percentiles, "worst": worst}


def summarize(campaign: Campaign, rows: Sequence[Mapping[str, str]]) -> dict[str, Any]:
    """The summary.json content of a campaign's rows (see the module docstring)."""
    typed_rows = sorted((typed(r) for r in rows), key=lambda r: (r["sample"], r["arm"]))
    by_arm = {arm: [r for r in typed_rows if r["arm"] == arm] for arm in campaign.arms}
    failures = [{k: r[k] for k in KEYS} for r in typed_rows if r["status"] not in FLEW]
    breached = [{k: r[k] for k in KEYS} for r in typed_rows if r["status"] == BREACHED]
    return {
        "campaign": campaign.name, "description": campaign.description,
        "samples": campaign.samples, "samples_done": len({r["sample"] for r in typed_rows}),
        "seed": campaign.seed, "plant": sorted({r.plant for r in campaign.study.runs}),
        "interval": "Wilson score, 95 % (z = 1.96)",
        "dispersions": {name: d.describe() for name, d in campaign.dispersions},
        "arms": {arm: _arm(rs, campaign.parameters) for arm, rs in by_arm.items()},
        "failures": failures,
        "breached": breached,
        # arms whose controller does not read the guidance's theta_d: their e1 compliance is
        # judged against a pitch command they do not track
        "e1_not_tracked": [r.name for r in campaign.study.runs
                           if not controller_of(r).reads_guidance()],
    }


def _pct(x: float) -> str:
    return "—" if math.isnan(x) else f"{100 * x:.1f} %"


def _rate(c: Mapping[str, Any]) -> str:
    lo, hi = c["ci95"]
    return f"{c['k']}/{c['n']} = {_pct(c['rate'])} [{_pct(lo)}, {_pct(hi)}]"


def _g(x: Any) -> str:
    return f"{x:.4g}" if isinstance(x, float) else str(x)


def render(s: Mapping[str, Any], figures: Sequence[str]) -> str:
    """summary.md from :func:`summarize`'s dict and the figure file names."""
    lines = [f"# Campaign {s['campaign']}", "", s["description"] or "", "",
             f"{s['samples_done']} of {s['samples']} samples, master seed {s['seed']}, plant "
             f"{', '.join(s['plant'])}. Intervals: {s['interval']}.", "", "## Dispersions", "",
             "| parameter | distribution |", "|---|---|",
             *[f"| {k} | {v} |" for k, v in s["dispersions"].items()], "",
             "## Envelope compliance per arm", "",
             "Inside the band for the whole run (flown to the end, every logged step of that "
             "channel inside; a run breached on e2 still counts for e1); rows with status `error` "
             "are not counted.", "",
             *([f"e1 is measured against the built-in guidance's theta_d, which arm(s) "
                f"{', '.join(s['e1_not_tracked'])} do not read: their e1 compliance judges a pitch "
                "command they do not track.", ""] if s.get("e1_not_tracked") else []),
             "| arm | rows | statuses | inside ±mu (e1 and e2) | e1 ±mu | e2 ±mu | inside guaranteed band (e1 and e2) |",
             "|---|---|---|---|---|---|---|"]
    for arm, a in s["arms"].items():
        c = a["compliance"]
        status = ", ".join(f"{k} {v}" for k, v in sorted(a["statuses"].items()))
        lines.append(f"| {arm} | {a['rows']} | {status} | {_rate(c['plotted']['both'])} | "
                     f"{_rate(c['plotted']['e1'])} | {_rate(c['plotted']['e2'])} | "
                     f"{_rate(c['guaranteed']['both'])} |")
    lines += ["", "## Maximum errors (runs that flew their whole duration, breached or not)", "",
              "| arm | metric | " + " | ".join(f"p{p}" if p < 100 else "max" for p in PERCENTILES) + " |",
              "|---|---|" + "---|" * len(PERCENTILES)]
    for arm, a in s["arms"].items():
        for m, label in ERRORS:
            lines.append(f"| {arm} | {label} | " + " | ".join(_g(v) for v in a["percentiles"][m].values()) + " |")
    lines += ["", "## Worst samples", ""]
    for arm, a in s["arms"].items():
        for m, label in ERRORS:
            worst = a["worst"][m]
            if not worst:
                continue
            keys = list(worst[0])
            lines += [f"{arm}, by {label}:", "", "| " + " | ".join(keys) + " |", "|" + "---|" * len(keys),
                      *["| " + " | ".join(_g(w[k]) for k in keys) + " |" for w in worst], ""]
    for key, title in (("failures", "Runs that did not fly their whole duration"),
                       ("breached", "Runs flown through a funnel breach (status `breached`, not compliant)")):
        listed = s.get(key, [])
        if listed:
            lines += [f"## {title} ({len(listed)})", "", "| sample | arm | status | message |",
                      "|---|---|---|---|", *[f"| {f['sample']} | {f['arm']} | {f['status']} | "
                                            f"{f['message']} |" for f in listed[:20]], ""]
            if len(listed) > 20:
                lines += [f"... and {len(listed) - 20} more in summary.json.", ""]
    if figures:
        lines += ["## Figures", "", *[line for f in figures for line in markdown_figure(f"figures/{f}")]]
    return "\n".join(lines)


def _panels(n: int, title: str) -> tuple[Figure, Any]:
    fig = new_figure(10.0, 3.6)
    fig.suptitle(title, fontsize=11)
    return fig, fig.subplots(1, n, squeeze=False)[0]


def _histograms(campaign: Campaign, rows: Sequence[Mapping[str, Any]], colour, shown) -> Figure:
    """Histograms of the maximum errors per arm (the runs that flew)."""
    flown = {arm: [r for r in rows if r["arm"] == arm and r["status"] in FLEW] for arm in campaign.arms}
    fig, axes = _panels(len(ERRORS), f"{campaign.name}: maximum errors per arm (runs that flew)")
    for ax, (m, label) in zip(axes, ERRORS):
        values = np.array([r[m] for rs in flown.values() for r in rs])
        values = values[np.isfinite(values) & (values > 0.0)]
        bins = 10
        if values.size and values.max() > 10.0 * values.min():   # [choice] arms decades apart: log axis
            bins = np.geomspace(values.min(), values.max(), 41)
            ax.set_xscale("log")
        elif values.size:
            bins = np.histogram_bin_edges(values, bins=40)
        for arm, rs in flown.items():
            ax.hist([r[m] for r in rs], bins=bins, histtype="step", color=colour[arm], label=shown[arm])
        ax.set_xlabel(label)
        ax.set_ylabel("runs")
    axes[0].legend(fontsize=8)
    return fig


def _against(campaign: Campaign, rows: Sequence[Mapping[str, Any]], colour, shown, name: str) -> Figure:
    """The maximum errors against the dispersed parameter ``name`` (x: did not fly to the end)."""
    fig, axes = _panels(len(ERRORS), f"{campaign.name}: maximum errors against {name} "
                                     "(x: did not fly its whole duration)")
    for ax, (m, label) in zip(axes, ERRORS):
        for arm in campaign.arms:
            rs = [r for r in rows if r["arm"] == arm and r["status"] != ERROR]
            ok = [r for r in rs if r["status"] in FLEW]
            bad = [r for r in rs if r["status"] not in FLEW]
            ax.scatter([r[name] for r in ok], [r[m] for r in ok], s=6, color=colour[arm], label=shown[arm])
            if bad:   # an empty scatter draws nothing and costs its collection (most campaigns)
                ax.scatter([r[name] for r in bad], [r[m] for r in bad], s=14, marker="x", color=colour[arm])
        ax.set_xlabel(name)
        ax.set_ylabel(label)
    axes[0].legend(fontsize=8)
    return fig


def figures(campaign: Campaign, rows: Sequence[Mapping[str, Any]], out: Path,
            workers: int | None = None) -> list[Path]:
    """Histograms of the maximum errors per arm; maximum errors against each dispersed parameter.

    Parameters
    ----------
    campaign : Campaign
    rows : sequence of mapping
        The results rows, :func:`typed`.
    out : Path
        The figures' folder.
    workers : int, optional
        Processes drawing the figures, as for :func:`mfv_jsb.results.plots.study_figures`.

    Returns
    -------
    list of Path
        Every file written: each figure's PNG and its PDF (:func:`~mfv_jsb.results.plots.write_figure`),
        the histograms first, then one figure per dispersed parameter in the campaign's order.
    """
    palette = colormaps["tab10"].colors
    colour = {arm: palette[i % len(palette)] for i, arm in enumerate(campaign.arms)}
    shown = {r.name: run_name(r.name, r.controller) for r in campaign.study.runs}   # legend names
    drawn: list[tuple[str, Callable[[], Figure]]] = [
        ("max_errors_hist", partial(_histograms, campaign, rows, colour, shown))]
    drawn += [(f"vs_{name}", partial(_against, campaign, rows, colour, shown, name))
              for name, dist in campaign.dispersions if not isinstance(dist, Fixed)]
    files = [figure_files(out / f"{stem}.png") for stem, _ in drawn]
    run_forked([partial(_write, draw, f.png) for (_, draw), f in zip(drawn, files)], workers)
    return [p for f in files for p in f]


def _write(draw: Callable[[], Figure], png: Path) -> None:
    write_figure(draw(), png, dpi=DPI)


def write_summary(campaign: Campaign, campaign_dir: Path, rows: Sequence[Mapping[str, str]],
                  draw: bool = True) -> list[Path]:
    """Write summary.md, summary.json and figures/ of a campaign's rows; the paths written.

    The rows are taken in (sample, arm) order, not in the order the workers finished them: the
    summary and its figures (overlapping markers blend in drawing order) are then a function of
    the results alone, the same bytes however the samples were scheduled. ``draw=False``
    (``--no-figures``): no figures, and summary.md has no Figures section; the figures of an
    earlier summary are removed, as they show other rows.
    """
    d = Path(campaign_dir)
    arm_index = {arm: i for i, arm in enumerate(campaign.arms)}
    rows = sorted(rows, key=lambda r: (int(r["sample"]), arm_index.get(r["arm"], len(arm_index))))
    s = summarize(campaign, rows)
    if draw:
        figs = figures(campaign, [typed(r) for r in rows], d / "figures")
    else:
        figs = []
        for old in (d / "figures").glob("*"):     # none when the folder is not there
            old.unlink()
    s["figures"] = [p.name for p in figs if p.suffix == ".png"]
    return [atomic_write_text(d / "summary.json", json.dumps(plain_data(s), indent=2, allow_nan=False) + "\n"),
            atomic_write_text(d / "summary.md", render(s, s["figures"])), *figs]


__all__ = ["PERCENTILES", "CONFIDENCE", "figures", "render", "summarize", "typed", "wilson",
           "write_summary"]


def finish_campaign(campaign: Campaign, outcome: CampaignOutcome, figures: bool = True) -> list[dict[str, str]]:
    """Write the campaign's summary and figures (``figures=False``: none), then, if every sample
    has its rows, ``complete.json``.

    The completion record (written last, under the folder's lock) gives the samples, rows and
    statuses counted from ``results.csv``; a campaign flown in part (``--max-samples``, an
    interruption) has none until ``--resume`` completes it. Returns the rows.
    """
    d = outcome.campaign_dir
    with claim(d, "campaign", campaign.name):
        rows, _ = read_results(d / RESULTS, columns(campaign))
        write_summary(campaign, d, rows, draw=figures)
        if outcome.complete:
            statuses: dict[str, int] = {}
            for r in rows:
                statuses[r["status"]] = statuses.get(r["status"], 0) + 1
            write_complete(d, "campaign", campaign.name, {
                "samples": campaign.samples, "samples_done": outcome.done, "rows": len(rows),
                "arms": list(campaign.arms), "statuses": statuses, "seed": campaign.seed})
    return rows
