"""A JSBSim run as a Tacview ACMI 2.2 text file: a 3-D replay (``mfv-jsb export RUN --acmi``).

The file is what a run folder holds, decimated: ``timeseries.csv`` gives the frames (time,
position, attitude, airspeed, angle of attack, span), ``events.json`` the bookmarks (fault
onsets, limits, breaches, the stop), ``scenario.resolved.yaml`` the names. Format (Tacview's
"Technical Reference - ACMI flight recordings 2.2"): two header lines, global properties on
object ``0``, then frames ``#<seconds after ReferenceTime>`` each followed by the aircraft's
line ``<hex id>,T=<lon>|<lat>|<alt>|<roll>|<pitch>|<yaw>,<property>=<value>...`` in degrees
and metres, and bookmarks ``0,Event=Bookmark|<text>``; a text value escapes its commas.

Position and attitude are JSBSim's own, logged by every JSBSim run after the chain's columns
(:data:`mfv_jsb.plants.jsbsim.POSE`: geodetic latitude, longitude, bank, true heading), with
the contract's ``h`` (altitude above sea level) and ``theta_deg``; nothing is reconstructed. A
reduced-model run has no position or lateral attitude and is refused.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from mfv_jsb.results.atomic import atomic_write_text

__all__ = ["ExportError", "OBJECT_ID", "REFERENCE_TIME", "acmi_text", "export_acmi", "read_run"]

#: [choice] The simulation has no calendar date: a fixed reference time keeps exports reproducible.
REFERENCE_TIME = "2000-01-01T00:00:00Z"
#: The aircraft's object id (hexadecimal; 0 is the recording itself).
OBJECT_ID = "101"
#: Columns the replay needs from ``timeseries.csv``.
NEEDED = ("t", "lat_deg", "lon_deg", "h", "roll_deg", "theta_deg", "heading_deg", "V", "alpha_deg", "xi")


class ExportError(ValueError):
    """A run folder that cannot be exported (one line naming it and why; exit code 2)."""


def _escape(text: str) -> str:
    """A text value for an ACMI line: commas escaped, one line."""
    return " ".join(str(text).split()).replace("\\", "/").replace(",", "\\,")


def read_run(folder: Path | str) -> tuple[dict[str, np.ndarray], list[dict[str, Any]], dict[str, Any]]:
    """(series, events, resolved run) of a run folder written by ``mfv-jsb run``.

    Raises
    ------
    ExportError
        Not a run folder, a reduced-model run, or a JSBSim run logged without the pose columns.
    """
    folder = Path(folder)
    csv, events_file, resolved_file = (folder / n for n in ("timeseries.csv", "events.json",
                                                            "scenario.resolved.yaml"))
    for f in (csv, events_file, resolved_file):
        if not f.is_file():
            raise ExportError(f"{folder}: not a run folder (no {f.name}; give OUT/<study>/<run>)")
    try:
        run = yaml.safe_load(resolved_file.read_text())["run"]
        events = json.loads(events_file.read_text())
        with open(csv) as fh:
            header = fh.readline().strip().split(",")
            table = np.loadtxt(fh, delimiter=",", ndmin=2)
    except (OSError, ValueError, KeyError, IndexError, TypeError, yaml.YAMLError) as exc:
        raise ExportError(f"{folder}: cannot read the run's files ({' '.join(str(exc).split())[:200]})") from None
    if run.get("plant") != "jsbsim":
        raise ExportError(f"{folder}: a {run.get('plant')} run; the replay needs a JSBSim run (the reduced "
                          "model has no position, bank or heading)")
    missing = [c for c in NEEDED if c not in header]
    if missing:
        raise ExportError(f"{folder}: timeseries.csv has no {', '.join(missing)} (flown before JSBSim runs "
                          "logged their pose); fly the run again")
    if table.size == 0:
        raise ExportError(f"{folder}: timeseries.csv has no rows")
    series = {name: table[:, i] for i, name in enumerate(header)}
    return series, events, run


def _rows(n: int, every: int) -> np.ndarray:
    """Row indices kept at decimation ``every``: 0, every, 2 every, ... and the last row."""
    rows = np.arange(0, n, every)
    return rows if rows[-1] == n - 1 else np.append(rows, n - 1)


def acmi_text(series: dict[str, np.ndarray], events: list[dict[str, Any]], run: dict[str, Any],
              every: int = 1, title: str = "") -> str:
    """The ACMI 2.2 text of a run's series and events, every ``every``-th logged row (and the last).

    Parameters
    ----------
    series
        The run's columns (:data:`NEEDED` at least; ``xi_left`` / ``xi_right`` when asymmetric).
    events
        ``events.json``'s entries (``t``, ``kind``, ``detail``): each a bookmark at its time.
    run
        The run's resolved settings (name, controller).
    every
        Decimation: keep every N-th logged row.
    title
        The recording's title (default: the run's name).
    """
    t = series["t"]
    rows = _rows(len(t), every)
    dt = float(t[rows[1]] - t[rows[0]]) if len(rows) > 1 else 0.0
    fields = [("TAS", "V", "{:.3f}"), ("AOA", "alpha_deg", "{:.3f}"), ("Xi", "xi", "{:.4f}")]
    fields += [(name, col, "{:.4f}") for name, col in (("XiLeft", "xi_left"), ("XiRight", "xi_right"))
               if col in series]
    controller = str(run.get("controller", ""))
    lines = ["FileType=text/acmi/tacview", "FileVersion=2.2",
             f"0,ReferenceTime={REFERENCE_TIME}",
             "0,ReferenceLongitude=0,ReferenceLatitude=0",
             f"0,Title={_escape(title or run.get('name', 'run'))}",
             "0,DataSource=mfv-jsb (JSBSim)",
             f"0,Comments={_escape(f'1 logged row in {every} ({dt:g} s between frames) and the last; TAS true airspeed m/s, AOA deg, Xi span morphing 0..1')}"]
    frames = [float(t[r]) for r in rows]
    # [choice] what happened in flight: an onset scheduled after the run stopped is left out
    marks = sorted(((float(e["t"]), f"{e['kind']}: {e['detail']}") for e in events
                    if math.isfinite(float(e["t"])) and (float(e["t"]) <= frames[-1] or e["kind"] == "stop")),
                   key=lambda m: m[0])
    j = 0
    for i, r in enumerate(rows):
        while j < len(marks) and marks[j][0] < frames[i]:       # a bookmark between two frames
            lines += [f"#{marks[j][0]:.3f}", f"0,Event=Bookmark|{_escape(marks[j][1])}"]
            j += 1
        lines.append(f"#{frames[i]:.3f}")
        pose = "|".join(f"{series[c][r]:.7f}" if c in ("lat_deg", "lon_deg") else f"{series[c][r]:.3f}"
                        for c in ("lon_deg", "lat_deg", "h", "roll_deg", "theta_deg", "heading_deg"))
        props = ",".join(f"{name}={fmt.format(series[col][r])}" for name, col, fmt in fields)
        first = (f",Type=Air+FixedWing,Name=MFV span-morphing UAV,Pilot={_escape(controller)},Color=Blue"
                 if i == 0 else "")
        lines.append(f"{OBJECT_ID},T={pose},{props}{first}")
        while j < len(marks) and marks[j][0] == frames[i]:
            lines.append(f"0,Event=Bookmark|{_escape(marks[j][1])}")
            j += 1
    for when, text in marks[j:]:                                 # after the last logged row (a stop)
        if when > frames[-1]:
            lines += [f"#{when:.3f}", f"0,Event=Bookmark|{_escape(text)}"]
    return "\n".join(lines) + "\n"


def export_acmi(folder: Path | str, out: Path | str | None = None, every: int = 10) -> Path:
    """Write the ACMI replay of run folder ``folder`` to ``out`` (default ``<folder>/replay.acmi``).

    Raises
    ------
    ExportError
        See :func:`read_run`.
    """
    folder = Path(folder)
    series, events, run = read_run(folder)
    path = Path(out) if out is not None else folder / "replay.acmi"
    return atomic_write_text(path, acmi_text(series, events, run, every, title=f"{folder.parent.name}/{folder.name}"))
