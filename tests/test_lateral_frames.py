"""The Navion's lateral-directional data in Nelson's frames (aero/mfv/stability-axes-on = 1):
stability-axis moments on stability-axis rates, a body side force that is exactly Nelson's, lift
and drag untouched (the default every run flies); 0, `lateral_frames: legacy`, is the earlier
application, bit for bit."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from mfv_jsb.plants.jsbsim import JSBSimPlant, trim
from mfv_jsb.vehicle import aerogen

INP = aerogen.INPUTS
#: A sideslipping, rolling, yawing state with the surfaces deflected (rad, rad/s).
STATE = {"ic/beta-rad": 0.05, "ic/p-rad_sec": 0.2, "ic/r-rad_sec": -0.1}
DA, DR = 0.04, -0.03
OUT = ("forces/fbx-aero-lbs", "forces/fby-aero-lbs", "forces/fbz-aero-lbs", "forces/fwx-aero-lbs",
       "forces/fwz-aero-lbs", "moments/l-aero-lbsft", "moments/m-aero-lbsft", "moments/n-aero-lbsft",
       "moments/roll-stab-aero-lbsft", "moments/yaw-stab-aero-lbsft", "aero/alpha-rad", "aero/beta-rad",
       "velocities/p-aero-rad_sec", "velocities/r-aero-rad_sec", "aero/qbar-psf", "metrics/Sw-sqft",
       "metrics/bw-ft", "aero/bi2vel", "accelerations/udot-ft_sec2", "accelerations/wdot-ft_sec2",
       "accelerations/qdot-rad_sec2")


@pytest.fixture(scope="module")
def cruise():
    return trim(50.0, 3000.0, 0.0)


def _state(tr, stability_axes: float, state: dict[str, float], da: float = 0.0, dr: float = 0.0) -> dict:
    plant = JSBSimPlant()
    plant.props.set(aerogen.STABILITY_AXES_ON, stability_axes)
    plant.set_condition(tr)
    for name, value in state.items():
        plant.props.set(name, value)
    plant.set_lateral(da, dr, 0.0, 0.0)
    plant.fdm.run_ic()
    g = plant.props.get
    out = {n: g(n) for n in (*OUT, aerogen.BI2VEL)}
    for axis, terms in (("D", ("basic", "de", "asym")), ("L", ("basic", "de", "q", "alphadot", "asym"))):
        out[axis] = sum(g(f"aero/force/{axis}_{t}") for t in terms)
    return out


def _navion(o: dict, da: float, dr: float, stability: bool) -> tuple[float, float, float]:
    """Hand calculation from the sourced inputs: Nelson's side force and the roll and yaw moments
    (lbf, lbf ft) in the derivatives' frame, the rates rotated into it when ``stability``."""
    a, beta = o["aero/alpha-rad"], o["aero/beta-rad"]
    p, r = o["velocities/p-aero-rad_sec"], o["velocities/r-aero-rad_sec"]
    if stability:
        p, r = p * math.cos(a) + r * math.sin(a), r * math.cos(a) - p * math.sin(a)
    qS, b, k = o["aero/qbar-psf"] * o["metrics/Sw-sqft"], o["metrics/bw-ft"], o["aero/bi2vel"]
    c = {f: getattr(INP, f).value for f in aerogen.LATERAL_TERMS}
    Y = qS * (c["CY_beta"] * beta + c["CY_dr"] * dr)
    L = qS * b * (c["Cl_beta"] * beta + k * (c["Cl_p"] * p + c["Cl_r"] * r) + c["Cl_da"] * da + c["Cl_dr"] * dr)
    N = qS * b * (c["Cn_beta"] * beta + k * (c["Cn_p"] * p + c["Cn_r"] * r) + c["Cn_da"] * da + c["Cn_dr"] * dr)
    return Y, L, N


def test_nelsons_frames_by_hand(cruise):
    o = _state(cruise, 1.0, STATE, DA, DR)
    Y, Ls, Ns = _navion(o, DA, DR, stability=True)
    a = o["aero/alpha-rad"]
    assert a == pytest.approx(cruise.alpha, rel=1e-12) and a > math.radians(2.5)
    assert o[aerogen.BI2VEL] == o["aero/bi2vel"]            # the XML's b0 / 2V is JSBSim's, bitwise
    # The body side force is Nelson's C_Y, nothing added (the drag turned by beta is compensated).
    assert o["forces/fby-aero-lbs"] == pytest.approx(Y, rel=1e-12)
    # JSBSim's own stability-axis moments (its Tb2s of the body moments) are Nelson's L_s, N_s:
    # the XML's rotation is JSBSim's stability frame.
    assert o["moments/roll-stab-aero-lbsft"] == pytest.approx(Ls, rel=1e-12)
    assert o["moments/yaw-stab-aero-lbsft"] == pytest.approx(Ns, rel=1e-12)
    assert o["moments/l-aero-lbsft"] == pytest.approx(Ls * math.cos(a) - Ns * math.sin(a), rel=1e-12)
    assert o["moments/n-aero-lbsft"] == pytest.approx(Ls * math.sin(a) + Ns * math.cos(a), rel=1e-12)


def test_lift_and_drag_keep_their_meaning_in_sideslip(cruise):
    on, off = _state(cruise, 1.0, STATE, DA, DR), _state(cruise, 0.0, STATE, DA, DR)
    # The drag and lift terms are the same numbers in both frames, and JSBSim's wind-axis drag and
    # lift of the total force (forces/fw*, resolved back from body axes) are those terms: only the
    # side force and the lateral moments change.
    for axis, total in (("D", "forces/fwx-aero-lbs"), ("L", "forces/fwz-aero-lbs")):
        assert on[axis] == off[axis] and on[axis] != 0.0
        for o in (on, off):
            assert o[total] == pytest.approx(o[axis], rel=1e-14)
    assert on["forces/fby-aero-lbs"] != off["forces/fby-aero-lbs"]
    # The legacy side force: the drag turned by beta adds -D sin(beta) to Nelson's (-C_D beta).
    Y, L, N = _navion(off, DA, DR, stability=False)
    beta = off["aero/beta-rad"]
    assert off["forces/fby-aero-lbs"] == pytest.approx(Y * math.cos(beta) - off["forces/fwx-aero-lbs"] * math.sin(beta),
                                                       rel=1e-9)
    assert off["moments/l-aero-lbsft"] == pytest.approx(L, rel=1e-12)     # legacy: body axes, unrotated
    assert off["moments/n-aero-lbsft"] == pytest.approx(N, rel=1e-12)


def test_symmetric_flight_is_the_same_aircraft_bitwise(cruise):
    for xi, alpha_deg in ((0.0, 2.93), (0.6, 5.0), (1.0, -1.0)):
        c = replace(cruise, xi=xi, alpha=math.radians(alpha_deg), theta=math.radians(alpha_deg))
        on, off = _state(c, 1.0, {}), _state(c, 0.0, {})
        assert on == off, xi
        assert on["moments/l-aero-lbsft"] == 0.0 and on["forces/fby-aero-lbs"] == 0.0


def _frames_study(tmp_path, extra: str = ""):
    from mfv_jsb.studies.scenario import load_study
    path = tmp_path / "s.yaml"
    path.write_text("study: {name: s}\nruns:\n  - {name: a, controller: smc_ppc, preset: paper-scenario2"
                    + extra + "}\n")
    return load_study(path)


def test_runs_fly_nelsons_frames_unless_the_scenario_says_legacy(tmp_path):
    """``lateral_frames`` (default nelson) reaches the plant's stability-axes-on and the resolved
    scenario; the key names match aerogen's table."""
    import yaml
    from mfv_jsb.loop.simulate import make_plant
    from mfv_jsb.studies.scenario import parse_study, resolved
    assert aerogen.STABILITY_AXES_DEFAULT == 1 and set(aerogen.LATERAL_FRAMES) == {"nelson", "legacy"}
    for extra, frames, on in (("", "nelson", 1.0), (", lateral_frames: legacy", "legacy", 0.0)):
        study = _frames_study(tmp_path, extra)
        spec = study.runs[0]
        assert spec.lateral_frames == frames
        assert resolved(study)["runs"][0]["lateral_frames"] == frames
        assert parse_study(yaml.safe_load(yaml.safe_dump(resolved(study), sort_keys=False))) == study
        assert make_plant(spec, None).props.get(aerogen.STABILITY_AXES_ON) == on


def test_unknown_lateral_frames_is_one_line(tmp_path):
    from mfv_jsb.studies.scenario import ScenarioError
    with pytest.raises(ScenarioError, match=r"lateral_frames.*unknown lateral frames 'body'"):
        _frames_study(tmp_path, ", lateral_frames: body")
    with pytest.raises(ValueError, match="unknown lateral frames"):
        JSBSimPlant(lateral_frames="body")
