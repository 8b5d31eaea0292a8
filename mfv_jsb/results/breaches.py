"""Breaches: the ``breached`` status and the intervals a run's errors spent outside a band.

A run is ``ok`` only when it flew its whole duration without a funnel breach. A run flown
through a breach (``breach_rule: saturate``) ends ``breached``: :func:`flown_status` is the one
place that maps the closed loop's outcome to that status, for single runs
(:func:`mfv_jsb.loop.simulate.run`) and batches (:mod:`mfv_jsb.loop.batch`) alike.

A breach is judged on the truth: the loop's ``judge`` block (:mod:`mfv_jsb.loop.chain`) flags
``breached1`` / ``breached2`` when the TRUE error is at or beyond the run's guaranteed band
(:func:`mfv_jsb.control.ppc.breached_kernel`), whatever the controller reports and for every
controller (the baselines SMC and SMC-RL too, against the envelope they are judged by); the stop
rule and ``breached`` both follow it. The controller's own flags (``breached1_est``,
``breached2_est``, computed on what it measures or estimates) are logged beside them;
:func:`estimate_intervals` lists where the two disagree. Every run's excursions outside the
bands it is judged against are listed apart (:func:`outside_intervals`), from its logged series.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import NamedTuple

import numpy as np

from mfv_jsb.loop.status import BREACHED, FLEW, flown_status  # noqa: F401 - re-exported

#: Error channels: (channel, error column, envelope column, unit).
CHANNELS = (("e1", "e1_deg", "mu1_deg", "deg"), ("e2", "e2", "mu2", "m/s"))


def breach_message(breach_times: Mapping[str, float]) -> str:
    """" through a funnel breach (e2 from 13.61 s)": what a breached run's message adds."""
    first = [f"{ch} from {t:.2f} s" for ch, t in breach_times.items() if math.isfinite(t)]
    return f" through a funnel breach ({', '.join(first)})" if first else ""


class Interval(NamedTuple):
    """A stretch of a run with an error outside a band.

    ``start`` is the first logged sample outside, ``end`` the first sample back inside (the last
    sample when the run ends outside), so ``end - start`` is the time outside; ``worst`` is the
    error of largest magnitude in it (signed, in the channel's unit).
    """

    channel: str
    band: str
    start: float
    end: float
    worst: float

    @property
    def duration(self) -> float:
        """Time outside the band [s]."""
        return self.end - self.start


def _runs(outside: np.ndarray) -> list[tuple[int, int]]:
    """(first, one past last) index of every run of True in ``outside``."""
    edges = np.diff(np.concatenate(([0], outside.astype(np.int8), [0])))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)))


def outside_intervals(series: Mapping[str, np.ndarray], bands: Mapping[str, tuple[float, float]],
                      band: str = "guaranteed") -> list[Interval]:
    """Every interval a run's errors spent outside a band, by channel then time.

    Parameters
    ----------
    series
        The run's logged series (``t``, ``e1_deg``, ``e2``, ``mu1_deg``, ``mu2``).
    bands
        ``{"e1": (delta_lo, delta_hi), "e2": ...}``: the band is
        ``-delta_lo mu < e < delta_hi mu`` (the PPC guarantee); ``(1, 1)`` is the plotted ±mu.
        The inequalities are those of :func:`mfv_jsb.results.metrics.compute_metrics`.
    band
        Its name, recorded in each :class:`Interval` (``guaranteed`` or ``plotted``).

    Returns
    -------
    list of Interval
    """
    t = np.asarray(series["t"], dtype=float)
    out = []
    for ch, e_col, mu_col, _ in CHANNELS:
        e, mu = np.asarray(series[e_col], dtype=float), np.asarray(series[mu_col], dtype=float)
        lo, hi = bands[ch]
        inside = (-lo * mu < e) & (e < hi * mu)
        for i, j in _runs(~inside):
            k = i + int(np.argmax(np.abs(e[i:j])))
            out.append(Interval(ch, band, float(t[i]), float(t[min(j, len(t) - 1)]), float(e[k])))
    return out


def guaranteed_bands(spec) -> dict[str, tuple[float, float]]:
    """``{"e1": (delta_lo, delta_hi), "e2": ...}`` of a run spec's envelopes (its guaranteed band)."""
    env1, env2 = spec.envelopes
    return {"e1": (env1.delta_lo, env1.delta_hi), "e2": (env2.delta_lo, env2.delta_hi)}


def plotted_bands() -> dict[str, tuple[float, float]]:
    """The bands of the plotted ±mu, in the form :func:`outside_intervals` takes."""
    return {"e1": (1.0, 1.0), "e2": (1.0, 1.0)}


#: Kinds of disagreement between the controller's flag and the judged one (Interval.band).
MISSED, FALSE_ALARM = "estimate_missed", "estimate_false_alarm"
_DISAGREE = {MISSED: "the controller's own flag said inside while the true {ch} was outside its "
                     "guaranteed band",
             FALSE_ALARM: "the controller's own flag said breached while the true {ch} was inside"}


def estimate_intervals(series: Mapping[str, np.ndarray]) -> list[Interval]:
    """Where a controller's own breach flags disagree with the judged ones, by channel then time.

    Parameters
    ----------
    series
        The run's logged series: ``t``, the errors, the judged flags ``breached1`` /
        ``breached2`` and the controller's ``breached1_est`` / ``breached2_est`` (a run of a
        controller without flags of its own has none: no interval).

    Returns
    -------
    list of Interval
        ``band`` :data:`MISSED` (judged breached, the controller said inside) or
        :data:`FALSE_ALARM` (the reverse); ``worst`` the true error of largest magnitude.
    """
    t = np.asarray(series["t"], dtype=float)
    out = []
    for k, (ch, e_col, _, _) in enumerate(CHANNELS, start=1):
        if f"breached{k}_est" not in series or f"breached{k}" not in series:
            continue
        e = np.asarray(series[e_col], dtype=float)
        judged = np.asarray(series[f"breached{k}"]) != 0
        est = np.asarray(series[f"breached{k}_est"]) != 0
        for band, mask in ((MISSED, judged & ~est), (FALSE_ALARM, est & ~judged)):
            for i, j in _runs(mask):
                w = i + int(np.argmax(np.abs(e[i:j])))
                out.append(Interval(ch, band, float(t[i]), float(t[min(j, len(t) - 1)]), float(e[w])))
    return out


def interval_event(iv: Interval) -> dict[str, object]:
    """An ``events.json`` entry of an interval (kind ``outside_band``, or ``estimate`` for a
    disagreement of the controller's own flag, :func:`estimate_intervals`)."""
    unit = {ch: u for ch, _, _, u in CHANNELS}[iv.channel]
    what = (_DISAGREE[iv.band].format(ch=iv.channel) if iv.band in _DISAGREE
            else f"{iv.channel} outside the {iv.band} band")
    return {"t": iv.start, "kind": "estimate" if iv.band in _DISAGREE else "outside_band",
            "detail": f"{what} from {iv.start:.2f} s to {iv.end:.2f} s, worst {iv.worst:.4g} {unit}",
            "channel": iv.channel, "band": iv.band, "start": iv.start, "end": iv.end,
            "worst": iv.worst}


def band_notes(name: str, status: str, series: Mapping[str, np.ndarray],
               bands: Mapping[str, tuple[float, float]]) -> list[str]:
    """summary.md notes of one run: flown through a breach; time outside ±mu and the guaranteed band.

    Parameters
    ----------
    name, status
        The run's name and status.
    series, bands
        As for :func:`outside_intervals` (``bands``: the guaranteed band's deltas).
    """
    t = np.asarray(series["t"], dtype=float)
    flown = float(t[-1] - t[0]) if t.size else 0.0
    notes = []
    if status == BREACHED:
        notes.append(f"Run {name} flew through a funnel breach (status {BREACHED}): the PPC "
                     "guarantee did not hold, and its results are not a success.")
    for band, deltas in (("guaranteed", bands), ("plotted", plotted_bands())):
        ivs = outside_intervals(series, deltas, band)
        for ch, _, _, unit in CHANNELS:
            mine = [iv for iv in ivs if iv.channel == ch]
            if not mine:
                continue
            total = sum(iv.duration for iv in mine)
            worst = max(mine, key=lambda iv: abs(iv.worst))
            what = "±mu" + ch[1] if band == "plotted" else "its guaranteed band"
            notes.append(f"Run {name}: {ch} outside {what} for {total:.3g} s of {flown:.3g} s "
                         f"({len(mine)} interval(s), first from {mine[0].start:.2f} s; worst "
                         f"{worst.worst:.3g} {unit} at {worst.start:.2f}-{worst.end:.2f} s).")
    ivs = estimate_intervals(series)
    for ch, _, _, _ in CHANNELS:
        for band in (MISSED, FALSE_ALARM):
            mine = [iv for iv in ivs if iv.channel == ch and iv.band == band]
            if mine:
                total = sum(iv.duration for iv in mine)
                notes.append(f"Run {name}: {_DISAGREE[band].format(ch=ch)} for {total:.3g} s "
                             f"({len(mine)} interval(s), first from {mine[0].start:.2f} s); the "
                             "run is judged on the true error.")
    return notes


__all__ = ["BREACHED", "CHANNELS", "FALSE_ALARM", "FLEW", "Interval", "MISSED", "band_notes",
           "breach_message", "estimate_intervals", "flown_status", "guaranteed_bands", "interval_event", "outside_intervals", "plotted_bands"]
