"""What figures and summaries call things: controllers, runs, fault onsets, sliding surfaces.

One table, :data:`CONTROLLERS`, maps a controller's registered name to the name a reader of
the paper knows (``smc_ppc`` -> ``SMC+PPC``) and to the definitions and units of its sliding
surfaces. A controller not in the table (a plugin) is shown by its registered name, and its
surfaces in "controller units".
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from mfv_jsb.mission.faults import ACTUATORS, BIAS, LOE, fault_events

__all__ = ["CONTROLLERS", "ControllerLabel", "controller_label", "controller_name", "fault_onsets",
           "run_name"]


@dataclass(frozen=True, slots=True)
class ControllerLabel:
    """How figures name a controller and its sliding surfaces.

    Parameters
    ----------
    name : str
        Display name (legends, titles).
    surfaces : str
        What the sliding surfaces are built on (a column title of the sliding-surface figure).
    s1, s2 : str
        Axis labels of the attitude and velocity surfaces, with their units.
    """

    name: str
    surfaces: str
    s1: str
    s2: str


# Eqs. 23 and 39: surfaces on the transformed errors eps (dimensionless), so s1 in 1/s
_ON_EPS = ("on the transformed errors eps (Eqs. 23, 39)", "s1 = c1 eps1 + eps1' [1/s]", "s2 = c2 eps2 [-]")
_ON_ERRORS = ("on the errors e", "s1 = c1 e1 + e1' [rad/s]", "s2 = c2 e2 [m/s]")

#: Display names and sliding surfaces of the shipped controllers, by registered name.
CONTROLLERS: dict[str, ControllerLabel] = {
    "smc_ppc": ControllerLabel("SMC+PPC", *_ON_EPS),
    "smc_ppc_ftc": ControllerLabel("SMC+PPC-FTC", *_ON_EPS),   # the same surfaces (docs/ftc.md)
    "smc": ControllerLabel("SMC", *_ON_ERRORS),
    "smc_rl": ControllerLabel("SMC-RL", *_ON_ERRORS),
}

_CASE = re.compile(r"case[ _-]?(\d+)", re.IGNORECASE)
_FOLDERS = re.compile(r"[/\\]")
_SHORT = {LOE: "LOE", BIAS: "bias"}


def controller_label(controller: str) -> ControllerLabel:
    """The :class:`ControllerLabel` of a registered controller name; an unknown (plugin)
    controller is named as registered (one given by import path by its file or module and
    class: ``/abs/dir/pid.py:PID`` -> ``pid.py:PID``, no folder in a title), its surfaces in
    "controller units"."""
    return CONTROLLERS.get(controller) or ControllerLabel(
        _short(controller), "", "s1 [controller units]", "s2 [controller units]")


def _short(controller: str) -> str:
    """``module:Class`` or ``some/dir/file.py:Class`` without its folders."""
    module, sep, attr = controller.rpartition(":")
    return f"{_FOLDERS.split(module)[-1]}:{attr}" if sep else controller


def controller_name(controller: str) -> str:
    """Display name of a controller: ``"smc_ppc"`` -> ``"SMC+PPC"``; unknown names unchanged."""
    return controller_label(controller).name


def run_name(name: str, controller: str | None = None) -> str:
    """Display name of a run (or campaign arm).

    A run named after its controller (or, without ``controller``, after any controller of
    :data:`CONTROLLERS`) is shown as that controller (``smc_rl`` -> ``SMC-RL``); ``case2`` as
    ``Case 2`` (the paper's fault cases); any other name unchanged.
    """
    if name == controller or (controller is None and name in CONTROLLERS):
        return controller_name(name)
    case = _CASE.fullmatch(name)
    return f"Case {int(case.group(1))}" if case else name


def _part(actuator: str, kind: str, lam: float | None) -> str:
    return f"{actuator} LOE λ = {lam:g}" if kind == LOE else f"{actuator} {_SHORT.get(kind, kind)}"


def _onset_label(parts_by_run: Sequence[frozenset]) -> str:
    """One onset's label from each faulted run's (actuator, kind, lambda) parts at that time."""
    if len(set(parts_by_run)) == 1:
        parts = sorted(parts_by_run[0], key=lambda p: (p[1] != LOE, ACTUATORS.index(p[0])))
        loe = [_part(*p) for p in parts if p[1] == LOE]
        other = sorted({p[1] for p in parts if p[1] != LOE})
        rest = [" + ".join(a for a, k, _ in parts if k == kind) + f" {_SHORT.get(kind, kind)}"
                for kind in other]
        return ", ".join(loe + rest)
    kinds = sorted({p[1] for parts in parts_by_run for p in parts}, key=lambda k: k != LOE)
    actuators = sorted({p[0] for parts in parts_by_run for p in parts}, key=ACTUATORS.index)
    return f"{'/'.join(actuators)} {' + '.join(_SHORT.get(k, k) for k in kinds)} (per run)"


def fault_onsets(results: Sequence[Any]) -> list[tuple[float, str]]:
    """Fault onsets of a set of runs, each with a label naming its fault.

    Parameters
    ----------
    results : sequence of RunResult
        Their ``spec.faults`` give the events (:func:`mfv_jsb.mission.faults.fault_events`,
        the same events a run logs), up to each run's duration.

    Returns
    -------
    list of (float, str)
        (onset time [s], label), sorted by time; e.g. ``(30.0, "elevator LOE λ = 0.8")`` and
        ``(50.0, "elevator + throttle bias")``. Where the runs' faults at one time differ (the
        paper's fault cases), the label names the actuators and kinds and says "(per run)".
    """
    by_time: dict[float, list[frozenset]] = {}
    for r in results:
        faults = r.spec.faults
        parts: dict[float, set] = {}
        for e in fault_events(faults):
            if e.t <= r.spec.duration_s and math.isfinite(e.t):
                lam = getattr(faults, e.actuator).lambda_ if e.kind == LOE else None
                parts.setdefault(e.t, set()).add((e.actuator, e.kind, lam))
        for t, p in parts.items():
            by_time.setdefault(t, []).append(frozenset(p))
    return [(t, _onset_label(by_time[t])) for t in sorted(by_time)]
