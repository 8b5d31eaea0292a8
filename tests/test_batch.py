"""The batched reduced model: the same runs as one at a time, per-run parameters, streamed metrics."""

import math

import numpy as np
import pytest

from mfv_jsb.loop.batch import run_batch
from mfv_jsb.control import preset
from mfv_jsb.mission.faults import ActuatorFault, FaultSet, paper_case
from mfv_jsb.results.metrics import compute_metrics
from mfv_jsb.loop.simulate import COLUMNS, PARAM_NAMES, PARAM_SIZE, RunSpec, run

PPC = preset("smc_ppc", "paper-scenario2")
STRICT = preset("smc_ppc", "strict")
ENV = (PPC.attitude, PPC.velocity)


def spec(controller="smc_ppc", params=PPC, envelopes=ENV, **kw):
    kw.setdefault("duration_s", 40.0)
    return RunSpec(name=controller, plant="reduced", controller=controller, params=params,
                   envelopes=envelopes, **kw)


#: Different controllers, faults, a breach stop, a divergence and a zero-order hold.
SPECS = [
    spec(faults=paper_case(2)),
    spec("smc", preset("smc", "paper-scenario2"), faults=paper_case(3)),
    spec("smc_rl", preset("smc_rl", "paper-scenario2"), faults=paper_case(5)),
    spec(params=STRICT, envelopes=(STRICT.attitude, STRICT.velocity), faults=paper_case(2)),
    spec(faults=FaultSet(elevator=ActuatorFault(lambda_=0.5, t_loe=1.0)), breach_rule="saturate",
         V_min=49.95),
    spec(faults=paper_case(4), dt_plant_s=0.005, dt_control_s=0.02),
]


@pytest.fixture(scope="module")
def batch():
    return run_batch(SPECS, log_every=1, parallel=True)      # the prange loop, whatever the cache


@pytest.fixture(scope="module")
def singles():
    return [run(s) for s in SPECS]


def test_batch_equals_single_runs_bitwise(batch, singles):
    statuses = {r.status for r in singles}
    assert {"ok", "funnel_breach"} <= statuses and len(statuses) >= 3   # the specs cover stops
    for i, r in enumerate(singles):
        assert batch.status[i] == r.status
        assert batch.steps[i] == r.steps
        n = len(r.series["t"])
        for c in COLUMNS:
            np.testing.assert_array_equal(batch.logs[c][i, :n], r.series[c], err_msg=c)
        assert np.isnan(batch.logs["t"][i, n:]).all()
        first = {e.kind: e.t for e in reversed(r.events) if e.kind in ("alpha", "funnel_breach")}
        if "funnel_breach" in first:
            breach = np.nanmin([batch.event_times["breach_e1"][i], batch.event_times["breach_e2"][i]])
            assert breach == first["funnel_breach"]


def test_rows_flown_one_after_another_equal_the_parallel_batch_bitwise(batch):
    rows = run_batch(SPECS, log_every=1, parallel=False)
    assert list(rows.status) == list(batch.status)
    np.testing.assert_array_equal(rows.steps, batch.steps)
    np.testing.assert_array_equal(rows.final, batch.final)
    for name in batch.logs:
        np.testing.assert_array_equal(rows.logs[name], batch.logs[name], err_msg=name)
    for name in batch.metrics:
        np.testing.assert_array_equal(rows.metrics[name], batch.metrics[name], err_msg=name)
    for name in batch.event_times:
        np.testing.assert_array_equal(rows.event_times[name], batch.event_times[name], err_msg=name)


def test_a_small_batch_does_not_wait_for_the_parallel_loop(monkeypatch):
    from mfv_jsb import jit
    from mfv_jsb.loop import batch as B, tier
    from mfv_jsb.loop.compose import loop_module
    from mfv_jsb.loop.simulate import layout_of

    layout = layout_of(SPECS[0])
    big = 400 * 14001                                   # 400 runs of 140 s
    assert not tier.batch_in_parallel(layout, big, 1)   # one thread: nothing to spread
    monkeypatch.setattr(tier, "is_cached", lambda layout, plant: False)
    assert not tier.batch_in_parallel(layout, 3 * 14001, 2) and tier.batch_in_parallel(layout, big, 2)
    monkeypatch.setattr(tier, "is_cached", lambda layout, plant: plant == tier.BATCH)
    assert tier.batch_in_parallel(layout, 3 * 14001, 2)         # compiled before: it is there
    if not jit.ENABLED:
        return
    monkeypatch.setattr(tier, "is_cached", lambda layout, plant: False)
    monkeypatch.setattr(B, "_threads", lambda: 2)
    module, called = loop_module(layout), []
    monkeypatch.setattr(module, "fly_batch", lambda *a: called.append(a))
    small = run_batch([SPECS[0]] * 2)
    assert called == [] and list(small.status) == ["ok", "ok"]  # its rows through fly_reduced
    run_batch([SPECS[0]] * 2, parallel=True)             # the parallel loop, when asked for
    assert len(called) == 1


def test_streamed_metrics_equal_the_metrics_of_the_full_series(batch, singles):
    for i, r in enumerate(singles):
        m = compute_metrics(r.series, status=r.status, bands={"e1": ENV_BANDS(r, 0), "e2": ENV_BANDS(r, 1)},
                            wall_s=0.0)
        b = {k: v[i] for k, v in batch.metrics.items()}
        assert b["samples"] == len(r.series["t"])
        for key in ("max_abs_e1_deg", "max_abs_e2", "de_min_deg", "de_max_deg", "throttle_min",
                    "throttle_max", "alpha_min_deg", "alpha_max_deg", "q_min_dps", "q_max_dps",
                    "max_abs_h_err", "max_abs_h_err_after_70s"):
            if m[key] is None:
                assert math.isnan(b[key]), key
            else:
                assert b[key] == m[key], key
        for key in ("rms_e1_deg", "rms_e2"):
            assert b[key] == pytest.approx(m[key], rel=1e-12), key
        for ch in ("e1", "e2"):
            for band in ("plotted", "guaranteed"):
                assert b[f"frac_{band}_{ch}"] == pytest.approx(m["envelope"][ch][band], abs=1e-15)


def ENV_BANDS(result, i):
    env = result.spec.envelopes[i]
    return env.delta_lo, env.delta_hi


def test_per_run_plant_scales_match_their_single_runs():
    base = spec(faults=paper_case(2))
    k_cl = np.array([1.0, 0.9, 1.1, 1.0])
    k_cm = np.array([1.0, 1.0, 0.8, 1.2])
    together = run_batch([base] * 4, scales={"CL": k_cl, "Cm": k_cm, "CD_de": 1.05}, log_every=50)
    for i in range(4):
        alone = run_batch([base], scales={"CL": k_cl[i], "Cm": k_cm[i], "CD_de": 1.05}, log_every=50)
        for c in COLUMNS:
            np.testing.assert_array_equal(together.logs[c][i], alone.logs[c][0], err_msg=c)
        for k, v in together.metrics.items():
            np.testing.assert_array_equal(v[i], alone.metrics[k][0], err_msg=k)
    # The factors act on the plant: different runs, each starting trimmed on its own plant.
    assert len({float(v) for v in together.metrics["rms_e1_deg"]}) == 4
    assert len({float(v) for v in together.logs["alpha_deg"][:, 0]}) == 4


def test_nominal_scales_and_decimated_logs_match_run():
    s = spec(faults=paper_case(2))
    r = run(s)
    b = run_batch([s, s], scales={"CL": 1.0}, log_every=7)
    for c in COLUMNS:
        np.testing.assert_array_equal(b.logs[c][1], r.series[c][::7])
    assert b.final[0, 0] == r.series["t"][-1]


def test_parameter_layout_names_every_entry():
    assert len(PARAM_NAMES) == PARAM_SIZE == len(set(PARAM_NAMES))
    b = run_batch([spec(duration_s=1.0)], scales={"CL": 0.9})
    assert b.params[0, PARAM_NAMES.index("plant.k_CL")] == 0.9
    assert b.params[0, PARAM_NAMES.index("design.k_CL")] == 1.0


def test_bad_inputs_fail_loudly():
    with pytest.raises(ValueError, match="unknown scale"):
        run_batch([spec(duration_s=1.0)], scales={"CLx": 1.0})
    jsb = RunSpec(name="j", plant="jsbsim", controller="smc_ppc", params=PPC, envelopes=ENV)
    with pytest.raises(ValueError, match="reduced plant only"):
        run_batch([jsb])


def test_decimated_logging_metrics_agree_with_the_batch():
    """With log_every > 1 the streamed metrics and compute_metrics both use the logged steps."""
    from mfv_jsb.loop.batch import run_batch
    from mfv_jsb.control import preset
    from mfv_jsb.mission.faults import paper_case
    from mfv_jsb.loop.simulate import RunSpec, run
    from mfv_jsb.studies.study import metrics_of
    p = preset("smc_ppc", "paper-scenario2")
    spec = RunSpec(name="d", plant="reduced", controller="smc_ppc", params=p,
                   envelopes=(p.attitude, p.velocity), faults=paper_case(2), log_every=7)
    single = metrics_of(run(spec))
    batch = run_batch([spec])
    for key in ("max_abs_e1_deg", "max_abs_e2", "de_max_deg", "throttle_min", "max_abs_h_err"):
        assert batch.metrics[key][0] == single[key], key
    assert batch.metrics["frac_plotted_e2"][0] == pytest.approx(single["envelope"]["e2"]["plotted"], abs=1e-12)


def test_realistic_runs_in_a_batch_equal_their_single_runs():
    """Sensors and wind keep series in the run state's tail: a batch flies each run on all of it."""
    from dataclasses import replace

    from mfv_jsb.realism.config import profile

    real = spec(faults=paper_case(2), duration_s=30.0, realism=profile("realistic"), seed=4)
    specs = [spec(faults=paper_case(2), duration_s=30.0), real, replace(real, seed=5, duration_s=20.0)]
    b = run_batch(specs, log_every=1)
    for i, s in enumerate(specs):
        r = run(s)
        assert b.status[i] == r.status and b.steps[i] == r.steps
        n = len(r.series["t"])
        for c, v in r.series.items():
            np.testing.assert_array_equal(b.logs[c][i, :n], v, err_msg=f"run {i}, {c}")
    assert not np.array_equal(b.logs["V_meas"][1, :2000], b.logs["V_meas"][2, :2000])   # own seeds
