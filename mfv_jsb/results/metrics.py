"""Run metrics (the metrics.json contract of docs/architecture.md) and the paper comparison.

`compute_metrics` turns one run's time series into a dict of plain JSON values.
Statistics use the finite samples only (a diverged run keeps its meaningful part;
its ``status`` says how it ended); a statistic with no finite sample is None.
RMS and envelope fractions are per sample: the loop logs at a fixed step.

Recovery after a fault event (design choice, [choice]): for an event at t_f, with
the window W = [t_f, min(next later event, t_f + 10 s)) (or to the end of the run; the
10 s horizon keeps later reference manoeuvres, such as the end of the climb at 60 s, out
of a fault's recovery) and, per channel k
(e1 in deg, e2 in m/s),

    L_k   = max |e_k| over the pre-event window [t_f - pre_s, t_f)   (0 if empty)
    tol_k = L_k + tol_frac * mu_k(t)                                  (default tol_frac = 0.05)

the recovery time is the time from t_f to the first sample after which |e1| <= tol_1
and |e2| <= tol_2 hold at every sample to the end of W: the errors are back at their
pre-fault level within 5 % of the prescribed envelope. It is 0.0 when the errors never
left that band, and None when they are still outside it at the end of W (not recovered
before the next event or the end of the run). NaN counts as outside.

`paper_comparison` builds the "paper reports vs this study" rows of
paper-model.md section 11 from per-run metrics, from the row tables
`SCENARIO1_ROWS` and `SCENARIO2_ROWS`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Literal

import numpy as np

__all__ = [
    "H_ERR_LATE_T_S",
    "RECOVERY_PRE_S",
    "RECOVERY_TOL_FRAC",
    "RECOVERY_WINDOW_S",
    "SCENARIO1_ROWS",
    "SCENARIO2_ROWS",
    "compute_metrics",
    "envelope_fractions",
    "estimate_metrics",
    "paper_comparison",
    "recovery_after",
]

H_ERR_LATE_T_S = 70.0  # max_abs_h_err_after_70s: 10 s after the paper's climb ends
RECOVERY_PRE_S = 5.0
RECOVERY_TOL_FRAC = 0.05
RECOVERY_WINDOW_S = 10.0
TREND_PRE_S = 1.0
#: Tolerances of :func:`trend_response` [choice]: small against the signals' fault transients.
THETA_D_TOL_DEG = 0.01
ALPHA_TOL_DEG = 0.05
Q_TOL_DPS = 0.1
#: Window around the end of the climb and morphing (60 s) for the paper's extremes "near 60 s".
NEAR_60S = (55.0, 65.0)
_CHANNELS = (("e1", "e1_deg", "mu1_deg"), ("e2", "e2", "mu2"))
_REQUIRED = ("t", "e1_deg", "e2", "mu1_deg", "mu2", "de_deg", "throttle",
             "alpha_deg", "q_dps", "h", "h_d", "theta_d_deg")


def _column(series: Mapping[str, Any], name: str) -> np.ndarray:
    try:
        return np.asarray(series[name], dtype=float)
    except KeyError:
        raise ValueError(f"series is missing column {name!r}") from None


def _finite_stat(fn: Callable[[np.ndarray], Any], x: np.ndarray) -> float | None:
    x = x[np.isfinite(x)]
    return float(fn(x)) if x.size else None


def _rms(x: np.ndarray) -> float:
    return math.sqrt(float(np.mean(x * x)))


def envelope_fractions(e: np.ndarray, mu: np.ndarray, delta_lo: float, delta_hi: float) -> dict:
    """Fractions of samples inside the plotted band |e| <= mu and the guaranteed band.

    The guaranteed band is the open interval ``(-delta_lo mu, delta_hi mu)`` (Eq. 18).

    Returns
    -------
    dict
        ``{"plotted": float, "guaranteed": float}``, None each for an empty series.
    """
    e = np.asarray(e, dtype=float)
    mu = np.asarray(mu, dtype=float)
    if e.size == 0:
        return {"plotted": None, "guaranteed": None}
    plotted = np.abs(e) <= mu
    guaranteed = (e > -delta_lo * mu) & (e < delta_hi * mu)
    return {"plotted": float(np.mean(plotted)), "guaranteed": float(np.mean(guaranteed))}


def recovery_after(
    t: np.ndarray,
    errors: Sequence[np.ndarray],
    mus: Sequence[np.ndarray],
    t_event: float,
    t_window_end: float = math.inf,
    *,
    pre_s: float = RECOVERY_PRE_S,
    tol_frac: float = RECOVERY_TOL_FRAC,
) -> float | None:
    """Recovery time [s] after an event at ``t_event`` (criterion in the module docstring).

    Parameters
    ----------
    t : array
        Sample times [s], increasing.
    errors, mus : sequences of arrays
        Per channel, the tracking error and its envelope mu(t), in the same unit.
    t_event, t_window_end : float
        The event time and the end of its window (exclusive).
    pre_s, tol_frac : float
        Pre-event window length [s] and tolerance as a fraction of mu.

    Returns
    -------
    float or None
        Seconds after ``t_event``; 0.0 if the band was never left; None if not recovered.
    """
    pre = (t >= t_event - pre_s) & (t < t_event)
    win = np.flatnonzero((t >= t_event) & (t < t_window_end))
    if win.size == 0:
        return None
    outside = np.zeros(win.size, dtype=bool)
    for e, mu in zip(errors, mus):
        level = _finite_stat(np.max, np.abs(e[pre])) or 0.0
        outside |= ~(np.abs(e[win]) <= level + tol_frac * mu[win])
    if not outside.any():
        return 0.0
    last = int(np.flatnonzero(outside)[-1])
    if last == win.size - 1:
        return None
    return float(t[win[last + 1]] - t_event)


def trend_response(t: np.ndarray, x: np.ndarray, t_event: float, tol: float, *,
                   pre_s: float = TREND_PRE_S, window_s: float = RECOVERY_WINDOW_S
                   ) -> tuple[float | None, float | None]:
    """When a signal leaves, and when it returns to, its pre-event trend after an event.

    [choice] The trend is the straight line fitted to ``x`` over [t_event - pre_s, t_event)
    and extrapolated; the deviation is ``x - trend``. Returns (first time after the event with
    |deviation| > tol, time after which |deviation| <= tol to the end of the window), in
    seconds after ``t_event``; (None, 0.0) if it never left; (s, None) if it had not returned
    by the end of the window. Used for the paper's "theta_d adapts after 0.33 s" and "alpha
    recovers within 1 s, q within 0.5 s".
    """
    pre = (t >= t_event - pre_s) & (t < t_event)
    win = np.flatnonzero((t >= t_event) & (t < t_event + window_s))
    if pre.sum() < 2 or win.size == 0:
        return None, None
    slope, icpt = np.polyfit(t[pre], x[pre], 1)
    out = ~(np.abs(x[win] - (slope * t[win] + icpt)) <= tol)
    if not out.any():
        return None, 0.0
    first, last = np.flatnonzero(out)[[0, -1]]
    left = float(t[win[first]] - t_event)
    back = None if last == win.size - 1 else float(t[win[last + 1]] - t_event)
    return left, back


def _window_range(t: np.ndarray, x: np.ndarray, lo: float, hi: float) -> list[float] | None:
    sel = x[(t >= lo) & (t <= hi) & np.isfinite(x)]
    return [float(sel.min()), float(sel.max())] if sel.size else None


def compute_metrics(
    series: Mapping[str, Any],
    *,
    status: str,
    bands: Mapping[str, tuple[float, float]],
    events: Sequence[tuple] = (),
    steps: int | None = None,
    wall_s: float,
    recovery_pre_s: float = RECOVERY_PRE_S,
    recovery_tol_frac: float = RECOVERY_TOL_FRAC,
    recovery_window_s: float = RECOVERY_WINDOW_S,
) -> dict:
    """Metrics of one run, with exactly the keys of the metrics.json contract.

    Parameters
    ----------
    series : mapping of column name -> 1-D array
        At least t, e1_deg, e2, mu1_deg, mu2, de_deg, throttle, alpha_deg, q_dps, h, h_d
        (the applied, post-fault ``de_deg`` and ``throttle`` are used).
    status : str
        How the run ended (passed through).
    bands : mapping
        ``{"e1": (delta_lo, delta_hi), "e2": (delta_lo, delta_hi)}``: the envelope
        deltas (paper delta_11, delta_12 and delta_21, delta_22).
    events : sequence of (t, actuator, kind, description)
        Fault onsets, e.g. `mfv_jsb.mission.faults.fault_events`; any order.
    steps : int, optional
        Control steps run; default ``len(t) - 1`` (one logged sample per step plus t = 0).
    wall_s : float
        Wall-clock time of the run [s].
    recovery_pre_s, recovery_tol_frac, recovery_window_s : float
        Parameters of the recovery criterion (module docstring).

    Returns
    -------
    dict
        status, max_abs_e1_deg, max_abs_e2, rms_e1_deg, rms_e2, envelope
        ({"e1": {"plotted", "guaranteed"}, "e2": ...}), de_min_deg, de_max_deg,
        throttle_min, throttle_max, alpha_min_deg, alpha_max_deg, q_min_dps, q_max_dps,
        max_abs_h_err, max_abs_h_err_after_70s, recovery (one dict per event: t, actuator,
        kind, description, recovery_s, peak_abs_e1_deg, peak_abs_e2), steps, wall_s; a
        lateral run adds :func:`lateral_metrics`, a run whose controller reports breach flags
        :func:`estimate_metrics`.
    """
    col = {name: _column(series, name) for name in _REQUIRED}
    t = col["t"]
    if any(x.shape != t.shape for x in col.values()) or t.ndim != 1:
        raise ValueError("series columns must be 1-D arrays of the same length")
    missing = [ch for ch, _, _ in _CHANNELS if ch not in bands]
    if missing:
        raise ValueError(f"bands is missing channel(s) {missing}; expected 'e1' and 'e2'")
    for ch, _, _ in _CHANNELS:
        lo, hi = bands[ch]
        if not (lo > 0.0 and hi > 0.0):
            raise ValueError(f"bands[{ch!r}] deltas must be > 0, got {(lo, hi)!r}")

    errors = [col[e] for _, e, _ in _CHANNELS]
    mus = [col[m] for _, _, m in _CHANNELS]
    h_err = np.abs(col["h"] - col["h_d"])

    ordered = sorted(events, key=lambda ev: ev[0])
    recovery = []
    for ev in ordered:
        t_f = float(ev[0])
        t_next = min((float(o[0]) for o in ordered if o[0] > t_f), default=math.inf)
        t_next = min(t_next, t_f + recovery_window_s)
        win = (t >= t_f) & (t < t_next)
        recovery.append({
            "t": t_f,
            "actuator": str(ev[1]),
            "kind": str(ev[2]),
            "description": str(ev[3]),
            "recovery_s": recovery_after(t, errors, mus, t_f, t_next,
                                         pre_s=recovery_pre_s, tol_frac=recovery_tol_frac),
            "peak_abs_e1_deg": _finite_stat(np.max, np.abs(errors[0][win])),
            "peak_abs_e2": _finite_stat(np.max, np.abs(errors[1][win])),
            "theta_d_adapt_s": trend_response(t, col["theta_d_deg"], t_f, THETA_D_TOL_DEG)[0],
            "alpha_recovery_s": trend_response(t, col["alpha_deg"], t_f, ALPHA_TOL_DEG)[1],
            "q_recovery_s": trend_response(t, col["q_dps"], t_f, Q_TOL_DPS)[1],
        })

    return {
        "status": str(status),
        "max_abs_e1_deg": _finite_stat(np.max, np.abs(errors[0])),
        "max_abs_e2": _finite_stat(np.max, np.abs(errors[1])),
        "rms_e1_deg": _finite_stat(_rms, errors[0]),
        "rms_e2": _finite_stat(_rms, errors[1]),
        "envelope": {
            ch: envelope_fractions(col[e], col[m], *bands[ch]) for ch, e, m in _CHANNELS
        },
        "de_min_deg": _finite_stat(np.min, col["de_deg"]),
        "de_max_deg": _finite_stat(np.max, col["de_deg"]),
        "throttle_min": _finite_stat(np.min, col["throttle"]),
        "throttle_max": _finite_stat(np.max, col["throttle"]),
        "alpha_min_deg": _finite_stat(np.min, col["alpha_deg"]),
        "alpha_max_deg": _finite_stat(np.max, col["alpha_deg"]),
        "q_min_dps": _finite_stat(np.min, col["q_dps"]),
        "q_max_dps": _finite_stat(np.max, col["q_dps"]),
        "max_abs_h_err": _finite_stat(np.max, h_err),
        "max_abs_h_err_after_70s": _finite_stat(np.max, h_err[t >= H_ERR_LATE_T_S]),
        "alpha_range_near_60s_deg": _window_range(t, col["alpha_deg"], *NEAR_60S),
        "q_range_near_60s_dps": _window_range(t, col["q_dps"], *NEAR_60S),
        "recovery": recovery,
        **lateral_metrics(series),
        **estimate_metrics(series),
        "steps": int(t.size - 1 if steps is None else steps),
        "wall_s": float(wall_s),
    }


def estimate_metrics(series: Mapping[str, Any]) -> dict:
    """``breach_estimate``: per channel, the fraction of logged steps where the controller's own
    breach flag (``breachedK_est``) disagreed with the judged one (``breachedK``, on the true
    error), and the fraction where it missed a judged breach; empty for a run without both
    (its metrics keep the keys they had)."""
    out = {}
    for k, ch in ((1, "e1"), (2, "e2")):
        if f"breached{k}_est" in series and f"breached{k}" in series:
            judged = _column(series, f"breached{k}") != 0
            est = _column(series, f"breached{k}_est") != 0
            n = max(judged.size, 1)
            out[ch] = {"disagree": float(np.count_nonzero(judged != est)) / n,
                       "missed": float(np.count_nonzero(judged & ~est)) / n}
    return {"breach_estimate": out} if out else {}


#: The lateral columns a lateral run logs (:data:`mfv_jsb.loop.chain.LATERAL_COLUMNS`), read here.
LATERAL_REQUIRED = ("phi_deg", "beta_deg", "da_deg", "dr_deg")


def lateral_metrics(series: Mapping[str, Any]) -> dict:
    """max |phi|, max |beta| [deg] and the aileron and rudder ranges [deg] of a lateral run
    (one that logs :data:`LATERAL_REQUIRED`); empty for any other run (its metrics keep the
    keys they had)."""
    if "phi_deg" not in series:
        return {}
    col = {name: _column(series, name) for name in LATERAL_REQUIRED}
    return {
        "max_abs_phi_deg": _finite_stat(np.max, np.abs(col["phi_deg"])),
        "max_abs_beta_deg": _finite_stat(np.max, np.abs(col["beta_deg"])),
        **{f"{s}_{end}_deg": _finite_stat(fn, col[f"{s}_deg"])
           for s in ("da", "dr") for end, fn in (("min", np.min), ("max", np.max))},
    }


# ---------------------------------------------------------------------------
# Paper reports vs this study (paper-model.md section 11)

Runs = Mapping[str, Mapping[str, Any]]
RowDef = tuple[str, str, Callable[[Runs], float | None]]


def metric_at(metrics: Mapping[str, Any], path: str) -> Any:
    """The metric at a dotted path of a metrics dict: ``a.b.0`` is key a, key b, item 0 (None
    passes through)."""
    for key in path.split("."):
        if metrics is None:
            return None
        metrics = metrics[int(key)] if key.isdigit() else metrics[key]
    return metrics


def _reduce(values: Sequence[Any], fn: Callable[[Sequence[float]], float]) -> float | None:
    """fn over values; None if there is none or any is None (e.g. never recovered)."""
    if not values or any(v is None for v in values):
        return None
    return float(fn(values))


def _over_runs(path: str, fn: Callable[[Sequence[float]], float]) -> Callable[[Runs], float | None]:
    return lambda runs: _reduce([metric_at(m, path) for m in runs.values()], fn)


def _of_run(role: str, *paths: str) -> Callable[[Runs], float | None]:
    """The metric of one run; with several paths, the least of them."""
    return lambda runs: _reduce([metric_at(runs[role], p) for p in paths], min)


def _ratio(path: str, num: str, den: str) -> Callable[[Runs], float | None]:
    def value(runs: Runs) -> float | None:
        a, b = metric_at(runs[num], path), metric_at(runs[den], path)
        return None if a is None or not b else float(a / b)
    return value


def _recoveries(metrics: Mapping[str, Any]) -> list:
    return [r["recovery_s"] for r in metrics["recovery"]]


def _over_events(key: str, fn: Callable[[Sequence[float]], float]) -> Callable[[Runs], float | None]:
    """fn over one key of every fault event's recovery entry of every run (None if any is)."""
    return lambda runs: _reduce([r[key] for m in runs.values() for r in m["recovery"]], fn)


def _longest_recovery(runs: Runs) -> float | None:
    values = [v for m in runs.values() for v in _recoveries(m)]
    return _reduce(values, max)


def _recovery_gain(fn: Callable[[Sequence[float]], float]) -> Callable[[Runs], float | None]:
    """100 (1 - T_smc_ppc / T_smc) per fault event (paired by order); events where either
    did not recover or SMC recovered at once are left out."""
    def value(runs: Runs) -> float | None:
        gains = [100.0 * (1.0 - a / b)
                 for a, b in zip(_recoveries(runs["smc_ppc"]), _recoveries(runs["smc"]))
                 if a is not None and b]
        return _reduce(gains, fn)
    return value


SCENARIO1_ROWS: tuple[RowDef, ...] = (
    ("max |e1| over cases [deg]", "< 0.44", _over_runs("max_abs_e1_deg", max)),
    ("max |e2| over cases [m/s]", "<= 0.1 (0.2 %)", _over_runs("max_abs_e2", max)),
    ("least fraction inside +-mu1(t)", "1 (inside mu1)", _over_runs("envelope.e1.plotted", min)),
    ("least fraction inside +-mu2(t)", "1 (inside mu2)", _over_runs("envelope.e2.plotted", min)),
    ("min delta_e [deg]", "> -20", _over_runs("de_min_deg", min)),
    ("max delta_e [deg]", "< 5", _over_runs("de_max_deg", max)),
    ("min throttle [-]", ">= 0.20 (20 %)", _over_runs("throttle_min", min)),
    ("max throttle [-]", "<= 1.00 (100 %)", _over_runs("throttle_max", max)),
    ("longest recovery after a fault [s]", "about 2", _longest_recovery),
    ("largest |e1| after a fault [deg]", "pitch dips, then recovers",
     _over_events("peak_abs_e1_deg", max)),
    ("theta_d leaves its trend after a fault, latest [s]", "0.33", _over_events("theta_d_adapt_s", max)),
    ("alpha back on its trend after a fault, longest [s]", "within 1", _over_events("alpha_recovery_s", max)),
    ("q back on its trend after a fault, longest [s]", "within 0.5", _over_events("q_recovery_s", max)),
)

SCENARIO2_ROWS: tuple[RowDef, ...] = (
    ("SMC+PPC max |e1| [deg]", "< 0.354", _of_run("smc_ppc", "max_abs_e1_deg")),
    ("SMC+PPC max |e2| [m/s]", "<= 0.082", _of_run("smc_ppc", "max_abs_e2")),
    ("SMC+PPC fraction inside +-mu (worse channel)", "1 (alone stays inside)",
     _of_run("smc_ppc", "envelope.e1.plotted", "envelope.e2.plotted")),
    ("SMC fraction inside +-mu (worse channel)", "< 1 (leaves the envelopes)",
     _of_run("smc", "envelope.e1.plotted", "envelope.e2.plotted")),
    ("SMC-RL fraction inside +-mu (worse channel)", "< 1 (leaves the envelopes)",
     _of_run("smc_rl", "envelope.e1.plotted", "envelope.e2.plotted")),
    ("SMC+PPC max alpha [deg]", "3.59 (near 10 s)", _of_run("smc_ppc", "alpha_max_deg")),
    ("SMC+PPC max q [deg/s]", "10.14 (near 10 s)", _of_run("smc_ppc", "q_max_dps")),
    ("SMC+PPC alpha near 60 s, min [deg]", "extreme 1.57 (sign lost)",
     _of_run("smc_ppc", "alpha_range_near_60s_deg.0")),
    ("SMC+PPC alpha near 60 s, max [deg]", "extreme 1.57 (sign lost)",
     _of_run("smc_ppc", "alpha_range_near_60s_deg.1")),
    ("SMC+PPC q near 60 s, min [deg/s]", "extreme 4.14 (sign lost)",
     _of_run("smc_ppc", "q_range_near_60s_dps.0")),
    ("SMC+PPC q near 60 s, max [deg/s]", "extreme 4.14 (sign lost)",
     _of_run("smc_ppc", "q_range_near_60s_dps.1")),
    ("max |e1| SMC-RL / SMC", "< 1 (SMC-RL slightly better)", _ratio("max_abs_e1_deg", "smc_rl", "smc")),
    ("max |e2| SMC-RL / SMC", "< 1 (SMC-RL slightly better)", _ratio("max_abs_e2", "smc_rl", "smc")),
    ("SMC+PPC recovery faster than SMC, least [%]", "65.2 (range 65.2-73.1)", _recovery_gain(min)),
    ("SMC+PPC recovery faster than SMC, most [%]", "73.1 (range 65.2-73.1)", _recovery_gain(max)),
)

_ROWS = {"scenario1": SCENARIO1_ROWS, "scenario2": SCENARIO2_ROWS}
_SCENARIO2_ROLES = ("smc_ppc", "smc", "smc_rl")


def paper_comparison(
    study_kind: Literal["scenario1", "scenario2"],
    runs: Runs,
    *,
    roles: Mapping[str, str] | None = None,
) -> list[dict]:
    """Rows "paper reports vs this study" (paper-model.md section 11).

    Parameters
    ----------
    study_kind : {"scenario1", "scenario2"}
        Scenario 1: one controller over fault cases (every run in ``runs`` counts).
        Scenario 2: the three controllers on case 2, runs named by role
        ``smc_ppc``, ``smc``, ``smc_rl``.
    runs : mapping run name -> metrics dict (from `compute_metrics`)
    roles : mapping role -> run name, optional
        For scenario 2 when the runs are named otherwise.

    Returns
    -------
    list of dict
        ``{"quantity": str, "paper": str, "this_study": float | None}`` per row;
        None where the value is undefined (e.g. a run never recovered).
    """
    if study_kind not in _ROWS:
        raise ValueError(f"study_kind must be one of {sorted(_ROWS)}, got {study_kind!r}")
    if study_kind == "scenario2":
        roles = dict(zip(_SCENARIO2_ROLES, _SCENARIO2_ROLES)) | dict(roles or {})
        missing = [name for role, name in roles.items() if name not in runs]
        if missing:
            raise ValueError(f"scenario2 comparison needs runs {missing} (roles {roles})")
        runs = {role: runs[name] for role, name in roles.items()}
    elif not runs:
        raise ValueError("scenario1 comparison needs at least one run")
    return [{"quantity": q, "paper": p, "this_study": value(runs)} for q, p, value in _ROWS[study_kind]]
