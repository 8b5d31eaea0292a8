"""Asymmetric morphing on the JSBSim plant: per-side span, the moments of a stuck half, the
morphing-side faults, the lateral law's closed loop, the reduced plant's refusal."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import yaml

from mfv_jsb import cli
from mfv_jsb.campaign.spec import apply_draws, parse_campaign
from mfv_jsb.control.lateral import DEFAULT as LAW
from mfv_jsb.loop.simulate import layout_of, run
from mfv_jsb.mission.morph_faults import MorphingFault, sides_at
from mfv_jsb.mission.morphing import MorphingSchedule
from mfv_jsb.plants.jsbsim import JSBSimPlant, trim
from mfv_jsb.realism.config import Mass, Realism
from mfv_jsb.results.metrics import lateral_metrics
from mfv_jsb.studies.scenario import ScenarioError, load_study, parse_study, resolved
from mfv_jsb.vehicle import aerogen, units
from mfv_jsb.vehicle.model import Trim

INP = aerogen.INPUTS
ROOT_FILE = "scenarios/asymmetric-morphing.yaml"


def _study(**run):
    """A one-run scenario 2 study (SMC+PPC, case 2) with ``run``'s keys, as data."""
    return {"study": {"name": "t"}, "defaults": {
        "plant": "jsbsim", "controller": "smc_ppc", "preset": "paper-scenario2", "faults": {"case": 2},
        "disturbance": {"kind": "paper"}, "time": {"duration_s": 70.0}},
        "runs": [{"name": "r", **run}]}


def _accelerations(plant: JSBSimPlant) -> tuple[float, ...]:
    g = plant.props.get
    return tuple(g(n) for n in ("accelerations/udot-ft_sec2", "accelerations/vdot-ft_sec2",
                                "accelerations/wdot-ft_sec2", "accelerations/pdot-rad_sec2",
                                "accelerations/qdot-rad_sec2", "accelerations/rdot-rad_sec2",
                                "inertia/ixx-slugs_ft2", "inertia/izz-slugs_ft2"))


@pytest.mark.parametrize("realism", [Realism(), Realism(mass=Mass(enabled=True))], ids=["ideal", "mass"])
def test_equal_sides_are_the_symmetric_aircraft_bitwise(realism):
    tr = trim(50.0, 3000.0, 0.3)
    for xi, alpha_deg in ((0.0, 2.0), (0.37, 5.3), (1.0, -1.2)):
        c = replace(tr, alpha=math.radians(alpha_deg), theta=math.radians(alpha_deg))
        sym, asym = JSBSimPlant(realism=realism), JSBSimPlant(realism=realism, asymmetric=True)
        sym.set_condition(c, xi)
        asym.set_condition(c, xi)            # writes xi to both halves
        assert asym.props.get(aerogen.ASYMMETRIC_ON) == 1.0
        assert _accelerations(asym) == _accelerations(sym)
        assert asym.props.get("aero/moment/l_asym") == 0.0


def test_a_fault_that_never_happens_flies_the_paper_numbers_bitwise():
    study = parse_study(_study(morphing_fault={"side": "left", "kind": "stuck", "t_onset_s": math.inf}))
    spec = replace(study.runs[0], duration_s=20.0, morphing_fault=MorphingFault(t_onset=math.inf), lateral=None)
    assert layout_of(spec).lateral and spec.lateral_axes == "free"
    a, b = run(spec), run(replace(spec, morphing_fault=None))
    assert not layout_of(b.spec).lateral
    for c in b.series:                        # every column of the symmetric run, bit for bit
        np.testing.assert_array_equal(a.series[c], b.series[c], err_msg=c)
    assert np.max(np.abs(a.series["phi_deg"])) < 1e-2     # the Earth-rate lateral motion only


def _hand_centroid(xi: float) -> float:
    """Area centroid of a half: the tapered inner trapezoid (root chord from S_w, tip c_tip)
    plus the c_tip rectangle of the extended panel."""
    b0, ct = INP.b0.value, INP.c_tip.value
    cr = 2.0 * INP.S_w.value / b0 - ct
    y0, y1 = b0 / 2.0, b0 / 2.0 * (1.0 + INP.span_gain.value * xi)
    a1, c1 = (cr + ct) / 2.0 * y0, y0 * (cr + 2.0 * ct) / (3.0 * (cr + ct))
    a2, c2 = ct * (y1 - y0), (y0 + y1) / 2.0
    return (a1 * c1 + a2 * c2) / (a1 + a2)


@pytest.mark.parametrize("stability_axes", [0.0, 1.0], ids=["legacy-frames", "nelson-frames"])
@pytest.mark.parametrize("xi_left, xi_right", [(0.4, 1.0), (0.8, 0.2)])
def test_a_stuck_half_rolls_and_yaws_as_the_hand_calculation(xi_left, xi_right, stability_axes):
    """The asymmetric terms are body moments in either frame of the Navion terms (aerogen
    .STABILITY_AXES_ON): strip theory resolves each half's lift and drag through alpha itself."""
    alpha = math.radians(2.0)                 # on the table grid: tables = formulas to 1e-7
    plant = JSBSimPlant(asymmetric=True)
    plant.props.set(aerogen.STABILITY_AXES_ON, stability_axes)
    V, h = 50.0, 3000.0
    plant.set_condition(Trim(V, h, 0.5, 0.0, alpha, alpha, 0.0, 0.5), 0.5 * (xi_left + xi_right))
    plant.set_lateral(0.0, 0.0, xi_left, xi_right)
    plant.fdm.run_ic()
    g = plant.props.get
    qS = g("aero/qbar-psf") * g("metrics/Sw-sqft")                   # lbf
    # Hand calculation: half the basic C_L, C_D of each half at its centroid, in body axes.
    CL = {s: aerogen.lift_coefficient(alpha, aerogen.derivatives(x)) for s, x in (("l", xi_left), ("r", xi_right))}
    CD = {s: aerogen.drag_coefficient(alpha, aerogen.derivatives(x)) for s, x in (("l", xi_left), ("r", xi_right))}
    y = {"l": _hand_centroid(xi_left) / units.FT_TO_M, "r": _hand_centroid(xi_right) / units.FT_TO_M}
    A_L, A_D = CL["l"] * y["l"] - CL["r"] * y["r"], CD["l"] * y["l"] - CD["r"] * y["r"]
    l = 0.5 * qS * (A_L * math.cos(alpha) + A_D * math.sin(alpha))
    n = 0.5 * qS * (A_L * math.sin(alpha) - A_D * math.cos(alpha))
    assert aerogen.half_centroid(xi_left) == pytest.approx(_hand_centroid(xi_left), rel=1e-12)
    # wings level, no sideslip, no rates, surfaces at 0: the asymmetry is the whole moment;
    # 1e-5: the tables' 7 printed decimals (C_L ~ 0.7, C_D ~ 0.07; n is a difference of ~40x itself)
    assert g("moments/l-aero-lbsft") == pytest.approx(l, rel=1e-5)
    assert g("moments/n-aero-lbsft") == pytest.approx(n, rel=1e-4)
    assert aerogen.asymmetric_moments(alpha, xi_left, xi_right, qS) == pytest.approx(
        (l * units.FT_TO_M, n * units.FT_TO_M), rel=1e-12)          # the documented formula, arms in m
    # the shorter half lifts less: the aircraft rolls towards it
    assert math.copysign(1.0, l) == (1.0 if xi_right < xi_left else -1.0)
    # the lift is the sum of the halves': the increment over the mean xi
    mean = aerogen.lift_coefficient(alpha, aerogen.derivatives(0.5 * (xi_left + xi_right)))
    assert g("aero/force/L_asym") == pytest.approx(qS * (0.5 * (CL["l"] + CL["r"]) - mean), rel=2e-3, abs=1e-3)


def test_the_faults_move_one_half():
    sched = MorphingSchedule()                          # 0 -> 1 over (10, 60] s
    t = np.arange(0.0, 140.0 + 1e-9, 0.01)
    at = {x: int(round(x / 0.01)) for x in (29.99, 35.0, 40.0, 60.0, 100.0, 139.0)}
    stuck = sides_at(MorphingFault("left", "stuck", 30.0), sched, t, 0.01)
    assert np.all(stuck[:, 1] == np.minimum(1.0, np.maximum(0.0, (t - 10.0) / 50.0)))   # right: the schedule
    assert np.all(stuck[at[40.0]:, 0] == stuck[at[29.99], 0])                          # left: held
    slow = sides_at(MorphingFault("right", "slow", 30.0, rate_ratio=0.5), sched, t, 0.01)
    assert slow[at[60.0], 1] == pytest.approx(0.4 + 0.5 * 0.02 * 30.0, abs=1e-3)      # half the rate
    assert slow[at[139.0], 1] == 1.0                                                   # then catches up
    run_ = sides_at(MorphingFault("left", "runaway", 30.0, rate_per_s=0.05, limit=0.0), sched, t, 0.01)
    assert run_[at[35.0], 0] == pytest.approx(0.4 - 0.05 * 5.0, abs=1e-3) and run_[at[40.0], 0] == 0.0
    assert np.all(run_[:, 1] == stuck[:, 1])                                           # right: healthy


@pytest.mark.parametrize("fault, lateral, problem", [
    ({"side": "up"}, None, "runs[0].morphing_fault.side"),
    ({"kind": "jammed"}, None, "runs[0].morphing_fault.kind"),
    ({"kind": "slow", "rate_ratio": 1.5}, None, "runs[0].morphing_fault.rate_ratio: must be in (0, 1)"),
    ({"kind": "runaway", "limit": 2}, None, "runs[0].morphing_fault.limit"),
    ({"t_onset_s": -1}, None, "runs[0].morphing_fault.t_onset_s"),
    ({"colour": 1}, None, "runs[0].morphing_fault.colour: unknown key"),
    ({}, "off", "runs[0].lateral: expected none, auto or a mapping"),
    ({}, {"k_phi": -1}, "runs[0].lateral.k_phi"),
])
def test_bad_faults_and_laws_are_one_line(tmp_path, capsys, fault, lateral, problem):
    run_ = {"morphing_fault": fault} | ({"lateral": lateral} if lateral is not None else {})
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(_study(**run_)))
    with pytest.raises(ScenarioError) as exc:
        load_study(path)
    assert problem in str(exc.value) and str(path) in str(exc.value) and "\n" not in str(exc.value)
    assert cli.main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert problem in err and len(err.splitlines()) == 1


def test_the_reduced_plant_refuses_an_asymmetric_study(tmp_path, capsys):
    with pytest.raises(ScenarioError, match="reduced model .* cannot fly an asymmetric"):
        load_study(ROOT_FILE, plant_override="reduced")
    data = _study(morphing_fault={"side": "right"}) | {}
    data["defaults"]["plant"] = "reduced"
    with pytest.raises(ScenarioError, match=r"runs\[0\]\.morphing_fault: the reduced model is longitudinal"):
        parse_study(data)
    out = tmp_path / "out"
    for plant in ("reduced", "both"):
        assert cli.main(["run", ROOT_FILE, "--plant", plant, "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert "cannot fly an asymmetric" in err and len(err.splitlines()) == 1
    assert not out.exists()                                   # nothing written


def test_lateral_defaults_and_none():
    s = load_study(ROOT_FILE)
    assert [r.lateral for r in s.runs] == [LAW, None]
    assert [r.lateral_axes for r in s.runs] == ["control", "free"]
    assert parse_study(resolved(s)) == s                                  # the resolved copy round-trips
    assert parse_study(_study()).runs[0].lateral_axes == ""               # symmetric: no lateral blocks
    gains = parse_study(_study(lateral={"phi_cmd_deg": 5.0})).runs[0]
    assert gains.lateral == replace(LAW, phi_cmd=math.radians(5.0)) and gains.lateral_axes == "control"


def test_morphing_fault_dispersions(tmp_path):
    base = tmp_path / "base.yaml"
    base.write_text(yaml.safe_dump(_study(morphing_fault={"side": "left"})))
    camp = {"campaign": {"name": "c"}, "base": "base.yaml", "samples": 2,
            "dispersions": {"morphing_fault.t_onset_s": {"uniform": {"low": 20.0, "high": 40.0}},
                            "morphing_fault.rate_ratio": 0.3}}
    c = parse_campaign(camp, tmp_path / "c.yaml")
    spec = c.specs(0)[0]
    assert 20.0 <= spec.morphing_fault.t_onset < 40.0 and spec.morphing_fault.rate_ratio == 0.3
    assert apply_draws(c.study.runs[0], {"morphing_fault.limit": 0.2}).morphing_fault.limit == 0.2
    base.write_text(yaml.safe_dump(_study()))
    with pytest.raises(ScenarioError, match="dispersions.morphing_fault.t_onset_s: the base run 'r' has no morphing_fault"):
        parse_campaign(camp, tmp_path / "c.yaml")


@pytest.fixture(scope="module")
def stuck_runs():
    """The shipped study's two runs, cut to 70 s (the stuck fault at 30 s, the end of the climb
    and of the morphing at 60 s) and 45 s (the free run leaves the tables at about 41 s)."""
    a, b = load_study(ROOT_FILE).runs
    return run(replace(a, duration_s=70.0)), run(replace(b, duration_s=45.0))


def test_the_lateral_law_holds_the_wings_level_with_a_stuck_half(stuck_runs):
    law, free = stuck_runs
    s = law.series
    assert law.status == "ok"
    assert np.max(np.abs(s["phi_deg"])) < 2.0                       # the target, at every step
    assert np.all(np.abs(s["e1_deg"]) < s["mu1_deg"])               # SMC+PPC inside +-mu1 throughout
    assert np.max(np.abs(s["beta_deg"])) < 1.0
    assert np.max(np.abs(s["da_deg"])) < math.degrees(LAW.da_max)   # never saturated
    assert np.all(s["xi_left"][s["t"] >= 30.0] == s["xi_left"][s["t"] >= 30.0][0])
    m = lateral_metrics(s)
    assert m["max_abs_phi_deg"] == pytest.approx(np.max(np.abs(s["phi_deg"])))
    assert m["da_min_deg"] < -5.0                                   # it takes aileron to hold
    # Without the law the same fault rolls the aircraft over into a spiral: measured, not a target.
    assert np.max(np.abs(free.series["phi_deg"])) > 30.0 and free.status != "ok"
    assert np.all(free.series["da_deg"] == 0.0)


def test_symmetric_runs_have_no_lateral_columns_or_metrics():
    spec = replace(parse_study(_study()).runs[0], duration_s=1.0)
    r = run(spec)
    assert "phi_deg" not in r.series and lateral_metrics(r.series) == {}


def test_a_lateral_figure_for_the_lateral_runs_only(stuck_runs, tmp_path, monkeypatch):
    from mfv_jsb.results import plots
    symmetric = run(replace(parse_study(_study()).runs[0], duration_s=1.0))
    real, drawn = plots.write_figure, {}

    def only_lateral(fig, path, dpi=plots.DPI):     # the study figures are drawn in test_plots
        drawn[path.name] = [a.get_ylabel() for a in fig.axes]
        return real(fig, path, dpi) if path.name == "lateral.png" else plots.figure_files(path)
    monkeypatch.setattr(plots, "write_figure", only_lateral)
    assert not any(p.name == "lateral.png" for p in plots.study_figures([symmetric], tmp_path / "sym", None,
                                                                        workers=1))
    assert "lateral.png" not in drawn
    paths = plots.study_figures([*stuck_runs, symmetric], tmp_path / "asym", None, workers=1)
    assert paths[-1].name == "lateral.png" and paths[-1].stat().st_size > 0
    assert paths[-1].with_suffix(".pdf").is_file()
    assert len(drawn) == len(plots.FIGURES) + 1


def test_each_half_carries_its_own_panel_mass():
    m = Realism(mass=Mass(enabled=True)).mass.panel_mass_kg
    tr = trim(50.0, 3000.0, 0.0)
    base, plant = JSBSimPlant(), JSBSimPlant(realism=Realism(mass=Mass(enabled=True)), asymmetric=True)
    base.set_condition(tr, 0.55)
    plant.set_condition(tr, 0.55)
    plant.set_lateral(0.0, 0.0, 0.2, 0.9)
    plant.fdm.run_ic()
    g, g0 = plant.props.get, base.props.get
    # Hand calculation: the panels at +y(0.9) and -y(0.2), minus the stowed ones at +-y(0); the CG
    # moves sideways by m (y_r - y_l) / M and the inertia about it loses M y_cg^2 (parallel axes).
    y = {x: aerogen.panel_centroid(x) for x in (0.0, 0.2, 0.9)}
    M = INP.mass.value
    y_cg = m * (y[0.9] - y[0.2]) / M
    dI = (m * (y[0.2] ** 2 + y[0.9] ** 2 - 2.0 * y[0.0] ** 2) - M * y_cg**2) * units.KGM2_TO_SLUGFT2
    assert g("inertia/cg-y-in") == pytest.approx(y_cg / units.FT_TO_M * 12.0, rel=1e-6)
    for axis in ("ixx", "izz"):
        assert g(f"inertia/{axis}-slugs_ft2") - g0(f"inertia/{axis}-slugs_ft2") == pytest.approx(dI, rel=1e-5)
    assert g("inertia/iyy-slugs_ft2") == g0("inertia/iyy-slugs_ft2")
