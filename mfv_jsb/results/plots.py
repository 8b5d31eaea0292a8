"""A study's figures, after the paper's Figures 3-15 (paper-model.md section 11).

Table-driven: :data:`FIGURES` holds one :class:`FigureSpec` per figure (its panels: which
columns, labels with units, reference, envelope, actuator limits, and a layout), and one
drawing function renders any of them for a list of :class:`~mfv_jsb.loop.simulate.RunResult`.
One colour per run (legend = the run's display name, :mod:`mfv_jsb.results.labels`); a
reference shared by every run is drawn once in black, otherwise dashed in each run's colour;
grey vertical lines mark fault onsets, labelled with the fault on the top panels.

Readable scales: error figures have the full range (``+-mu(0)``) on the left and, on the right,
the same errors zoomed to the errors and the envelope's final width (:func:`zoom_limit`);
input axes are scaled to the signals, the actuator limits drawn as lines or, when off-scale,
named at the axis edge; sliding surfaces get one column of axes per unit (SMC+PPC's surfaces
on the transformed errors are not in the units of SMC's).

Every figure is written by :func:`write_figure`: a PNG and its vector copy (PDF) beside it,
both atomically. Matplotlib is used through :class:`matplotlib.figure.Figure` objects and the
Agg canvas only (no ``pyplot``, no global state).
"""

from __future__ import annotations

import io
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, NamedTuple

import matplotlib
# [choice] the PDF backend is loaded with this module (0.15 s), not by the first PDF savefig:
# the forked workers drawing the figures (results/forked.py) inherit it instead of each loading it
import matplotlib.backends.backend_pdf  # noqa: F401
import numpy as np
from matplotlib import colormaps, rc_context
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from PIL import Image
from PIL.PngImagePlugin import PngInfo

from mfv_jsb.loop.simulate import RunResult
from mfv_jsb.results.atomic import atomic_write_bytes
from mfv_jsb.results.forked import run_forked
from mfv_jsb.results.labels import controller_label, fault_onsets, run_name

__all__ = ["DPI", "FIGURES", "NUMBERING", "VECTOR_FORMAT", "FigureFiles", "FigureSpec", "Panel",
           "decimate", "draw_envelope", "draw_faults", "draw_limits", "figure", "figure_files", "figure_name", "figure_number",
           "has_surfaces", "identical_runs", "markdown_figure", "new_figure", "pixel_columns", "run_colours", "run_label", "study_figure_list", "study_figures", "write_figure",
           "zoom_limit"]

DPI = 130
#: [choice] PDF, not SVG: a third of the size for these line plots (zlib-compressed streams),
#: taken as is by LaTeX (\includegraphics) for a paper, and shown by every browser.
VECTOR_FORMAT = "pdf"
_REF, _ENV, _LIMIT, _FAULT = "0.1", "0.25", "0.35", "0.6"   # greys of the non-run lines
#: [choice] The full-range error axes show at most this many times the largest mu(t): a
#: diverging run must not squash the envelope the paper judges against.
ERROR_AXIS_CAP = 4.0
#: [choice] The zoomed error axes bracket the runs whose error stays within this many times
#: the plotted envelope mu(t) (the others are named as leaving the axis).
ZOOM_CAP = 2.0
_MARGIN = 1.15                               # axis half-height over the largest value shown
_ERRORS = (("e1_deg", "e1", "deg"), ("e2", "e2", "m/s"))   # per envelope channel


@dataclass(frozen=True, slots=True)
class Panel:
    """One axes of a figure.

    Parameters
    ----------
    ylabel : str
        Axis label with its unit.
    lines : tuple of (column, linestyle, legend text)
        Per-run lines; with more than one, the legend explains the styles.
    reference : str, optional
        Column of the reference, drawn dashed.
    envelope : {0, 1}, optional
        Draw the prescribed envelope of channel 0 (attitude, deg) or 1 (velocity, m/s):
        ``+-mu`` dashed and the guaranteed band ``(-delta_lo mu, delta_hi mu)`` dotted.
    limits : {"elevator", "throttle"}, optional
        Draw that actuator's physical limits; the axis is scaled to the signals.
    """

    ylabel: str
    lines: tuple[tuple[str, str, str], ...]
    reference: str | None = None
    envelope: int | None = None
    limits: Literal["elevator", "throttle"] | None = None


@dataclass(frozen=True, slots=True)
class FigureSpec:
    """A figure: its key (the file name's stem), title, panels (top to bottom) and layout.

    ``layout``: ``"column"`` one column of panels; ``"zoom"`` the panels on the left and the
    same panels zoomed to the errors on the right (:func:`zoom_limit`); ``"surfaces"`` one
    column per sliding-surface unit (:func:`mfv_jsb.results.labels.controller_label`), the
    panels' columns being ``s1`` and ``s2``.
    """

    key: str
    title: str
    panels: tuple[Panel, ...]
    layout: Literal["column", "zoom", "surfaces"] = "column"


def single_line(column: str) -> tuple[tuple[str, str, str], ...]:
    """A panel's curve spec for one solid, unlabelled column."""
    return ((column, "-", ""),)


#: The figures, in the paper's order.
FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec("xi", "Span deformation", (Panel("xi [-]", single_line("xi")),)),
    FigureSpec("errors", "Tracking errors and prescribed envelopes", (
        Panel("e1 = theta - theta_d [deg]", single_line("e1_deg"), envelope=0),
        Panel("e2 = V - V_d [m/s]", single_line("e2"), envelope=1)), layout="zoom"),
    FigureSpec("V_h", "Speed and altitude", (
        Panel("V [m/s]", single_line("V"), reference="V_d"),
        Panel("h [m]", single_line("h"), reference="h_d"))),
    FigureSpec("theta", "Pitch angle and its command", (
        Panel("theta [deg]", single_line("theta_deg"), reference="theta_d_deg"),)),
    FigureSpec("alpha_q", "Angle of attack and pitch rate", (
        Panel("alpha [deg]", single_line("alpha_deg")),
        Panel("q [deg/s]", single_line("q_dps")))),
    FigureSpec("sliding", "Sliding surfaces (each controller's own, in its own units)", (
        Panel("s1", single_line("s1")),
        Panel("s2", single_line("s2"))), layout="surfaces"),
    FigureSpec("inputs", "Control inputs: applied (solid) and commanded (dashed)", (
        Panel("delta_e [deg]", (("de_deg", "-", "applied"), ("de_cmd_deg", "--", "commanded")),
              limits="elevator"),
        Panel("throttle [-]", (("throttle", "-", "applied"), ("throttle_cmd", "--", "commanded")),
              limits="throttle"))),
)
#: Drawn, for the runs that log the lateral columns (a lateral chain on JSBSim), when a study has any.
LATERAL_FIGURE = FigureSpec("lateral", "Lateral-directional motion, surfaces and the halves' span", (
    Panel("phi [deg]", single_line("phi_deg")),
    Panel("beta [deg]", single_line("beta_deg")),
    Panel("p, r [deg/s]", (("p_dps", "-", "roll rate p"), ("r_dps", "--", "yaw rate r"))),
    Panel("delta_a, delta_r [deg]", (("da_deg", "-", "aileron"), ("dr_deg", "--", "rudder"))),
    Panel("xi per half [-]", (("xi_left", "-", "left"), ("xi_right", "--", "right")))))
_BY_KEY = {f.key: f for f in (*FIGURES, LATERAL_FIGURE)}

#: The paper's figure numbers per study kind (Scenario 2 has no xi figure).
NUMBERING: dict[str, dict[str, int]] = {
    "scenario1": {"xi": 3, "errors": 4, "V_h": 5, "theta": 6, "alpha_q": 7, "sliding": 8,
                  "inputs": 9},
    "scenario2": {"errors": 10, "V_h": 11, "theta": 12, "alpha_q": 13, "sliding": 14,
                  "inputs": 15},
}


def figure_number(key: str, numbering: Literal["scenario1", "scenario2"] | None) -> int | None:
    """The paper's number of figure ``key`` (:data:`NUMBERING`); None without numbering, or for a
    figure the paper has not for that scenario."""
    return NUMBERING.get(numbering or "", {}).get(key)


def figure_name(key: str, numbering: Literal["scenario1", "scenario2"] | None) -> str:
    """File name of figure ``key``: ``fig04_errors.png`` with the paper's number, else
    ``errors.png`` (no numbering, or a figure the paper has not for that scenario)."""
    number = figure_number(key, numbering)
    return f"fig{number:02d}_{key}.png" if number is not None else f"{key}.png"


# ---------------------------------------------------------------------------
# Drawing

def run_colours(n: int) -> list:
    """One colour per run (tab10, cycling)."""
    palette = colormaps["tab10"].colors
    return [palette[i % len(palette)] for i in range(n)]


def run_label(result: RunResult) -> str:
    """A run's legend text: its display name (:func:`mfv_jsb.results.labels.run_name`)."""
    return run_name(result.spec.name, result.spec.controller)


def _series(result: RunResult, column: str) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(result.series["t"], float), np.asarray(result.series[column], float)


def pixel_columns(width_in: float) -> int:
    """The pixel columns of a figure ``width_in`` inches wide in its PNG (:data:`DPI`): the spans
    :func:`decimate` cuts its series into are then no wider than a pixel of any of its axes."""
    return int(width_in * DPI)


def decimate(t: np.ndarray, y: np.ndarray, bins: int) -> tuple[np.ndarray, np.ndarray]:
    """A long series cut to its min/max envelope over ``bins`` equal spans of ``t``.

    Every span keeps its smallest and largest value (first occurrence each, in time order)
    and the series keeps its first and last point, so no peak, dip or funnel breach is lost:
    each is drawn at its own value, in its own span. A series of at most ``2 * bins`` points,
    or with a non-finite value (a gap matplotlib must break the line at), or whose ``t`` is not
    increasing, is returned as it is.

    Parameters
    ----------
    t, y : ndarray
        Times (increasing) and values, of one length.
    bins : int
        Spans over ``[t[0], t[-1]]``.

    Returns
    -------
    (ndarray, ndarray)
        The kept times and values (views of the inputs when nothing is cut).
    """
    n = len(y)
    if n <= 2 * bins or not (np.isfinite(y).all() and np.isfinite(t).all()) or not t[-1] > t[0] \
            or np.any(np.diff(t) < 0.0):
        return t, y
    span = np.minimum(np.floor((t - t[0]) / (t[-1] - t[0]) * bins).astype(np.intp), bins - 1)
    starts = np.flatnonzero(np.r_[True, span[1:] != span[:-1]])
    ids = np.repeat(np.arange(starts.size), np.diff(np.r_[starts, n]))
    keep = np.zeros(n, bool)
    keep[[0, -1]] = True
    for extreme in (np.minimum, np.maximum):
        hit = np.flatnonzero(y == extreme.reduceat(y, starts)[ids])
        keep[hit[np.r_[True, ids[hit][1:] != ids[hit][:-1]]]] = True   # first hit per span
    return t[keep], y[keep]


def _finite(results: Sequence[RunResult], columns: Sequence[str]) -> np.ndarray:
    """Every finite value of ``columns`` over ``results``, as one array."""
    data = [np.asarray(r.series[c], float) for r in results for c in columns]
    return np.concatenate([d[np.isfinite(d)] for d in data] + [np.empty(0)])


def _shared(results: Sequence[RunResult], column: str) -> RunResult | None:
    """The run with the longest record of ``column`` if every run's is a prefix of it, else None."""
    longest = max(results, key=lambda r: len(r.series["t"]))
    ref = np.asarray(longest.series[column], float)
    for r in results:
        x = np.asarray(r.series[column], float)
        if not np.array_equal(x, ref[:x.size], equal_nan=True):
            return None
    return longest


def _draw_reference(ax: Axes, results, colours, column: str, bins: int) -> list:
    shared = _shared(results, column)
    if shared is not None:
        ax.plot(*decimate(*_series(shared, column), bins), ls="--", lw=1.2, color=_REF, zorder=3)
    else:
        for r, c in zip(results, colours):
            ax.plot(*decimate(*_series(r, column), bins), ls="--", lw=1.0, color=c, zorder=3)
    return [Line2D([], [], ls="--", color=_REF, label=f"{column.removesuffix('_deg')} (reference, dashed)")]


def zoom_limit(results: Sequence[RunResult], channel: int) -> tuple[float, list[tuple[int, float]]]:
    """Half-height of the zoomed error axis of ``channel`` (0: e1 [deg], 1: e2 [m/s]).

    The axis brackets the envelope at the end of the runs, ``mu(t_end)`` (``mu_inf`` once it
    has converged), and the largest error of every run that stays within :data:`ZOOM_CAP`
    times its plotted envelope (``|e(t)| <= ZOOM_CAP mu(t)`` at every logged time; if no run
    does, the run with the smallest largest error), with a 15 % margin: the error traces and
    the settled envelope fill the axis instead of being flattened by ``mu(0)``.

    Returns
    -------
    limit : float
        The axis is ``(-limit, limit)``.
    outside : list of (int, float)
        The runs (index in ``results``) whose largest error lies beyond it, with that error.
    """
    column = _ERRORS[channel][0]
    mu_end, peaks, kept = 0.0, [], []
    for i, r in enumerate(results):
        env = r.spec.envelopes[channel]
        t, e = _series(r, column)
        ok = np.isfinite(e)
        if not ok.any():
            continue
        mu = (env.mu0 - env.mu_inf) * np.exp(-env.kappa * t[ok]) + env.mu_inf   # Eq. 19
        mu_end = max(mu_end, float(mu[-1]))
        peak = float(np.abs(e[ok]).max())
        peaks.append((i, peak))
        if np.all(np.abs(e[ok]) <= ZOOM_CAP * mu):
            kept.append(peak)
    largest = max(kept) if kept else min((p for _, p in peaks), default=0.0)
    limit = _MARGIN * max(mu_end, largest) if peaks else 1.0
    return limit, [(i, p) for i, p in peaks if p > limit]


def draw_envelope(ax: Axes, results, colours, channel: int, *, zoom: bool = False,
                  names: Sequence[str] | None = None) -> list:
    """+-mu dashed and the guaranteed band dotted, once per distinct envelope; returns the
    legend handles.

    ``zoom=False``: y spans the data and +-mu(0), at most :data:`ERROR_AXIS_CAP` mu. ``zoom``:
    y as :func:`zoom_limit` says. Either way a note above the axes says what lies beyond it,
    naming runs by ``names`` (default: :func:`run_label`).
    """
    names = names or [run_label(r) for r in results]
    groups: dict = {}
    for r, c in zip(results, colours):
        groups.setdefault(r.spec.envelopes[channel], c)
    t_end = max((float(np.nanmax(r.series["t"])) for r in results if len(r.series["t"])), default=1.0)
    t = np.linspace(0.0, t_end, 600)
    mu_max, band_far, band_near = 0.0, 0.0, 0.0
    for env, c in groups.items():
        colour = _ENV if len(groups) == 1 else c
        mu = np.array([env.mu(x) for x in t])
        ax.plot(t, mu, t, -mu, ls="--", lw=1.0, color=colour, zorder=2)
        ax.plot(t, env.delta_hi * mu, t, -env.delta_lo * mu, ls=":", lw=1.2, color=colour, zorder=2)
        mu_max = max(mu_max, float(mu.max()))
        delta = max(env.delta_lo, env.delta_hi)
        band_far = max(band_far, delta * float(mu.max()))      # the band at its widest, t = 0
        band_near = max(band_near, delta * float(mu.min()))    # and at its narrowest, the end
    column, name, unit = _ERRORS[channel]
    values = _finite(results, [column])
    e_max = float(np.abs(values).max()) if values.size else 0.0
    notes = []
    if zoom:
        lim, outside = zoom_limit(results, channel)
        if outside:
            peaks = ", ".join(f"{names[i]} {p:.3g}" for i, p in outside)
            notes.append(f"off-scale: max |{name}| {peaks} {unit}")
        if mu_max > lim:
            notes.append(f"mu(0) = {mu_max:.3g} {unit}")
        title = "zoomed to the errors"
    else:
        lim = _MARGIN * max(mu_max, min(e_max, ERROR_AXIS_CAP * mu_max))
        if e_max > lim:
            notes.append("errors beyond the axis are cut")
        if band_far > lim:
            notes.append(f"guaranteed band up to {band_far / mu_max:.3g}x mu beyond the axis")
        title = "full range"
    ax.set_ylim(-lim, lim)
    deltas = ", ".join(f"-{e.delta_lo:g} mu, {e.delta_hi:g} mu" for e in groups)
    band = f"guaranteed band ({deltas})" + (": beyond the axis" if band_near > lim else "")
    ax.set_title(title + (": " + "; ".join(notes) if notes else ""), fontsize=8, loc="left")
    return [Line2D([], [], ls="--", color=_ENV, label="±mu(t) (paper's envelope)"),
            Line2D([], [], ls=":", color=_ENV, label=band)]


_UNITS = {"elevator": "deg", "throttle": ""}


def _limits(result: RunResult, actuator: str) -> tuple[float, float]:
    lim = result.spec.limits
    if actuator == "elevator":
        return float(np.degrees(lim.de_min_rad)), float(np.degrees(lim.de_max_rad))
    return lim.throttle_min, lim.throttle_max


def draw_limits(ax: Axes, results, actuator: str, columns: Sequence[str]) -> list:
    """The actuator limits, with y scaled to the signals in ``columns``; returns the legend handle.

    y spans the signals (a signal beyond the limits by more than a quarter of their span is
    cut there), plus an 8 % margin. Each limit on the axis is a dash-dotted line; the legend
    entry gives the limits' values and says which are off-scale.
    """
    bounds = sorted({b for r in results for b in _limits(r, actuator)})
    lo, hi = bounds[0], bounds[-1]
    pad = 0.25 * (hi - lo)
    data = _finite(results, columns)
    if not data.size:
        data = np.array([lo, hi])
    v_lo, v_hi = max(float(data.min()), lo - pad), min(float(data.max()), hi + pad)
    margin = max(0.08 * (v_hi - v_lo), 0.01 * (hi - lo))
    y0, y1 = v_lo - margin, v_hi + margin
    ax.set_ylim(y0, y1)
    shown = [b for b in bounds if y0 <= b <= y1]
    for b in shown:
        ax.axhline(b, ls="-.", lw=1.0, color=_LIMIT, zorder=1)
    off = [f"{b:g}" for b in bounds if b not in shown]
    label = f"{actuator} limits [{', '.join(f'{b:g}' for b in bounds)}] {_UNITS[actuator]}".rstrip()
    if off:
        label += ": off-scale" if not shown else f": {', '.join(off)} off-scale"
    return [Line2D([], [], ls="-.", color=_LIMIT, label=label)]


def draw_faults(ax: Axes, results, *, labelled: bool = False) -> None:
    """Grey vertical lines at the fault onsets of ``results``; with ``labelled``, each named
    with its fault at the top of the axes (:func:`mfv_jsb.results.labels.fault_onsets`)."""
    for t, label in fault_onsets(results):
        ax.axvline(t, lw=0.9, color=_FAULT, alpha=0.8, zorder=0, label=label)
        if labelled:
            ax.annotate(label, xy=(t, 1.0), xycoords=("data", "axes fraction"), xytext=(-2, -4),
                        textcoords="offset points", rotation=90, ha="right", va="top", fontsize=7,
                        color="0.25", gid="fault", zorder=5,
                        bbox={"boxstyle": "square,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.75})


def identical_runs(results: Sequence[RunResult], column: str) -> list[list[int]]:
    """The runs grouped by their record of ``column``: runs whose times and values are equal
    (bit for bit, NaN equal to NaN) share a group, in the order of first appearance."""
    groups: list[list[int]] = []
    for i, r in enumerate(results):
        t, y = _series(r, column)
        for g in groups:
            t0, y0 = _series(results[g[0]], column)
            if np.array_equal(t, t0) and np.array_equal(y, y0, equal_nan=True):
                g.append(i)
                break
        else:
            groups.append([i])
    return groups


def _draw_panel(ax: Axes, panel: Panel, results: Sequence[RunResult], colours, *, bins: int,
                legend: bool, top: bool, zoom: bool = False, ylabel: str | None = None) -> None:
    handles = [Line2D([], [], color=c, lw=1.6, label=run_label(r))
               for r, c in zip(results, colours)] if legend else []
    notes = []
    for column, ls, text in panel.lines:
        # [choice] runs with the same record are one line (the first run's colour) and a note
        # naming them: overlapping identical lines would show one colour under several names
        for group in identical_runs(results, column):
            ax.plot(*decimate(*_series(results[group[0]], column), bins), ls=ls,
                    lw=1.3 if ls == "-" else 1.0, color=colours[group[0]], zorder=4)
            if len(group) > 1:
                what = f"{text} " if text else ""
                notes.append(f"{what}one line for {', '.join(run_label(results[i]) for i in group)} (identical)")
    if notes:
        ax.annotate("; ".join(notes), xy=(0.01, 0.02), xycoords="axes fraction", ha="left", va="bottom",
                    fontsize=7, color="0.25", gid="identical", zorder=6,
                    bbox={"boxstyle": "square,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.8})
    if len(panel.lines) > 1:
        handles += [Line2D([], [], ls=ls, color=_REF, label=text) for _, ls, text in panel.lines]
    if panel.reference:
        handles += _draw_reference(ax, results, colours, panel.reference, bins)
    if panel.envelope is not None:
        handles += draw_envelope(ax, results, colours, panel.envelope, zoom=zoom)
    if panel.limits:
        handles += draw_limits(ax, results, panel.limits, [c for c, _, _ in panel.lines])
    draw_faults(ax, results, labelled=top)
    ax.set_ylabel(ylabel or panel.ylabel)
    ax.grid(True, lw=0.4, alpha=0.5)
    if handles and not zoom:
        ax.legend(handles=handles, fontsize=7.5, loc="best", framealpha=0.85)


def has_surfaces(result: RunResult) -> bool:
    """Whether a run logged a sliding surface (a finite ``s1`` or ``s2``; NaN when its controller has none)."""
    return any(np.isfinite(np.asarray(result.series[c], float)).any() for c in ("s1", "s2"))


def _surface_groups(results: Sequence[RunResult]) -> list[tuple]:
    """Runs with sliding surfaces grouped by their surfaces' definitions and units:
    [(ControllerLabel, [run index, ...]), ...] in the order of first appearance; an unknown
    controller is its own group. A run without surfaces (:func:`has_surfaces`) is in none."""
    groups: dict = {}
    for i, r in enumerate(results):
        if not has_surfaces(r):
            continue
        label = controller_label(r.spec.controller)
        key = (label.surfaces, label.s1, label.s2) if label.surfaces else (r.spec.controller,)
        groups.setdefault(key, (label, []))[1].append(i)
    return list(groups.values())


def figure(key: str, results: Sequence[RunResult], *, number: int | None = None,
           study_name: str | None = None, title: bool = True) -> Figure:
    """Draw figure ``key`` (one of :data:`FIGURES`) for a study's runs.

    Parameters
    ----------
    key : str
        ``"xi"``, ``"errors"``, ``"V_h"``, ``"theta"``, ``"alpha_q"``, ``"sliding"`` or
        ``"inputs"``.
    results : sequence of RunResult
        One colour per run, legend = the run's display name.
    number : int, optional
        The paper's figure number, shown in the title.
    study_name : str, optional
        Shown in the title.
    title : bool
        Give the figure its title (False: none, for a paper's own caption).

    Returns
    -------
    matplotlib.figure.Figure
        With an Agg canvas attached (``fig.savefig`` works; nothing is registered with pyplot).
        Each axes' label (``ax.get_label()``) says what it shows: the panel's first column,
        then ``:full`` / ``:zoom`` (errors) or ``:<controller>`` (sliding surfaces, the
        column's first controller).
    """
    if not results:
        raise ValueError("no runs to plot")
    spec = _BY_KEY[key]
    n = len(spec.panels)
    colours = run_colours(len(results))
    if spec.layout == "surfaces":
        columns = _surface_groups(results)
        if not columns:
            raise ValueError("no run has sliding surfaces to plot")
    elif spec.layout == "zoom":
        columns = [("full", list(range(len(results)))), ("zoom", list(range(len(results))))]
    else:
        columns = [(None, list(range(len(results))))]
    width = 10.0 if len(columns) == 1 else 14.0
    fig = new_figure(width, 2.0 + 3.2 * n)
    # [choice] long series drawn as their min/max envelope (:func:`decimate`) in spans no wider
    # than a pixel column of the PNG (the figure's width in pixels > any axes' width): every
    # extreme is drawn, within a pixel of its time; the data files keep every sample
    bins = pixel_columns(width)
    axes = fig.subplots(n, len(columns), sharex=True, squeeze=False)
    for j, (what, idx) in enumerate(columns):
        runs, cols = [results[i] for i in idx], [colours[i] for i in idx]
        for i, (ax, panel) in enumerate(zip(axes[:, j], spec.panels)):
            column = panel.lines[0][0]
            ylabel = None
            if spec.layout == "surfaces":
                ylabel = getattr(what, column)
                ax.set_label(f"{column}:{runs[0].spec.controller}")
                if i == 0:
                    names = dict.fromkeys(controller_label(r.spec.controller).name for r in runs)
                    bare = dict.fromkeys(run_label(r) for r in results if not has_surfaces(r))
                    none = f" (no surfaces: {', '.join(bare)})" if bare and j == len(columns) - 1 else ""
                    ax.set_title(f"{', '.join(names)}: "
                                 f"{what.surfaces or 'surfaces in the controller’s units'}{none}",
                                 fontsize=9, loc="left")
            elif spec.layout == "zoom":
                ax.set_label(f"{column}:{what}")
            else:
                ax.set_label(column)
            _draw_panel(ax, panel, runs, cols, bins=bins, legend=i == 0, top=i == 0,
                        zoom=what == "zoom", ylabel=ylabel)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
        ax.set_xlim(left=0.0)
    if title:
        head = f"Fig. {number}: " if number is not None else ""
        tail = f" ({study_name})" if study_name else ""
        fig.suptitle(f"{head}{spec.title}{tail}", fontsize=11)
    return fig


# ---------------------------------------------------------------------------
# Writing

class FigureFiles(NamedTuple):
    """The two files of one figure: the PNG and its vector copy beside it."""

    png: Path
    vector: Path


def new_figure(width: float, height: float) -> Figure:
    """A constrained-layout figure with an Agg canvas (no pyplot state)."""
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def figure_files(path: Path | str) -> FigureFiles:
    """The files :func:`write_figure` writes for the PNG ``path``: it and its vector copy beside it."""
    path = Path(path)
    return FigureFiles(path, path.with_suffix(f".{VECTOR_FORMAT}"))


def _png(fig: Figure, dpi: int) -> bytes:
    """The PNG of ``fig`` drawn at its own dpi (``dpi`` recorded in the file), as ``savefig`` would.

    [choice] An opaque figure (every alpha 255, as a white face gives) is written as RGB, not
    RGBA: the same pixels, a tenth smaller, and half the encoder's time.
    """
    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba())
    pixels = np.ascontiguousarray(rgba[..., :3]) if (rgba[..., 3] == 255).all() else rgba
    info = PngInfo()
    info.add_text("Software", f"Matplotlib version{matplotlib.__version__}, https://matplotlib.org/")
    buf = io.BytesIO()
    Image.fromarray(pixels).save(buf, format="png", dpi=(dpi, dpi), pnginfo=info)
    return buf.getvalue()


def write_figure(fig: Figure, path: Path | str, dpi: int = DPI) -> FigureFiles:
    """Write ``fig`` as PNG to ``path`` and as :data:`VECTOR_FORMAT` beside it, both atomically.

    Parameters
    ----------
    fig : Figure
    path : path-like
        The PNG (``.png``); the vector copy has the same stem (``fig10_errors.pdf``).
    dpi : int
        Of the PNG.

    Returns
    -------
    FigureFiles
        (png, vector) paths.
    """
    files = figure_files(path)
    engine, dpi0 = fig.get_layout_engine(), fig.dpi
    try:
        fig.dpi = dpi                  # the layout in the PNG's pixels, as its own draw would
        if engine is not None:
            # [choice] the layout is computed once and frozen for both files: savefig with an
            # engine draws twice (a dry draw for the layout, then the real one), four draws for
            # the pair; frozen, each file is one draw. Same positions in the PNG and the PDF.
            engine.execute(fig)
        with rc_context({"figure.autolayout": False, "figure.constrained_layout.use": False}):
            fig.set_layout_engine(None)        # no engine at all: "none" would still dry-draw
        atomic_write_bytes(files.png, _png(fig, dpi))
        buf = io.BytesIO()
        # no creation date: the same figure gives the same bytes
        fig.savefig(buf, format=VECTOR_FORMAT, metadata={"CreationDate": None})
        atomic_write_bytes(files.vector, buf.getvalue())
    finally:
        fig.dpi = dpi0
        fig.set_layout_engine(engine)
    return files


def markdown_figure(png: str) -> list[str]:
    """Markdown lines embedding a figure written by :func:`write_figure`.

    Parameters
    ----------
    png : str
        The PNG's path relative to the Markdown file (forward slashes).

    Returns
    -------
    list of str
        The image (``![stem](png)``) and a line linking its vector copy, then a blank line.
    """
    stem = png.rsplit("/", 1)[-1].rsplit(".", 1)[0]
    vector = png.rsplit(".", 1)[0] + f".{VECTOR_FORMAT}"
    return [f"![{stem}]({png})", "", f"Vector copy: [{stem}.{VECTOR_FORMAT}]({vector})", ""]


def study_figures(
    results: Sequence[RunResult],
    out_dir: Path | str,
    numbering: Literal["scenario1", "scenario2"] | None,
    *,
    study_name: str | None = None,
    workers: int | None = None,
    titles: bool = True,
) -> list[Path]:
    """Write every figure of :data:`FIGURES` for a study into ``out_dir``, PNG and PDF, and
    :data:`LATERAL_FIGURE` (``lateral.png``) of its lateral runs when it has any.

    Parameters
    ----------
    results : sequence of RunResult
        The study's runs.
    out_dir : path-like
        Folder of the figures (created if needed), typically ``DIR/<study>/figures``.
    numbering : {"scenario1", "scenario2"} or None
        The paper's numbering for the file names and titles: Scenario 1 is Figs. 3-9
        (``fig03_xi.png`` ... ``fig09_inputs.png``), Scenario 2 Figs. 10-15 (its xi figure,
        which the paper has not, is ``xi.png``); None: ``errors.png`` etc.
    study_name : str, optional
        Shown in the titles.
    workers : int, optional
        Processes drawing the figures (:func:`mfv_jsb.results.forked.run_forked`; default one
        per core); the files are the same for any number.
    titles : bool
        Give each figure its title (False: ``--figure-titles none``, for publication copies).

    Returns
    -------
    list of Path
        The PNGs written, in the paper's order (the sliding surfaces only when a run has any); each has its vector copy beside it (same
        stem, :data:`VECTOR_FORMAT`). Every file is written atomically.
    """
    out_dir = Path(out_dir)
    drawn = study_figure_list(results)
    paths = [out_dir / figure_name(key, numbering) for key, _ in drawn]

    def job(key: str, runs: Sequence[RunResult], path: Path) -> Callable[[], FigureFiles]:
        number = figure_number(key, numbering)
        return lambda: write_figure(figure(key, runs, number=number, study_name=study_name, title=titles), path)

    jobs = [job(key, runs, path) for (key, runs), path in zip(drawn, paths)]
    # [choice] the figures with the most axes first (the forked workers take the next job as
    # they come free: the longest first, so no long one is left for the end)
    axes = [len(_BY_KEY[key].panels) * (2 if _BY_KEY[key].layout != "column" else 1) for key, _ in drawn]
    run_forked([jobs[i] for i in sorted(range(len(jobs)), key=lambda i: -axes[i])], workers)
    return paths


def study_figure_list(results: Sequence[RunResult]) -> list[tuple[str, Sequence[RunResult]]]:
    """The figures :func:`study_figures` draws for a study's runs, in the paper's order.

    Parameters
    ----------
    results : sequence of RunResult
        The study's runs.

    Returns
    -------
    list of (str, sequence of RunResult)
        Each figure's key (:data:`FIGURES`, ``"sliding"`` only when a run has sliding surfaces;
        :data:`LATERAL_FIGURE` last when a run logs the lateral columns) and the runs it shows.
    """
    lateral = [r for r in results if LATERAL_FIGURE.panels[0].lines[0][0] in r.series]
    surfaces = any(has_surfaces(r) for r in results)
    return [(spec.key, results) for spec in FIGURES if spec.layout != "surfaces" or surfaces] \
        + ([(LATERAL_FIGURE.key, lateral)] if lateral else [])
