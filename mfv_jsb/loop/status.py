"""Run statuses: the one table the loop's codes index (kernels return ``CODES[name]``)."""

from __future__ import annotations

OK, DIVERGED, GROUND, ALPHA_RANGE, SPEED_RANGE, FUNNEL_BREACH = (
    "ok", "diverged", "ground", "alpha_out_of_range", "speed_out_of_range", "funnel_breach")
#: Status names by code.
STATUSES = (OK, DIVERGED, GROUND, ALPHA_RANGE, SPEED_RANGE, FUNNEL_BREACH)
#: Code of each status.
CODES = {name: i for i, name in enumerate(STATUSES)}
