"""Breaches reported honestly (issue 10, part 4): the ``breached`` status, every interval outside
the band in events.json, the summary's notes, the campaign's counts."""

import json
import math
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from mfv_jsb.control import preset
from mfv_jsb.loop.batch import run_batch
from mfv_jsb.loop.simulate import OK, RunSpec, run
from mfv_jsb.mission.faults import paper_case
from mfv_jsb.results.breaches import (BREACHED, band_notes, flown_status, outside_intervals,
                                      plotted_bands)

STRICT_CASE2 = """\
study: {name: sat}
defaults:
  plant: reduced
  controller: smc_ppc
  preset: strict
  envelope: strict
  faults: {case: 2}
  breach_rule: saturate
runs:
  - name: strict
"""


def mfv(*args):
    return subprocess.run([sys.executable, "-m", "mfv_jsb.cli", *args], capture_output=True,
                          text=True, timeout=600)


def strict_case2(plant="reduced", **kw):
    strict = preset("smc_ppc", "strict")
    return RunSpec(name="strict", plant=plant, controller="smc_ppc", params=strict,
                   envelopes=(strict.attitude, strict.velocity), faults=paper_case(2), **kw)


def test_flown_status():
    assert flown_status(OK, (math.nan, math.nan)) == OK
    assert flown_status(OK, (math.nan, 13.6)) == BREACHED
    assert flown_status("funnel_breach", (13.6, math.nan)) == "funnel_breach"   # a stop stays a stop
    assert flown_status("diverged", (1.0, math.nan)) == "diverged"


def test_intervals_known_answer():
    """e1 leaves (-1 mu, 2 mu) twice; e2 leaves at the last sample and never comes back."""
    t = np.arange(10.0)
    mu = np.ones(10)
    e1 = np.array([0, 0, 2.5, 3.0, 0, 0, -1.0, -1.5, 0, 0])    # -1.0 is on the lower bound: outside
    e2 = np.array([0, 0, 0, 0, 0, 0, 0, 0, 0, 5.0])
    s = {"t": t, "e1_deg": e1, "e2": e2, "mu1_deg": mu, "mu2": mu}
    ivs = outside_intervals(s, {"e1": (1.0, 2.0), "e2": (1.0, 2.0)})
    assert [(iv.channel, iv.start, iv.end, iv.worst) for iv in ivs] == [
        ("e1", 2.0, 4.0, 3.0), ("e1", 6.0, 8.0, -1.5), ("e2", 9.0, 9.0, 5.0)]
    assert sum(iv.duration for iv in ivs if iv.channel == "e1") == 4.0
    plotted = outside_intervals(s, plotted_bands(), "plotted")
    assert [(iv.channel, iv.start, iv.end) for iv in plotted] == [
        ("e1", 2.0, 4.0), ("e1", 6.0, 8.0), ("e2", 9.0, 9.0)]
    notes = band_notes("r", OK, s, {"e1": (1.0, 2.0), "e2": (1.0, 2.0)})
    assert any("e1 outside its guaranteed band for 4 s of 9 s (2 interval(s)" in n for n in notes)
    assert not any("breach" in n for n in notes)


@pytest.mark.parametrize("plant", ["reduced", "jsbsim"])
def test_case2_saturate_is_breached_not_ok(plant):
    """The issue's finding: strict envelopes, fault case 2, breach_rule saturate. The velocity
    channel goes open loop at the clamp: V reaches 78 m/s, |e2| 28 m/s (measured 28.02 reduced,
    28.04 JSBSim). It flew 140 s, so it is not a stop, but it is not ok either."""
    r = run(strict_case2(plant, breach_rule="saturate"))
    assert r.status == BREACHED and not r.ok
    assert r.series["t"][-1] == pytest.approx(140.0)
    assert r.series["V"].max() > 75.0 and np.abs(r.series["e2"]).max() > 25.0
    assert "through a funnel breach (e2 from 13." in r.message


def test_stop_rule_stays_the_default():
    r = run(strict_case2())
    assert r.spec.breach_rule == "stop" and r.status == "funnel_breach"


def test_batch_status_agrees_with_the_single_run():
    specs = [strict_case2(breach_rule="saturate", duration_s=30.0), strict_case2(duration_s=30.0),
             replace(strict_case2(duration_s=30.0), params=preset("smc_ppc", "paper-scenario2"),
                     envelopes=(preset("smc_ppc", "paper-scenario2").attitude,
                                preset("smc_ppc", "paper-scenario2").velocity))]
    b = run_batch(specs)
    assert list(b.status) == [run(s).status for s in specs] == [BREACHED, "funnel_breach", OK]
    assert list(b.ok) == [False, False, True]


def test_cli_breached_exit_1_events_and_notes(tmp_path):
    f = tmp_path / "sat.yaml"
    f.write_text(STRICT_CASE2)
    proc = mfv("run", str(f), "--out", str(tmp_path / "out"), "--no-figures")   # the notes, not figures
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "sat/strict [reduced]: breached" in proc.stdout
    d = tmp_path / "out" / "sat"
    assert json.loads((d / "strict" / "metrics.json").read_text())["status"] == BREACHED
    events = json.loads((d / "strict" / "events.json").read_text())
    outside = [e for e in events if e["kind"] == "outside_band"]
    # every interval, not only the first breach: 13.61-15.02 s in the climb, then from 50.44 s
    # (the throttle bias) to the end, worst 28.02 m/s (measured)
    assert len(outside) == 2 and {e["channel"] for e in outside} == {"e2"}
    assert outside[0]["start"] == pytest.approx(13.61) and outside[0]["end"] > outside[0]["start"]
    assert outside[-1]["end"] == pytest.approx(140.0) and outside[-1]["worst"] > 25.0
    assert [e["t"] for e in events] == sorted(e["t"] for e in events)
    summary = (d / "summary.md").read_text()
    assert "Run strict flew through a funnel breach (status breached)" in summary
    assert "Run strict: e2 outside its guaranteed band for 91 s of 140 s" in summary
    assert "Run strict: e2 outside ±mu2 for" in summary
    assert json.loads((d / "summary.json").read_text())["runs"]["strict"]["status"] == BREACHED


def test_summary_notes_name_runs_outside_plotted_band(tmp_path):
    """Scenario 2 style: the baselines leave ±mu1 (measured max |e1| 2.2-2.9 deg against
    mu1_inf = 0.57 deg) but stay inside the guaranteed band; the notes say so, with how long."""
    from mfv_jsb.studies.study import comparison_notes, metrics_of
    ppc = preset("smc_ppc", "paper-scenario2")
    smc = RunSpec(name="smc", plant="reduced", controller="smc", params=preset("smc", "paper-scenario2"),
                  envelopes=(ppc.attitude, ppc.velocity), faults=paper_case(2), duration_s=60.0)
    r = run(smc)
    notes = comparison_notes((r,), {"smc": metrics_of(r)})
    assert any(n.startswith("Run smc: e1 outside ±mu1 for ") for n in notes), notes
    assert not any("guaranteed band for" in n for n in notes)
    assert r.status == OK


def test_campaign_rows_and_compliance_count_breached(tmp_path):
    from mfv_jsb.campaign.runner import Task, fly_task
    from mfv_jsb.campaign.spec import load_campaign
    from mfv_jsb.campaign.summary import render, summarize
    paper_arm = "  - {name: paper, preset: paper-scenario2, envelope: paper-scenario2}\n"
    (tmp_path / "base.yaml").write_text(STRICT_CASE2 + paper_arm)
    (tmp_path / "c.yaml").write_text("campaign: {name: c}\nbase: base.yaml\nsamples: 2\nseed: 1\n"
                                     "dispersions:\n  disturbance.scale: 1.0\n")
    c = load_campaign(tmp_path / "c.yaml")
    rows = fly_task(Task(c, (0, 1)))
    assert sorted(r["status"] for r in rows if r["arm"] == "strict") == [BREACHED, BREACHED]
    assert all(r["status"] == OK for r in rows if r["arm"] == "paper")
    assert all("through a funnel breach" in r["message"] for r in rows if r["arm"] == "strict")
    s = summarize(c, rows)
    strict = s["arms"]["strict"]
    assert strict["statuses"] == {BREACHED: 2}
    assert strict["compliance"]["guaranteed"]["both"]["k"] == 0
    assert strict["compliance"]["guaranteed"]["both"]["n"] == 2       # judged, not left out
    # a channel counts on its own: a run breached by e2 alone still kept (or lost) e1 by its e1
    for band in ("plotted", "guaranteed"):
        for ch in ("e1", "e2"):
            kept = sum(r[f"frac_{band}_{ch}"] == 1.0 for r in rows if r["arm"] == "strict")
            assert strict["compliance"][band][ch]["k"] == kept, (band, ch)
    assert strict["compliance"]["plotted"]["e2"]["k"] == 0             # e2 is the breached channel
    assert strict["percentiles"]["max_abs_e2"]["p100"] > 25.0          # flew: its errors count
    assert s["arms"]["paper"]["compliance"]["guaranteed"]["both"]["k"] == 2
    assert not s["failures"] and len(s["breached"]) == 2
    assert "Runs flown through a funnel breach (status `breached`, not compliant) (2)" in render(s, [])


# ----------------------------------------------------------------------------- judged on the truth
# (issue 21, item 1): the status, the breach rule, events, metrics and notes judge the TRUE errors

#: The issue's case: smc_ppc_ftc strict on the reduced plant, sensors on with only a 0.3 m/s
#: airspeed bias (> mu2_inf = 0.084 m/s); every other channel and stage perfect.
_PERFECT = "{noise_std%s: 0, bias%s: 0, time_constant_s: 0, delay_s: 0, quantum%s: 0}"
BIAS_ONLY = f"""\
study: {{name: bias}}
defaults:
  plant: reduced
  controller: smc_ppc_ftc
  preset: strict
  faults: {{case: 1}}
  time: {{duration_s: 10.0, dt_plant_s: 0.01, dt_control_s: 0.01}}
  breach_rule: RULE
  realism:
    sensors:
      enabled: true
      V: {{noise_std: 0, bias: 0.3, time_constant_s: 0, delay_s: 0, quantum: 0}}
      alpha: {_PERFECT % (("_deg",) * 3)}
      theta: {_PERFECT % (("_deg",) * 3)}
      q: {_PERFECT % (("_dps",) * 3)}
      h: {_PERFECT % (("",) * 3)}
runs:
  - name: biased
"""


def _bias_only(tmp_path, rule):
    from mfv_jsb.studies.scenario import load_study
    f = tmp_path / f"bias-{rule}.yaml"
    f.write_text(BIAS_ONLY.replace("RULE", rule))
    return f, load_study(f).runs[0]


@pytest.mark.parametrize("rule", ["stop", "saturate"])
def test_a_sensor_bias_alone_is_judged_on_the_true_error(tmp_path, rule):
    """The controller holds its MEASURED e2 inside the funnel (its own flags never fire), while
    the true e2 sits 0.3 m/s off, about 3.6 mu2_inf: on main the run was ``ok``. Measured: the
    true e2 leaves the band at 1.64 s (mu2 falls below 0.3 m/s); the controller's flag stays
    down throughout."""
    _, spec = _bias_only(tmp_path, rule)
    r = run(spec)
    assert r.status == ("funnel_breach" if rule == "stop" else BREACHED)
    assert "e2" in r.message and not r.ok
    s = r.series
    assert not s["breached2_est"].any()                 # the controller never saw it
    assert s["breached2"].any() and not s["breached1"].any()
    t_breach = s["t"][np.argmax(s["breached2"] != 0)]
    assert 1.0 < t_breach < 3.0                          # measured 1.64 s
    # the judged flag is the true e2 against the band, the measured e2 is the true + 0.3 m/s
    np.testing.assert_allclose(s["e2_meas"] - s["e2"], 0.3, atol=1e-9)
    inside = np.abs(s["e2"]) < s["mu2"] * (1 - 1e-6)
    np.testing.assert_array_equal(s["breached2"] != 0, ~inside)
    if rule == "stop":
        assert s["t"][-1] == pytest.approx(t_breach)
    else:
        assert s["t"][-1] == pytest.approx(10.0)


def test_cli_bias_only_stop_exits_1_and_says_where_the_controller_disagreed(tmp_path):
    f, _ = _bias_only(tmp_path, "stop")
    proc = mfv("run", str(f), "--out", str(tmp_path / "out"), "--no-figures")
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "bias/biased [reduced]: funnel_breach" in proc.stdout
    d = tmp_path / "out" / "bias"
    m = json.loads((d / "biased" / "metrics.json").read_text())
    assert m["status"] == "funnel_breach"
    assert m["breach_estimate"]["e2"]["missed"] > 0 and m["breach_estimate"]["e1"]["disagree"] == 0
    events = json.loads((d / "biased" / "events.json").read_text())
    assert [e["kind"] for e in events if e["kind"] in ("funnel_breach", "stop")] == ["funnel_breach", "stop"]
    est = [e for e in events if e["kind"] == "estimate"]
    assert est and all(e["channel"] == "e2" and e["band"] == "estimate_missed" for e in est)
    header = (d / "biased" / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert {"breached1_est", "breached2_est", "breached1", "breached2", "e1_meas_deg", "e2_meas"} <= set(header)
    summary = (d / "summary.md").read_text()
    assert "the controller's own flag said inside while the true e2 was outside" in summary


def test_judged_flag_is_the_transform_flag():
    """The judge's band is the one the PPC transform reports on (guaranteed band, breach margin),
    so on the ideal plant a PPC law's own flags are the judged ones bit for bit."""
    from mfv_jsb.control.ppc import BREACH_MARGIN, breached_kernel, transform_kernel
    for e in (0.0, 0.5, 0.999, 1.0 - BREACH_MARGIN, 1.0, -1.9, -2.0, 3.0, math.nan):
        assert breached_kernel(e, 1.0, 2.0, 1.0) == transform_kernel(e, 0.0, 1.0, 0.0, 0.0, 2.0, 1.0)[5]
    assert not breached_kernel(-1.9, 1.0, 2.0, 1.0) and breached_kernel(1.0, 1.0, 2.0, 1.0)


def test_a_baseline_is_judged_too():
    """SMC has no funnel and reports no breach; judged by the strict envelope in fault case 2 it
    leaves it (its errors, not its flags, decide), on the ideal plant."""
    strict = preset("smc_ppc", "strict")
    spec = RunSpec(name="smc", plant="reduced", controller="smc", params=preset("smc", "paper-scenario2"),
                   envelopes=(strict.attitude, strict.velocity), faults=paper_case(2), duration_s=60.0,
                   breach_rule="saturate")
    r = run(spec)
    assert not r.series["breached1_est"].any() and not r.series["breached2_est"].any()
    assert r.status == BREACHED and r.series["breached1"].any()    # measured: e1 leaves first
