"""docs/examples/lqr_schedule.py (issue 24, item 2): an LQR designed with python-control on the
reduced model's linearisations, gain-scheduled over xi, flown beside SMC+PPC on both plants under
the paper's Scenario 2 faults (scenarios/example-lqr.yaml)."""

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

control = pytest.importorskip("control")

from mfv_jsb.loop.simulate import run            # noqa: E402 - after the skip
from mfv_jsb.studies.scenario import load_study  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "example-lqr.yaml"


@pytest.fixture(scope="module")
def study():
    return load_study(SCENARIO)


def _example(study):
    from mfv_jsb.loop.simulate import controller_of
    return controller_of(study.runs[0])


def test_the_design_stabilises_every_scheduling_point(study):
    """Each point's closed loop (augmented with the two integrators) has every pole in the left
    half-plane, and the packed schedule is the designs' gains and trims, in order."""
    cls = _example(study)
    mod = sys.modules[cls.__module__]          # a controller file: its own module (control.plugins)
    weights = study.runs[0].params
    packed = cls.pack(weights)
    assert len(packed) == len(cls.fields) == len(mod.XI_POINTS) * (2 * 6 + 3)
    for k, xi in enumerate(mod.XI_POINTS):
        K, trim = mod.design(weights, xi)
        lin = mod.mfv_jsb.linearize("reduced", V=mod.V_DESIGN, h=mod.H_DESIGN, xi=xi)
        A = np.zeros((6, 6))
        A[:4, :4], A[4, 2], A[5, 0] = lin.A[:4, :4], 1.0, 1.0
        B = np.vstack([lin.B[:4], np.zeros((2, 2))])
        assert (np.linalg.eigvals(A - B @ K).real < 0.0).all(), xi
        np.testing.assert_array_equal(packed[12 * k:12 * (k + 1)], K.ravel())
        assert packed[12 * len(mod.XI_POINTS) + 3 * k:][:3] == trim


def test_it_flies_beside_smc_ppc_on_both_plants_and_stays_on_its_references(study):
    """Under fault case 2 (LOE at 30 s, biases at 50 s) and the paper's disturbance, over the
    morphing 10-60 s, on both plants: the flight is whole, and the LQR keeps |e1| < 0.5 deg,
    |e2| < 1 m/s and |h - h_d| < 15 m at every step [bounds: about twice what it flies, 0.22 deg,
    0.55 m/s, 8.3 m; it promises no funnel]. The plants agree on its flight to 0.1 deg of pitch."""
    assert [r.name for r in study.runs] == ["lqr", "smc_ppc"]
    flown = {}
    for plant in ("jsbsim", "reduced"):
        res = {s.name: run(replace(s, plant=plant)) for s in study.runs}
        assert all(r.ok for r in res.values()), {k: r.message for k, r in res.items()}
        x = res["lqr"].series
        assert len(x["t"]) == 14001 and x["t"][-1] == 140.0
        assert np.max(np.abs(x["e1_deg"])) < 0.5 and np.max(np.abs(x["e2"])) < 1.0
        assert np.max(np.abs(x["h"] - x["h_d"])) < 15.0
        assert np.isnan(x["s1"]).all() and np.isfinite(x["int_e1"]).all()
        assert {e.kind for e in res["lqr"].events} >= {"fault"}
        flown[plant] = x
    assert np.max(np.abs(flown["jsbsim"]["theta_deg"] - flown["reduced"]["theta_deg"])) < 0.1
