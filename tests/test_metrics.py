import json
import math

import numpy as np
import pytest

from mfv_jsb.mission.faults import fault_events, paper_case
from mfv_jsb.results.metrics import (
    trend_response,
    SCENARIO1_ROWS,
    SCENARIO2_ROWS,
    compute_metrics,
    envelope_fractions,
    paper_comparison,
    recovery_after,
)

KEYS = {
    "status", "max_abs_e1_deg", "max_abs_e2", "rms_e1_deg", "rms_e2", "envelope", "de_min_deg", "de_max_deg",
    "throttle_min", "throttle_max", "alpha_min_deg", "alpha_max_deg", "q_min_dps", "q_max_dps", "max_abs_h_err",
    "max_abs_h_err_after_70s", "alpha_range_near_60s_deg", "q_range_near_60s_dps", "recovery",
    "steps", "wall_s",
}
BANDS = {"e1": (100.0, 99.95), "e2": (100.0, 100.1)}
DT = 0.01


def make_series(n=14001, **over):
    t = np.arange(n) * DT
    s = {name: np.zeros(n) for name in (
        "V", "alpha_deg", "theta_deg", "q_dps", "xi", "theta_d_deg", "e1_deg", "e2",
        "s1", "s2", "de_cmd_deg", "de_deg", "throttle_cmd", "throttle")}
    s.update(t=t, h=np.full(n, 3000.0), h_d=np.full(n, 3000.0), V_d=np.full(n, 50.0),
             mu1_deg=np.ones(n), mu2=np.full(n, 0.1))
    for k, f in over.items():
        s[k] = f(t) if callable(f) else f
    return s


def run(series, **kw):
    kw.setdefault("status", "ok")
    kw.setdefault("bands", BANDS)
    kw.setdefault("wall_s", 1.5)
    return compute_metrics(series, **kw)


def test_keys_exact_and_json_serialisable():
    m = run(make_series(), events=fault_events(paper_case(2)))
    assert set(m) == KEYS
    assert set(m["envelope"]) == {"e1", "e2"}
    assert set(m["envelope"]["e1"]) == {"plotted", "guaranteed"}
    assert m["steps"] == 14000 and m["wall_s"] == 1.5 and m["status"] == "ok"
    assert len(m["recovery"]) == 3
    text = json.dumps(m, allow_nan=False)
    assert json.loads(text) == m


def test_sine_error_max_and_rms():
    # 0.4 sin(2 pi t / 10) over 14 whole periods (140 s): max 0.4, RMS 0.4/sqrt(2)
    m = run(make_series(e1_deg=lambda t: 0.4 * np.sin(2 * np.pi * t / 10.0),
                        e2=lambda t: 0.08 * np.cos(2 * np.pi * t / 7.0)))
    assert m["max_abs_e1_deg"] == pytest.approx(0.4, rel=1e-6)
    assert m["rms_e1_deg"] == pytest.approx(0.4 / math.sqrt(2), rel=1e-3)
    assert m["max_abs_e2"] == pytest.approx(0.08)
    assert m["rms_e2"] == pytest.approx(0.08 / math.sqrt(2), rel=1e-3)
    assert m["envelope"]["e1"] == {"plotted": 1.0, "guaranteed": 1.0}


def test_envelope_fraction_known():
    # e1 = 2 (outside +-1 but inside the +-100 band) for t in [20, 48): 2800 of 14001 samples
    n = 14001
    e1 = make_series()["t"]
    e1 = np.where((e1 >= 20.0 - 1e-9) & (e1 < 48.0 - 1e-9), 2.0, 0.0)
    # e2 = -20 (outside the guaranteed band -100 * 0.1 = -10) for 700 samples
    e2 = np.zeros(n)
    e2[100:800] = -20.0
    m = run(make_series(e1_deg=e1, e2=e2))
    assert m["envelope"]["e1"]["plotted"] == pytest.approx(1 - 2800 / n)
    assert m["envelope"]["e1"]["guaranteed"] == 1.0
    assert m["envelope"]["e2"]["plotted"] == pytest.approx(1 - 700 / n)
    assert m["envelope"]["e2"]["guaranteed"] == pytest.approx(1 - 700 / n)


def test_guaranteed_band_is_asymmetric_and_open():
    mu = np.ones(4)
    e = np.array([-2.0, 1.0, 1.5, -1.0])  # delta_lo = 2 (open bound at -2), delta_hi = 1.5 (open at 1.5)
    assert envelope_fractions(e, mu, 2.0, 1.5) == {"plotted": 0.5, "guaranteed": 0.5}
    assert envelope_fractions(np.array([np.nan]), np.ones(1), 1.0, 1.0) == {"plotted": 0.0, "guaranteed": 0.0}


def test_extremes_and_altitude_errors():
    m = run(make_series(
        de_deg=lambda t: -3.0 + np.sin(t),
        throttle=lambda t: 0.5 + 0.25 * np.cos(t),
        alpha_deg=lambda t: 2.0 + 1.5 * np.sin(t),
        q_dps=lambda t: np.where(t < 50, 4.0 * np.sin(t), 0.0),
        h=lambda t: 3000.0 + np.where(t < 70.0, 5.0, 0.5) * np.sin(t),
    ))
    assert m["de_min_deg"] == pytest.approx(-4.0, abs=1e-4) and m["de_max_deg"] == pytest.approx(-2.0, abs=1e-4)
    assert m["throttle_min"] == pytest.approx(0.25, abs=1e-5) and m["throttle_max"] == pytest.approx(0.75)
    assert m["alpha_min_deg"] == pytest.approx(0.5, abs=1e-4) and m["alpha_max_deg"] == pytest.approx(3.5, abs=1e-4)
    assert m["q_min_dps"] == pytest.approx(-4.0, abs=1e-3) and m["q_max_dps"] == pytest.approx(4.0, abs=1e-3)
    assert m["max_abs_h_err"] == pytest.approx(5.0, abs=1e-3)
    assert m["max_abs_h_err_after_70s"] == pytest.approx(0.5, abs=1e-4)


def test_short_run_and_nan_tail():
    s = make_series(n=3001, e1_deg=lambda t: 0.1 * t)
    s["e1_deg"][-1] = np.nan
    m = run(s, status="diverged", steps=3000)
    assert m["max_abs_h_err_after_70s"] is None
    assert m["max_abs_e1_deg"] == pytest.approx(0.1 * 29.99)
    assert m["envelope"]["e1"]["plotted"] < 1.0
    assert m["status"] == "diverged"
    json.dumps(m, allow_nan=False)


def test_recovery_step_and_decay():
    # fault at 30 s: e1 jumps to 0.5 deg then decays with tau = 1 s; mu1 = 1 deg, pre-level 0.
    # tolerance 0.05 * mu1 = 0.05 deg -> recovery at tau ln(0.5/0.05) = 2.3026 s
    tau = 1.0
    e1 = lambda t: np.where(t >= 30.0, 0.5 * np.exp(-(t - 30.0) / tau), 0.0)
    m = run(make_series(e1_deg=e1), events=[(30.0, "elevator", "loss of effectiveness", "x")])
    (r,) = m["recovery"]
    assert r["recovery_s"] == pytest.approx(tau * math.log(10.0), abs=DT)
    assert r["peak_abs_e1_deg"] == pytest.approx(0.5)
    assert r["t"] == 30.0 and r["actuator"] == "elevator"


def test_recovery_relative_to_pre_event_level_and_other_channel():
    # steady e1 = 0.3 deg before and after: the fault only matters through e2
    e2 = lambda t: np.where(t >= 50.0, 0.05 * np.exp(-(t - 50.0) / 2.0), 0.0)
    m = run(make_series(e1_deg=np.full(14001, 0.3), e2=e2), events=[(50.0, "throttle", "time-varying bias", "x")])
    # tolerance on e2: 0.05 * 0.1 = 0.005 -> 2 ln(10)
    assert m["recovery"][0]["recovery_s"] == pytest.approx(2.0 * math.log(10.0), abs=DT)


def test_recovery_zero_and_never():
    t = np.arange(0, 100.0, DT)
    mu = np.ones_like(t)
    zero = np.zeros_like(t)
    assert recovery_after(t, [zero], [mu], 30.0) == 0.0
    ramp = np.where(t > 30.0, 0.01 * (t - 30.0), 0.0)  # drifts away for good
    assert recovery_after(t, [ramp], [mu], 30.0) is None
    # recovers only after the next event: None for the first window
    late = np.where((t >= 30.0) & (t < 60.0), 0.5, 0.0)
    assert recovery_after(t, [late], [mu], 30.0, 50.0) is None
    assert recovery_after(t, [late], [mu], 30.0) == pytest.approx(30.0, abs=DT)


def test_recovery_windows_end_at_next_event():
    # two excursions; each event's recovery is measured in its own window
    e1 = lambda t: (np.where(t >= 30.0, np.exp(-(t - 30.0)), 0.0) + np.where(t >= 50.0, np.exp(-(t - 50.0) / 2), 0.0))
    ev = fault_events(paper_case(2))  # 30 elevator LOE, 50 elevator bias, 50 throttle bias
    m = run(make_series(e1_deg=e1), events=list(reversed(ev)))
    assert [r["t"] for r in m["recovery"]] == [30.0, 50.0, 50.0]
    rec = [r["recovery_s"] for r in m["recovery"]]
    assert rec[0] == pytest.approx(math.log(1 / 0.05), abs=DT)
    # second: pre-level ~exp(-15) ~ 0, tolerance 0.05 -> 2 ln(20)
    assert rec[1] == rec[2] == pytest.approx(2 * math.log(1 / 0.05), abs=2 * DT)


@pytest.mark.parametrize(
    "kw, match",
    [(dict(bands={"e1": (1.0, 1.0)}), "e2"), (dict(bands={"e1": (1, 1), "e2": (0.0, 1.0)}), "e2")],
)
def test_bad_inputs(kw, match):
    with pytest.raises(ValueError, match=match):
        run(make_series(), **kw)
    s = make_series()
    del s["mu2"]
    with pytest.raises(ValueError, match="mu2"):
        run(s)


def _metrics(e1_max, e2_max, inside=1.0, rec=(2.0, 1.0)):
    return {
        "max_abs_e1_deg": e1_max, "max_abs_e2": e2_max,
        "envelope": {"e1": {"plotted": inside, "guaranteed": 1.0}, "e2": {"plotted": 1.0, "guaranteed": 1.0}},
        "de_min_deg": -12.0, "de_max_deg": 3.0, "throttle_min": 0.3, "throttle_max": 0.9,
        "alpha_max_deg": 3.2, "q_max_dps": 9.0,
        "alpha_range_near_60s_deg": [0.4, 1.6], "q_range_near_60s_dps": [-4.0, 1.0],
        "recovery": [{"recovery_s": r, "peak_abs_e1_deg": 0.2, "theta_d_adapt_s": 0.3,
                      "alpha_recovery_s": 0.9, "q_recovery_s": 0.4} for r in rec],
    }


def test_paper_comparison_scenario1():
    runs = {f"case{i}": _metrics(0.1 * i, 0.01 * i) for i in range(1, 6)}
    runs["case5"]["recovery"][0]["recovery_s"] = 3.5
    rows = paper_comparison("scenario1", runs)
    assert [r["quantity"] for r in rows] == [q for q, _, _ in SCENARIO1_ROWS]
    by = {r["quantity"]: r["this_study"] for r in rows}
    assert by["max |e1| over cases [deg]"] == pytest.approx(0.5)
    assert by["max |e2| over cases [m/s]"] == pytest.approx(0.05)
    assert by["longest recovery after a fault [s]"] == 3.5
    assert rows[0]["paper"] == "< 0.44"
    json.dumps(rows, allow_nan=False)
    assert by["theta_d leaves its trend after a fault, latest [s]"] == 0.3
    runs["case3"]["recovery"][1]["recovery_s"] = None  # never recovered -> undefined
    by = {r["quantity"]: r["this_study"] for r in paper_comparison("scenario1", runs)}
    assert by["longest recovery after a fault [s]"] is None


def test_paper_comparison_scenario2_roles_and_gain():
    runs = {
        "ppc": _metrics(0.3, 0.08, rec=(0.6, 1.0)),
        "smc": _metrics(0.8, 0.2, inside=0.7, rec=(2.0, 3.0)),
        "smc_rl": _metrics(0.6, 0.2, inside=0.8, rec=(1.5, 2.0)),
    }
    rows = paper_comparison("scenario2", runs, roles={"smc_ppc": "ppc"})
    assert len(rows) == len(SCENARIO2_ROWS)
    by = {r["quantity"]: r["this_study"] for r in rows}
    assert by["SMC+PPC max |e1| [deg]"] == 0.3
    assert by["SMC fraction inside +-mu (worse channel)"] == 0.7
    assert by["max |e1| SMC-RL / SMC"] == pytest.approx(0.75)
    assert by["SMC+PPC q near 60 s, min [deg/s]"] == -4.0
    assert by["SMC+PPC alpha near 60 s, max [deg]"] == 1.6
    assert by["SMC+PPC recovery faster than SMC, least [%]"] == pytest.approx(100 * (1 - 1.0 / 3.0))
    assert by["SMC+PPC recovery faster than SMC, most [%]"] == pytest.approx(100 * (1 - 0.6 / 2.0))
    with pytest.raises(ValueError, match="smc_ppc"):
        paper_comparison("scenario2", runs)
    with pytest.raises(ValueError, match="study_kind"):
        paper_comparison("scenario3", runs)


def test_trend_response_known_answer():
    # A ramp with a bump of 0.2 between 30.5 s and 31.2 s after an event at 30 s.
    t = np.arange(0.0, 60.0, DT)
    x = 0.1 * t + np.where((t >= 30.5) & (t < 31.2), 0.2, 0.0)
    left, back = trend_response(t, x, 30.0, 0.05)
    assert left == pytest.approx(0.5, abs=DT)
    assert back == pytest.approx(1.2, abs=DT)
    assert trend_response(t, 0.1 * t, 30.0, 0.05) == (None, 0.0)      # never leaves its trend
    stuck = 0.1 * t + np.where(t >= 30.5, 0.2, 0.0)
    assert trend_response(t, stuck, 30.0, 0.05)[1] is None             # not back in the window
