"""Run statuses: the one table the loop's codes index (kernels return ``CODES[name]``)."""

from __future__ import annotations

import math
from collections.abc import Iterable

OK, DIVERGED, GROUND, ALPHA_RANGE, SPEED_RANGE, FUNNEL_BREACH = (
    "ok", "diverged", "ground", "alpha_out_of_range", "speed_out_of_range", "funnel_breach")
#: A run the controller ended: its step raised, or returned a non-finite, missing or non-number
#: command (the controller's fault, never the plant's).
CONTROLLER_ERROR = "controller_error"
#: Status names by code.
STATUSES = (OK, DIVERGED, GROUND, ALPHA_RANGE, SPEED_RANGE, FUNNEL_BREACH, CONTROLLER_ERROR)
#: Code of each status.
CODES = {name: i for i, name in enumerate(STATUSES)}
#: Status of a run that flew its whole duration through a funnel breach.
BREACHED = "breached"
#: Statuses of runs that flew their whole duration.
FLEW = (OK, BREACHED)

def flown_status(status: str, breach_times: Iterable[float]) -> str:
    """The status of a run: ``breached`` when it flew to its end (``status`` ok) through a breach.

    Parameters
    ----------
    status
        The closed loop's status (:data:`STATUSES`).
    breach_times
        The first breach time of each channel, NaN where the channel never breached.

    Returns
    -------
    str
        ``status`` unchanged, or :data:`BREACHED`.
    """
    breached = any(math.isfinite(t) for t in breach_times)
    return BREACHED if status == OK and breached else status
