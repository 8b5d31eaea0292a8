"""The error budget of docs/realism.md: a study's runs flown on both plants with each realism
effect of the realistic profile alone, all together and none, and what each moves.

    python -m mfv_jsb.realism.budget scenarios/scenario2.yaml [--jobs 2] [--duration S] > table.md

Per (effect, plant, run): max |e1| [deg], max |e2| [m/s], the fraction of time inside the
guaranteed +-mu bands, max |de'| [deg/s] and max |throttle'| [1/s] of the applied inputs and
the time [s] an applied input sits at a limit. Long: not part of the tests.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from mfv_jsb.realism.config import Realism, profile

#: The effects measured one at a time (the realistic profile's values), then all, then none.
EFFECTS = ("actuators", "engine", "sensors", "turbulence", "gust", "mass", "span")
CASES = ("ideal", *EFFECTS, "all")
COLUMNS = ("max|e1| deg", "max|e2| m/s", "in mu1", "in mu2", "max|de'| deg/s",
           "max|thr'| 1/s", "sat s")


def realism_of(case: str) -> Realism:
    """The realism of one budget case: ideal, one effect of the realistic profile, or all."""
    full = profile("realistic")
    if case == "all":
        return full
    if case == "ideal":
        return Realism()
    return dataclasses.replace(Realism(), **{case: getattr(full, case)})


def measure(spec) -> tuple[float, ...]:
    """Fly ``spec``; the budget's numbers (:data:`COLUMNS`), NaN for a run that stopped early."""
    from mfv_jsb.loop.simulate import run
    from mfv_jsb.studies.study import metrics_of
    r = run(spec)
    m, s = metrics_of(r), r.series
    t = s["t"]
    dt = np.diff(t)
    lim = spec.limits
    de = np.radians(s["de_deg"])
    eps = 1e-9
    at = ((de <= lim.de_min_rad + eps) | (de >= lim.de_max_rad - eps)
          | (s["throttle"] <= lim.throttle_min + eps) | (s["throttle"] >= lim.throttle_max - eps))
    full = r.status in ("ok", "breached")
    inside = [float(np.mean(np.abs(s[e]) <= s[mu])) for e, mu in (("e1_deg", "mu1_deg"), ("e2", "mu2"))]
    return (m["max_abs_e1_deg"], m["max_abs_e2"], *inside, float(np.max(np.abs(np.diff(s["de_deg"]) / dt))),
            float(np.max(np.abs(np.diff(s["throttle"]) / dt))), float(np.sum(dt[at[:-1]])),
            r.status if not full else "")


def _job(args: tuple[str, str, Any]) -> tuple[str, str, str, tuple]:
    case, plant, spec = args
    return case, plant, spec.name, measure(dataclasses.replace(spec, plant=plant, realism=realism_of(case)))


def budget(path: str, jobs: int = 2, duration: float | None = None) -> str:
    """The budget of the study at ``path`` as a markdown table (one row per case, plant, run)."""
    from mfv_jsb.studies.scenario import load_study
    study = load_study(path)
    runs = [dataclasses.replace(s, duration_s=duration) if duration else s for s in study.runs]
    todo = [(c, p, s) for c in CASES for p in ("jsbsim", "reduced") for s in runs]
    with ProcessPoolExecutor(jobs) as pool:
        rows = list(pool.map(_job, todo))
    out = ["| effect | plant | run | " + " | ".join(COLUMNS) + " |",
           "|---|---|---|" + "---|" * len(COLUMNS)]
    for case, plant, name, v in rows:
        cells = [f"{x:.3g}" if isinstance(x, float) else str(x) for x in v[:7]]
        note = f" ({v[7]})" if v[7] else ""
        out.append(f"| {case} | {plant} | {name}{note} | " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m mfv_jsb.realism.budget", description=__doc__.split("\n")[0])
    ap.add_argument("scenario")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--duration", type=float, default=None, help="override every run's duration [s]")
    a = ap.parse_args(argv)
    sys.stdout.write(budget(a.scenario, a.jobs, a.duration))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
