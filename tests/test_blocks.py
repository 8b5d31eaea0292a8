"""Blocks and controllers: a layout derived from declarations, a controller in one file
(registered, by entry point or by path), the Python loop equal to the compiled one, and the
docs/examples controller flying beside SMC+PPC on both plants."""

from __future__ import annotations

import math
import sys
import textwrap
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from mfv_jsb.control import preset
from mfv_jsb.control.interface import Controller, check
from mfv_jsb.control.registry import ENTRY_POINT_GROUP, registered, resolve
from mfv_jsb.loop.batch import run_batch
from mfv_jsb.loop.simulate import COLUMNS, RunSpec, layout_of, run
from mfv_jsb.mission.faults import paper_case
from mfv_jsb.studies.scenario import ScenarioError, load_study, parse_study

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "docs" / "examples"
PID = "../docs/examples/pitch_speed_pid.py:PitchSpeedPID"
PPC = preset("smc_ppc", "paper-scenario2")


def pid_spec(**kw) -> RunSpec:
    kw.setdefault("duration_s", 30.0)
    cls = resolve(PID, (str(ROOT / "scenarios"),))
    return RunSpec(name="pid", plant="reduced", controller=PID, params=cls.presets["default"],
                   envelopes=(PPC.attitude, PPC.velocity), faults=paper_case(2),
                   search_path=(str(ROOT / "scenarios"),), **kw)


def test_the_package_controllers_are_registered_with_their_declarations():
    known = registered()
    assert {"smc_ppc", "smc", "smc_rl"} <= set(known)
    d = known["smc_ppc"].describe()
    names = {p["name"]: p for p in d["parameters"]}
    assert {"c1", "k1", "eta1", "attitude.mu_inf", "guidance.k_p"} <= set(names)
    assert all(p["lower"] < p["upper"] for p in d["parameters"])
    assert d["presets"] == sorted(["paper-scenario1", "paper-scenario2", "strict"])
    assert d["outputs"][:2] == ["de_cmd", "throttle_cmd"] and d["compiled"]
    with pytest.raises(KeyError, match="unknown controller 'smcppc'"):
        resolve("smcppc")


def test_layout_is_derived_from_the_blocks():
    """A controller's fields, state and outputs appear in the packed names, the run state and
    the logged columns without anyone writing an index."""
    layout = layout_of(pid_spec())
    assert {"controller.kp1", "controller.ki2", "plant.k_CL", "guidance.k_p"} <= set(layout.param_names)
    assert {"controller.int_e1", "controller.int_e2", "guidance.integral"} <= set(layout.state_names)
    assert layout.column_names[:len(COLUMNS)] == COLUMNS
    # the controller's own outputs, then the judged breach flags (a controller without flags
    # of its own has no *_est columns)
    assert layout.column_names[len(COLUMNS):] == ("int_e1", "int_e2", "breached1", "breached2")
    assert len(set(layout.param_names)) == len(layout.param_names)


def test_a_controller_declaration_is_checked():
    class Broken(Controller):
        name = "broken"
        presets = {"x": 1}
        inputs = ("e1", "nonsense")
        step = staticmethod(lambda *a: (0.0, 0.0))
    with pytest.raises(ValueError, match="unknown input signal"):
        check(Broken)


def test_compiled_and_python_steps_give_the_same_time_series(tmp_path):
    """The example's plain step, compiled by numba, in the compiled loop equals the plain step
    in the Python loop; so does SMC+PPC's kernel called from the Python loop."""
    (tmp_path / "pid_compiled.py").write_text(textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(EXAMPLES)!r})
        from mfv_jsb.jit import kernel
        from pitch_speed_pid import PitchSpeedPID, step

        compiled_step = kernel(step)

        class CompiledPID(PitchSpeedPID):
            kernel = compiled_step
    """))
    spec = replace(pid_spec(), controller="pid_compiled:CompiledPID", search_path=(str(tmp_path),))
    assert resolve(spec.controller, spec.search_path).kernel is not None
    fast, slow = run(spec), run(spec, python=True)
    assert fast.ok and slow.ok
    for c in fast.series:
        np.testing.assert_array_equal(fast.series[c], slow.series[c], err_msg=c)
    ppc = RunSpec(name="p", plant="reduced", controller="smc_ppc", params=PPC,
                  envelopes=(PPC.attitude, PPC.velocity), faults=paper_case(2), duration_s=30.0)
    a, b = run(ppc), run(ppc, python=True)
    for c in COLUMNS:
        np.testing.assert_array_equal(a.series[c], b.series[c], err_msg=c)


def test_the_example_controller_flies_beside_smc_ppc_on_both_plants():
    """scenarios/example-own-controller.yaml: the plain-Python PID holds pitch and speed under
    fault case 2 on both plants (bounds: a few degrees and metres per second, far looser than
    SMC+PPC's funnel, which it does not promise) and logs its integrals as columns."""
    study = load_study(ROOT / "scenarios" / "example-own-controller.yaml")
    assert [s.name for s in study.runs] == ["pid", "smc_ppc"]
    for plant in ("jsbsim", "reduced"):
        res = {s.name: run(replace(s, plant=plant)) for s in study.runs}
        assert all(r.ok for r in res.values()), {k: r.message for k, r in res.items()}
        pid = res["pid"].series
        assert np.max(np.abs(pid["e1_deg"])) < 5.0 and np.max(np.abs(pid["e2"])) < 3.0
        assert np.isfinite(pid["int_e1"]).all() and np.isnan(pid["s1"]).all()
        assert np.max(np.abs(res["smc_ppc"].series["e1_deg"])) < np.max(np.abs(pid["e1_deg"]))


def test_the_example_controller_runs_in_a_batch_beside_compiled_runs():
    """A batch mixing layouts (the Python-path PID and compiled SMC+PPC) gives each run's single result."""
    ppc = RunSpec(name="p", plant="reduced", controller="smc_ppc", params=PPC,
                  envelopes=(PPC.attitude, PPC.velocity), faults=paper_case(2), duration_s=30.0)
    specs = [pid_spec(), ppc]
    b = run_batch(specs, log_every=1)
    for i, s in enumerate(specs):
        r = run(s)
        for c in r.series:
            np.testing.assert_array_equal(b.logs[c][i, :len(r.series[c])], r.series[c], err_msg=c)
    assert np.isnan(b.logs["int_e1"][1]).all()


def test_a_scenario_names_a_controller_by_import_path(tmp_path):
    (tmp_path / "myctl.py").write_text((EXAMPLES / "pitch_speed_pid.py").read_text())
    body = ("study: {name: s}\nruns:\n  - name: a\n    controller: myctl:PitchSpeedPID\n"
            "    envelope: paper-scenario2\n    gains: {kp1: 4.0}\n")
    (tmp_path / "s.yaml").write_text(body)
    study = load_study(tmp_path / "s.yaml")
    assert study.runs[0].params.kp1 == 4.0 and study.runs[0].search_path == (str(tmp_path),)
    bad = body.replace("myctl:PitchSpeedPID", "myctl:Nope")
    with pytest.raises(ScenarioError, match="runs\\[0\\].controller.*cannot import"):
        parse_study(__import__("yaml").safe_load(bad), str(tmp_path / "s.yaml"))


def test_third_party_controllers_register_through_entry_points(tmp_path, monkeypatch):
    pkg = tmp_path / "thirdparty_pid.py"
    pkg.write_text((EXAMPLES / "pitch_speed_pid.py").read_text().replace(
        'name = "pitch_speed_pid"', 'name = "thirdparty_pid"'))
    dist = tmp_path / "thirdparty_pid-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: thirdparty-pid\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text(
        f"[{ENTRY_POINT_GROUP}]\nthirdparty_pid = thirdparty_pid:PitchSpeedPID\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    registered.cache_clear()
    try:
        assert registered()["thirdparty_pid"].__module__ == "thirdparty_pid"
        assert preset("thirdparty_pid", "default").kp1 == 9.0
    finally:
        registered.cache_clear()
        sys.modules.pop("thirdparty_pid", None)


def test_a_controller_reads_applied_inputs_and_limits_and_hedges_the_guidance(tmp_path):
    """What a fault-tolerant controller needs: last step's applied elevator (after faults and
    limits), the limits, its own state, and a hedge the guidance subtracts at the next step."""
    (tmp_path / "hedging.py").write_text(textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(EXAMPLES)!r})
        from pitch_speed_pid import PitchSpeedPID, step

        def hedged(A, p, o, s, so, dt, e1, e1_dot, theta_d_ddot, e2, V_d_dot, f1, g1, f2, g2,
                   de_prev, de_max):
            de, thr, i1, i2 = step(A, p, o, s, so, dt, e1, e1_dot, theta_d_ddot, e2, V_d_dot,
                                   f1, g1, f2, g2)
            return de, thr, i1, i2, 0.01, de_prev, de_max

        class Hedging(PitchSpeedPID):
            name = "hedging"
            inputs = PitchSpeedPID.inputs + ("prev.de", "de_max")
            outputs = PitchSpeedPID.outputs + ("theta_hedge", "seen_de", "seen_de_max")
            step = staticmethod(hedged)
    """))
    base = pid_spec(duration_s=5.0)
    plain = run(base)
    spec = replace(base, controller="hedging:Hedging", search_path=(str(tmp_path),))
    result = run(spec)
    hedged = result.series
    deg = 180.0 / math.pi                                  # the loop's own conversion
    np.testing.assert_array_equal(hedged["seen_de"][1:] * deg, hedged["de_deg"][:-1])
    assert hedged["seen_de"][0] == result.trim.delta_e       # before the first step: the trim
    assert (hedged["seen_de_max"] == spec.limits.de_max_rad).all()
    # One step later the guidance's raw command is 0.01 rad lower: theta_d falls behind.
    assert hedged["theta_d_deg"][1] == plain.series["theta_d_deg"][1]
    assert (hedged["theta_d_deg"][50:150] < plain.series["theta_d_deg"][50:150] - 0.1).all()


def test_the_example_controller_is_a_campaign_arm():
    """scenarios/campaign-own-controller.yaml: one sample, both arms flown, in process."""
    from mfv_jsb.campaign.runner import Task, fly_task
    from mfv_jsb.campaign.spec import load_campaign
    campaign = load_campaign(ROOT / "scenarios" / "campaign-own-controller.yaml")
    rows = fly_task(Task(campaign, (0,), 0))
    assert sorted(r["arm"] for r in rows) == ["pid", "smc_ppc"]
    assert all(r["status"] == "ok" for r in rows), [r["message"] for r in rows]
