"""The fault-tolerant SMC+PPC (docs/ftc.md): observer, hedge, and the strict funnel in flight."""

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from mfv_jsb.control import preset, smc_ppc, smc_ppc_ftc as ftc
from mfv_jsb.control.common import Subsystems, Tracking
from mfv_jsb.results.metrics import metric_at
from mfv_jsb.studies.scenario import load_study
from mfv_jsb.studies.study import metrics_of
from mfv_jsb.loop.simulate import run

STRICT = preset("smc_ppc_ftc", "strict")
SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def test_strict_preset_is_strict_with_the_table5_envelopes():
    for env, (mu0, mu_inf) in ((STRICT.attitude, (4.58, 0.57)), (STRICT.velocity, (0.5, 0.084))):
        assert (env.mu0, env.mu_inf) == (mu0, mu_inf)
        assert env.delta_lo <= 1.01 and env.delta_hi <= 1.01


@pytest.mark.parametrize("L, dt", [(20.0, 0.01), (5.0, 0.02)])
def test_observer_converges_to_a_constant_disturbance_at_its_designed_rate(L, dt):
    """y' = r + D with r held over each step (so y is exact): D - D_hat[k] = (1 - L dt)^k D
    (F2), i.e. the error decays as exp(-lambda_d t) with lambda_d = -ln(1 - L dt) / dt, which is
    L to first order in L dt (within 12 % for L dt <= 0.2: 22.3 /s for the preset's L = 20)."""
    D, r, y, d_hat = 0.8, -0.3, 50.0, 0.0
    for k in range(1, 200):
        y_next = y + dt * (r + D)
        d_hat = ftc.observer_update(d_hat, L, dt, y_next, y, r, 1.7, 0.0)
        y = y_next
        assert D - d_hat == pytest.approx((1.0 - L * dt) ** k * D, rel=1e-9, abs=1e-12)
    lam_d = -math.log(1.0 - L * dt) / dt
    assert (1.0 - L * dt) ** 50 == pytest.approx(math.exp(-lam_d * 50 * dt), rel=1e-9)
    assert L <= lam_d <= 1.12 * L


def test_observer_at_a_limit_keeps_only_updates_that_move_the_command_back():
    """F3: the command moves by -dD_hat/g. At the upper limit (g > 0) an increase of D_hat lowers
    the command and is kept, a decrease would wind it up and is dropped; mirror at the lower."""
    up = ftc.observer_update(0.0, 20.0, 0.01, 1.0 + 0.01 * 2.0, 1.0, 0.0, 1.7, 1.0)
    assert up == pytest.approx(0.2 * 2.0)                               # kept
    assert ftc.observer_update(0.0, 20.0, 0.01, 1.0 - 0.02, 1.0, 0.0, 1.7, 1.0) == 0.0  # dropped
    assert ftc.observer_update(0.0, 20.0, 0.01, 1.0 - 0.02, 1.0, 0.0, 1.7, -1.0) < 0.0   # kept
    # negative g (elevator): the signs flip
    assert ftc.observer_update(0.0, 20.0, 0.01, 1.0 + 0.02, 1.0, 0.0, -7.0, 1.0) == 0.0


def test_hedge_takes_the_missing_climb_rate_and_gives_back_what_the_headroom_affords():
    V, g2, dt, gain, release = 50.0, 1.7, 0.01, 2.0, 1.0
    k = V * g2 / 9.8
    x = ftc.hedge_update(0.0, gain, release, dt, V, g2, 1.05, 0.05, 0.95)   # 0.1 too much
    assert x == pytest.approx(dt * gain * k * 0.1)
    back = ftc.hedge_update(1.0, gain, release, dt, V, g2, 0.93, 0.05, 0.95)  # 0.02 headroom
    assert back == pytest.approx(1.0 - dt * k * 0.02)
    capped = ftc.hedge_update(1.0, gain, release, dt, V, g2, 0.3, 0.05, 0.95)
    assert capped == pytest.approx(1.0 - dt * release)
    assert ftc.hedge_update(0.001, gain, release, dt, V, g2, 0.3, 0.05, 0.95) == 0.0  # no sign change
    assert ftc.hedge_update(0.0, gain, release, dt, V, g2, 0.5, 0.05, 0.95) == 0.0    # in the band
    low = ftc.hedge_update(0.0, gain, release, dt, V, g2, 0.0, 0.05, 0.95)            # mirror
    assert low == pytest.approx(-dt * gain * k * 0.05)
    assert ftc.hedge_excess(1.05, 0.05, 0.95) == pytest.approx(0.1)
    assert ftc.hedge_excess(0.5, 0.05, 0.95) == 0.0


def test_the_law_cancels_an_estimated_constant_disturbance():
    """Closing the velocity channel on y' = f2 + g2 u + D with a throttle offset (bias) between
    command and plant: the estimate converges and the command becomes smc_ppc's command for the
    drift f2 + D minus the offset; the hedge stays at 0 while the throttle has headroom."""
    s = ftc.initial_state()
    f2, g2, D, bias, dt = -1.0, 1.7, 0.4, 0.2, 0.01
    f1, g1 = 0.5, -7.0
    V, q = 50.0, 0.0
    for k in range(300):
        tr = Tracking(10.0 + k * dt, 0.0, 0.0, 0.0, V - 50.0, 0.0)
        sub = Subsystems(f1, g1, f2, g2)
        applied = (0.0, 0.0) if k == 0 else (cmd.delta_e, cmd.throttle + bias)
        cmd = ftc.control(STRICT, tr, sub, s, q=q, V=V, applied=applied, dt=dt)
        V += dt * (f2 + g2 * (cmd.throttle + bias) + D)   # exact for the held input
        q += dt * (f1 + g1 * cmd.delta_e)
    assert s[ftc.D2_HAT] == pytest.approx(D + g2 * bias, rel=1e-6)
    assert s[ftc.PHI_T] == pytest.approx(bias)
    assert s[ftc.X_H] == 0.0
    ref = smc_ppc.control(STRICT.law, tr, Subsystems(f1 + s[ftc.D1_HAT], g1, f2 + s[ftc.D2_HAT], g2))
    assert cmd.throttle == pytest.approx(ref.throttle)
    assert abs(V - 50.0) < 1e-3 * STRICT.velocity.mu_inf


def test_throttle_offset_at_the_upper_limit_is_a_bound():
    """F9: at the upper limit only u_max - v <= phi is known; the held estimate moves onto it."""
    s = ftc.initial_state()
    tr, sub = Tracking(5.0, 0.0, 0.0, 0.0, 0.0, 0.0), Subsystems(0.0, -7.0, 0.0, 1.7)
    ftc.control(STRICT, tr, sub, s, q=0.0, V=50.0, applied=(0.0, 0.6))
    v_prev = s[ftc.THR_PREV]
    ftc.control(STRICT, tr, sub, s, q=0.0, V=50.0, applied=(0.0, 1.0))
    assert s[ftc.PHI_T] == pytest.approx(1.0 - v_prev)
    assert s[ftc.X_H] > 0.0 or v_prev + s[ftc.PHI_T] <= 1.0 - STRICT.throttle_margin


@pytest.fixture(scope="module")
def strict_reduced():
    study = load_study(SCENARIOS / "strict-ftc.yaml", plant_override="reduced")
    return [run(spec) for spec in study.runs]


def test_strict_ftc_holds_the_funnel_in_all_five_table4_cases_on_the_reduced_plant(strict_reduced):
    """The shipped scenario (breach_rule stop) flown on the reduced plant: status ok and e1, e2
    inside +-mu(t) at every logged step, in each Table 4 case."""
    assert [r.spec.name for r in strict_reduced] == [f"case{n}" for n in range(1, 6)]
    for r in strict_reduced:
        assert r.spec.controller == "smc_ppc_ftc" and r.spec.params == STRICT
        m = metrics_of(r)
        assert r.status == "ok", (r.spec.name, r.message)
        assert metric_at(m, "envelope.e1.plotted") == 1.0, r.spec.name
        assert metric_at(m, "envelope.e2.plotted") == 1.0, r.spec.name
        assert np.all(np.abs(r.series["e2"]) <= r.series["mu2"])


def test_the_paper_law_with_the_strict_funnel_breaches_where_the_ftc_law_holds(strict_reduced):
    """The finding of issue 13: smc_ppc strict leaves the speed funnel at the climb's start."""
    spec = strict_reduced[1].spec
    p = preset("smc_ppc", "strict")
    r = run(replace(spec, controller="smc_ppc", params=p, envelopes=(p.attitude, p.velocity)))
    assert r.status == "funnel_breach"
    assert 12.0 < r.series["t"][-1] < 15.0


def test_declared_on_the_blocks_interface_with_its_state_and_hedge_output():
    """Registered and listed with its parameters; reads the applied inputs and the limits, keeps
    the 16 floats of STATE_FIELDS per run, and writes the altitude hedge the guidance flies."""
    from mfv_jsb.control.registry import resolve

    cls = resolve("smc_ppc_ftc")
    d = cls.describe()
    assert d["compiled"] and d["presets"] == ["strict", "strict-realistic"]
    assert d["state"] == list(ftc.STATE_FIELDS) and len(d["state"]) == 16
    assert {"prev.de", "prev.throttle", "de_min", "throttle_max", "q", "V", "dt"} <= set(d["inputs"])
    assert d["outputs"][-1] == "h_hedge"
    names = [p["name"] for p in d["parameters"]]
    assert {"L1", "L2", "hedge_gain", "hedge_lead", "throttle_margin", "hedge_release"} <= set(names)
    assert cls.pack(STRICT) == ftc.pack(STRICT)


def test_the_guidance_flies_the_hedged_altitude_command_one_step_late(tmp_path):
    """F8 through the loop: a controller writing h_hedge = 2 m makes the guidance fly h_d - 2 m
    from the next step on: theta_d equal at steps 0-1, then lower by exactly the command
    filter's input gain x k_p x 2 m at step 2 (Eq. 16 is linear in h_d)."""
    import textwrap

    from mfv_jsb.control import guidance as guidance_mod
    from mfv_jsb.control.registry import resolve
    from mfv_jsb.loop.simulate import RunSpec

    examples = Path(__file__).resolve().parents[1] / "docs" / "examples"
    (tmp_path / "althedge.py").write_text(textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(examples)!r})
        from pitch_speed_pid import PitchSpeedPID
        step = PitchSpeedPID.step      # the packed form the loop derives from the named one

        def hedged(*args):
            return (*step(*args), 2.0)

        class AltHedge(PitchSpeedPID):
            name = "althedge"
            outputs = PitchSpeedPID.outputs + ("h_hedge",)
            step = staticmethod(hedged)
    """))
    pid = "../docs/examples/pitch_speed_pid.py:PitchSpeedPID"
    folder = (str(SCENARIOS),)
    base = RunSpec(name="pid", plant="reduced", controller=pid,
                   params=resolve(pid, folder).presets["default"],
                   envelopes=(STRICT.attitude, STRICT.velocity), search_path=folder, duration_s=5.0)
    plain = run(base)
    hedged = run(replace(base, controller="althedge:AltHedge", search_path=(str(tmp_path),)))
    a, b = plain.series["theta_d_deg"], hedged.series["theta_d_deg"]
    assert a[0] == b[0] and a[1] == b[1]
    p = guidance_mod.pack(base.params.guidance, base.dt_control_s)
    expected = math.degrees(p[guidance_mod.G1] * p[guidance_mod.K_P] * 2.0)
    assert a[2] - b[2] == pytest.approx(expected, rel=1e-6)
    assert (b[3:20] < a[3:20]).all()    # until the vehicle descends towards the lower command
    np.testing.assert_array_equal(plain.series["h_d"], hedged.series["h_d"])  # logged: the reference


def test_shipped_ftc_tuning_file_validates_and_a_tiny_budget_runs(tmp_path):
    """scenarios/tune-smc-ppc-ftc-strict.yaml (issue 14's second file) validates; one generation
    of two candidates on one training sample (and one held-out sample, no JSBSim) completes and
    keeps the strict preset's compliance as its baseline."""
    from mfv_jsb.studies.tune import tune
    from mfv_jsb.studies.tune_spec import load_tuning

    tuning = load_tuning(SCENARIOS / "tune-smc-ppc-ftc-strict.yaml")
    assert tuning.controller == "smc_ppc_ftc" and tuning.preset == "strict"
    assert tuning.start == STRICT
    assert [r.name for r in tuning.runs] == [f"case{i}" for i in range(1, 6)]
    tiny = replace(tuning, optimizer=replace(tuning.optimizer, population=2),
                   training=replace(tuning.training, samples=1),
                   validation=replace(tuning.validation, samples=1), jsbsim_samples=0)
    out = tune(tiny, tmp_path, generations=1, workers=1)
    assert out.state.generation == 1
    assert out.state.baseline["gains"]["L2"] == STRICT.L2
    assert out.state.best["objective"] <= out.state.baseline["objective"]
    assert (out.tune_dir / "tuned.yaml").is_file()


def test_the_study_notes_say_which_controller_kept_which_band():
    """Issue 13 item 5: strict-ftc-case2 (the four controllers, strict envelopes, case 2) on the
    reduced plant: the notes list the bands each run kept at every step, and the paper's
    ordering is checked on its three controllers only."""
    from mfv_jsb.studies.study import comparison_notes

    results = tuple(run(s) for s in load_study(SCENARIOS / "strict-ftc-case2.yaml",
                                               plant_override="reduced").runs)
    notes = comparison_notes(results, {r.spec.name: metrics_of(r) for r in results})
    kept = next(n for n in notes if n.startswith("Bands kept at every logged step: "))
    assert "smc_ppc_ftc (smc_ppc_ftc): ±mu1, ±mu2, guaranteed e1, guaranteed e2" in kept
    # Table 5 SMC+PPC (delta ~ 100) leaves ±mu2 but not its wide guaranteed band; the baselines
    # leave ±mu1 (and, having no delta of their own, the strict guaranteed band of e1).
    assert "smc_ppc (smc_ppc): ±mu1, guaranteed e1, guaranteed e2;" in kept
    assert "smc (smc): ±mu2, guaranteed e2;" in kept
    assert any("smc_ppc_ftc left out" in n for n in notes)
    orderings = [n for n in notes if n.startswith("Ordering by")]
    assert len(orderings) == 2 and not any("smc_ppc_ftc" in n for n in orderings)


def test_realistic_strict_file_and_a_short_realistic_flight():
    """scenarios/strict-ftc-realistic.yaml: the strict band (never widened), profile realistic,
    truth judged. 20 s of case 1 on the reduced plant: strict-realistic keeps the true e1 inside
    +-mu1 at every step, while the ideal-plant preset strict leaves the alpha tables (an elevator
    limit cycle through the servo lag); the true e2 is outside +-mu2 most of the time with
    either (turbulence and the airspeed bias are many times mu2_inf: docs/ftc.md section 6)."""
    study = load_study(SCENARIOS / "strict-ftc-realistic.yaml", plant_override="reduced")
    assert [r.name for r in study.runs] == [f"case{n}" for n in range(1, 6)] + ["case4-ideal-preset"]
    for spec in study.runs:
        assert spec.realism.profile == "realistic" and spec.breach_rule == "saturate"
        for env, strict_env in zip(spec.envelopes, (STRICT.attitude, STRICT.velocity)):
            assert env == strict_env
    realistic = replace(study.runs[0], duration_s=20.0)
    ideal_preset = replace(realistic, params=STRICT)
    assert realistic.params == preset("smc_ppc_ftc", "strict-realistic") != STRICT
    r, r_ideal = run(realistic), run(ideal_preset)
    S = r.series
    assert r.status in ("ok", "breached") and S["t"][-1] == pytest.approx(20.0)
    assert np.all(np.abs(S["e1_deg"]) <= S["mu1_deg"])
    assert np.mean(np.abs(S["e2"]) <= S["mu2"]) < 0.5
    assert r_ideal.status == "alpha_out_of_range" and r_ideal.series["t"][-1] < 5.0


def test_extended_state_observer_tends_to_the_ndo_and_filters_noise():
    """F10: with Lf dt = 1 the ESO's D_hat step is the NDO's (F2); with Lf = 4 L its output
    estimate carries much less of a white measurement noise than the raw measurement."""
    L, dt, r, y_prev, y = 20.0, 0.01, -0.3, 50.0, 50.012
    _, d = ftc.eso_update(y_prev, 0.1, L, 1.0 / dt, dt, y, r, 1.7, 0.0)
    assert d == pytest.approx(ftc.observer_update(0.1, L, dt, y, y_prev, r, 1.7, 0.0), rel=1e-12)
    rng = np.random.default_rng(0)
    y_hat, d_hat, est = 0.0, 0.0, []
    for n in 0.2 * rng.standard_normal(20000):
        y_hat, d_hat = ftc.eso_update(y_hat, d_hat, 2.0, 8.0, dt, n, 0.0, 1.7, 0.0)
        est.append(y_hat)
    assert np.std(est[2000:]) < 0.25 * 0.2
