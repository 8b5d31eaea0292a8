"""A study's figures, after the paper's Figures 3-15 (paper-model.md section 11).

Table-driven: :data:`FIGURES` holds one :class:`FigureSpec` per figure (its panels: which
columns, labels with units, reference, envelope, actuator limits), and one drawing function
renders any of them for a list of :class:`~mfv_jsb.loop.simulate.RunResult`. One colour per run
(legend = run name); a reference shared by every run is drawn once in black, otherwise
dashed in each run's colour; grey vertical lines mark fault onsets.

Matplotlib is used through :class:`matplotlib.figure.Figure` objects and the Agg canvas
only (no ``pyplot``, no global state). PNGs are written atomically (:mod:`mfv_jsb.results.report`).
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from mfv_jsb.results.report import atomic_write_bytes
from mfv_jsb.loop.simulate import RunResult

__all__ = ["DPI", "FIGURES", "NUMBERING", "FigureSpec", "Panel", "figure", "figure_name",
           "study_figures"]

DPI = 130
_REF, _ENV, _LIMIT, _FAULT = "0.1", "0.25", "0.35", "0.6"   # greys of the non-run lines
#: [choice] The error axes show at most this many times the largest mu(t): a diverging run
#: must not squash the envelope the paper judges against.
ERROR_AXIS_CAP = 4.0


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
        Draw that actuator's physical limits.
    """

    ylabel: str
    lines: tuple[tuple[str, str, str], ...]
    reference: str | None = None
    envelope: int | None = None
    limits: Literal["elevator", "throttle"] | None = None


@dataclass(frozen=True, slots=True)
class FigureSpec:
    """A figure: its key (the file name's stem), title and panels, top to bottom."""

    key: str
    title: str
    panels: tuple[Panel, ...]


def single_line(column: str) -> tuple[tuple[str, str, str], ...]:
    """A panel's curve spec for one solid, unlabelled column."""
    return ((column, "-", ""),)


#: The figures, in the paper's order.
FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec("xi", "Span deformation", (Panel("xi [-]", single_line("xi")),)),
    FigureSpec("errors", "Tracking errors and prescribed envelopes", (
        Panel("e1 = theta - theta_d [deg]", single_line("e1_deg"), envelope=0),
        Panel("e2 = V - V_d [m/s]", single_line("e2"), envelope=1))),
    FigureSpec("V_h", "Speed and altitude", (
        Panel("V [m/s]", single_line("V"), reference="V_d"),
        Panel("h [m]", single_line("h"), reference="h_d"))),
    FigureSpec("theta", "Pitch angle and its command", (
        Panel("theta [deg]", single_line("theta_deg"), reference="theta_d_deg"),)),
    FigureSpec("alpha_q", "Angle of attack and pitch rate", (
        Panel("alpha [deg]", single_line("alpha_deg")),
        Panel("q [deg/s]", single_line("q_dps")))),
    FigureSpec("sliding", "Sliding surfaces (each controller's own: SMC+PPC on eps [1/s], "
               "SMC on e [rad/s])", (
        Panel("s1 [controller units]", single_line("s1")),
        Panel("s2 [controller units]", single_line("s2")))),
    FigureSpec("inputs", "Control inputs: applied (solid) and commanded (dashed)", (
        Panel("delta_e [deg]", (("de_deg", "-", "applied"), ("de_cmd_deg", "--", "commanded")),
              limits="elevator"),
        Panel("throttle [-]", (("throttle", "-", "applied"), ("throttle_cmd", "--", "commanded")),
              limits="throttle"))),
)
_BY_KEY = {f.key: f for f in FIGURES}

#: The paper's figure numbers per study kind (Scenario 2 has no xi figure).
NUMBERING: dict[str, dict[str, int]] = {
    "scenario1": {"xi": 3, "errors": 4, "V_h": 5, "theta": 6, "alpha_q": 7, "sliding": 8,
                  "inputs": 9},
    "scenario2": {"errors": 10, "V_h": 11, "theta": 12, "alpha_q": 13, "sliding": 14,
                  "inputs": 15},
}


def figure_name(key: str, numbering: Literal["scenario1", "scenario2"] | None) -> str:
    """File name of figure ``key``: ``fig04_errors.png`` with the paper's number, else
    ``errors.png`` (no numbering, or a figure the paper has not for that scenario)."""
    number = NUMBERING.get(numbering or "", {}).get(key)
    return f"fig{number:02d}_{key}.png" if number is not None else f"{key}.png"


# ---------------------------------------------------------------------------
# Drawing

def run_colours(n: int) -> list:
    """One colour per run (tab10, cycling)."""
    palette = colormaps["tab10"].colors
    return [palette[i % len(palette)] for i in range(n)]


def _series(result: RunResult, column: str) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(result.series["t"], float), np.asarray(result.series[column], float)


def _shared(results: Sequence[RunResult], column: str) -> RunResult | None:
    """The run with the longest record of ``column`` if every run's is a prefix of it, else None."""
    longest = max(results, key=lambda r: len(r.series["t"]))
    ref = np.asarray(longest.series[column], float)
    for r in results:
        x = np.asarray(r.series[column], float)
        if not np.array_equal(x, ref[:x.size], equal_nan=True):
            return None
    return longest


def _draw_reference(ax: Axes, results, colours, column: str) -> list:
    shared = _shared(results, column)
    if shared is not None:
        ax.plot(*_series(shared, column), ls="--", lw=1.2, color=_REF, zorder=3)
    else:
        for r, c in zip(results, colours):
            ax.plot(*_series(r, column), ls="--", lw=1.0, color=c, zorder=3)
    return [Line2D([], [], ls="--", color=_REF, label=f"{column.removesuffix('_deg')} (reference, dashed)")]


def draw_envelope(ax: Axes, results, colours, channel: int) -> list:
    """+-mu dashed, guaranteed band dotted, per distinct envelope; y clipped to the data and
    +-mu (at most ERROR_AXIS_CAP mu) so the plotted band stays readable."""
    groups: dict = {}
    for r, c in zip(results, colours):
        groups.setdefault(r.spec.envelopes[channel], c)
    t_end = max((float(np.nanmax(r.series["t"])) for r in results if len(r.series["t"])), default=1.0)
    t = np.linspace(0.0, t_end, 600)
    mu_max, band_max = 0.0, 0.0
    for env, c in groups.items():
        colour = _ENV if len(groups) == 1 else c
        mu = np.array([env.mu(x) for x in t])
        ax.plot(t, mu, t, -mu, ls="--", lw=1.0, color=colour, zorder=2)
        ax.plot(t, env.delta_hi * mu, t, -env.delta_lo * mu, ls=":", lw=1.2, color=colour, zorder=2)
        mu_max = max(mu_max, float(mu.max()))
        band_max = max(band_max, max(env.delta_lo, env.delta_hi) * float(mu.max()))
    column = ("e1_deg", "e2")[channel]
    e_max = max((float(np.nanmax(np.abs(r.series[column]))) for r in results
                 if np.isfinite(r.series[column]).any()), default=0.0)
    lim = 1.15 * max(mu_max, min(e_max, ERROR_AXIS_CAP * mu_max))
    ax.set_ylim(-lim, lim)
    deltas = ", ".join(f"-{e.delta_lo:g} mu, {e.delta_hi:g} mu" for e in groups)
    band = f"guaranteed band ({deltas})"
    notes = []
    if band_max > lim:
        band += ": beyond the axis"
        notes.append(f"guaranteed band up to {band_max / mu_max:.3g}x mu lies beyond the axis")
    if e_max > lim:
        notes.append("errors beyond the axis are cut")
    if notes:
        ax.set_title("y axis clipped to +-mu: " + "; ".join(notes), fontsize=8, loc="left")
    return [Line2D([], [], ls="--", color=_ENV, label="+-mu(t) (paper's envelope)"),
            Line2D([], [], ls=":", color=_ENV, label=band)]


def _limits(result: RunResult, actuator: str) -> tuple[float, float]:
    lim = result.spec.limits
    if actuator == "elevator":
        return float(np.degrees(lim.de_min_rad)), float(np.degrees(lim.de_max_rad))
    return lim.throttle_min, lim.throttle_max


def draw_limits(ax: Axes, results, actuator: str, columns: Sequence[str]) -> list:
    """The actuator limits; y clipped to the limits plus 25 % of their span."""
    bounds = sorted({b for r in results for b in _limits(r, actuator)})
    for b in bounds:
        ax.axhline(b, ls="-.", lw=1.0, color=_LIMIT, zorder=1)
    lo, hi = bounds[0], bounds[-1]
    pad = 0.25 * (hi - lo)
    data = [np.asarray(r.series[c], float) for r in results for c in columns]
    finite = np.concatenate([d[np.isfinite(d)] for d in data] + [np.array([lo, hi])])
    span = 0.05 * (hi - lo)
    ax.set_ylim(max(float(finite.min()), lo - pad) - span, min(float(finite.max()), hi + pad) + span)
    return [Line2D([], [], ls="-.", color=_LIMIT, label=f"{actuator} limits")]


def draw_faults(ax: Axes, results) -> list:
    """Grey vertical lines at the fault onsets of ``results``; returns legend handles."""
    onsets = sorted({e.t for r in results for e in r.events if e.kind == "fault"})
    for t in onsets:
        ax.axvline(t, lw=0.9, color=_FAULT, alpha=0.8, zorder=0)
    return [Line2D([], [], lw=0.9, color=_FAULT, label="fault onset")] if onsets else []


def _draw_panel(ax: Axes, panel: Panel, results: Sequence[RunResult], colours, first: bool) -> None:
    handles = [Line2D([], [], color=c, lw=1.6, label=r.spec.name)
               for r, c in zip(results, colours)] if first else []
    for r, c in zip(results, colours):
        for column, ls, _ in panel.lines:
            ax.plot(*_series(r, column), ls=ls, lw=1.3 if ls == "-" else 1.0, color=c, zorder=4)
    if len(panel.lines) > 1:
        handles += [Line2D([], [], ls=ls, color=_REF, label=text) for _, ls, text in panel.lines]
    if panel.reference:
        handles += _draw_reference(ax, results, colours, panel.reference)
    if panel.envelope is not None:
        handles += draw_envelope(ax, results, colours, panel.envelope)
    if panel.limits:
        handles += draw_limits(ax, results, panel.limits, [c for c, _, _ in panel.lines])
    handles += draw_faults(ax, results)
    ax.set_ylabel(panel.ylabel)
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(handles=handles, fontsize=7.5, loc="best", framealpha=0.85)


def figure(key: str, results: Sequence[RunResult], *, number: int | None = None,
           study_name: str | None = None) -> Figure:
    """Draw figure ``key`` (one of :data:`FIGURES`) for a study's runs.

    Parameters
    ----------
    key : str
        ``"xi"``, ``"errors"``, ``"V_h"``, ``"theta"``, ``"alpha_q"``, ``"sliding"`` or
        ``"inputs"``.
    results : sequence of RunResult
        One colour per run, legend = run name.
    number : int, optional
        The paper's figure number, shown in the title.
    study_name : str, optional
        Shown in the title.

    Returns
    -------
    matplotlib.figure.Figure
        With an Agg canvas attached (``fig.savefig`` works; nothing is registered with pyplot).
    """
    if not results:
        raise ValueError("no runs to plot")
    spec = _BY_KEY[key]
    n = len(spec.panels)
    fig = new_figure(10.0, 2.0 + 3.2 * n)
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    colours = run_colours(len(results))
    for i, (ax, panel) in enumerate(zip(axes, spec.panels)):
        _draw_panel(ax, panel, results, colours, first=i == 0)
    axes[-1].set_xlabel("t [s]")
    axes[-1].set_xlim(left=0.0)
    head = f"Fig. {number}: " if number is not None else ""
    tail = f" ({study_name})" if study_name else ""
    fig.suptitle(f"{head}{spec.title}{tail}", fontsize=11)
    return fig


def new_figure(width: float, height: float) -> Figure:
    """A constrained-layout figure with an Agg canvas (no pyplot state)."""
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def write_png(fig: Figure, path: Path | str, dpi: int = DPI) -> Path:
    """Render ``fig`` to PNG and write it atomically to ``path``."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return atomic_write_bytes(path, buf.getvalue())


def study_figures(
    results: Sequence[RunResult],
    out_dir: Path | str,
    numbering: Literal["scenario1", "scenario2"] | None,
    *,
    study_name: str | None = None,
) -> list[Path]:
    """Write every figure of :data:`FIGURES` for a study as PNG into ``out_dir``.

    Parameters
    ----------
    results : sequence of RunResult
        The study's runs.
    out_dir : path-like
        Folder of the PNGs (created if needed), typically ``DIR/<study>/figures``.
    numbering : {"scenario1", "scenario2"} or None
        The paper's numbering for the file names and titles: Scenario 1 is Figs. 3-9
        (``fig03_xi.png`` ... ``fig09_inputs.png``), Scenario 2 Figs. 10-15 (its xi figure,
        which the paper has not, is ``xi.png``); None: ``errors.png`` etc.
    study_name : str, optional
        Shown in the titles.

    Returns
    -------
    list of Path
        The files written, in the paper's order. Each is written atomically.
    """
    out_dir = Path(out_dir)
    paths = []
    for spec in FIGURES:
        number = NUMBERING.get(numbering or "", {}).get(spec.key)
        fig = figure(spec.key, results, number=number, study_name=study_name)
        paths.append(write_png(fig, out_dir / figure_name(spec.key, numbering)))
    return paths
