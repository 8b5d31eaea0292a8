"""JSBSim plant: loads, refuses unknown properties, agrees with the reduced model, holds trim."""

import itertools
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from mfv_jsb.vehicle.model import ReducedModel
from mfv_jsb.plants import jsbsim as J
from mfv_jsb.plants.jsbsim import JSBSimPlant, PropertyError

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def plant():
    return JSBSimPlant()


@pytest.fixture(scope="module")
def matched_model(plant, aero_data, paper_model):
    """Reduced model with JSBSim's effective gravity at the start point (equator, heading north)."""
    plant.reset(paper_model.trim(50.0, 3000.0, 0.0))
    return ReducedModel(aero_data, g=plant.effective_gravity())


def test_unknown_property_raises(plant):
    with pytest.raises(PropertyError, match="ic/h-sl-meters"):
        plant.props.set("ic/h-sl-meters", 3000.0)   # a real trap: JSBSim has only ic/h-sl-ft
    with pytest.raises(PropertyError):
        plant.props.get("fcs/mfv/elevatr-rad")


def test_declared_inputs_and_span_property(plant, paper_model):
    plant.reset(paper_model.trim(50.0, 3000.0, 0.5))
    assert plant.props.get("morph/xi") == 0.5
    plant.step(0.0, 0.5, 0.5, 0.0, 0.0)
    assert plant.props.get("morph/wingspan-m") == pytest.approx(10.18 * 1.2)


GRID = list(itertools.product((40.0, 50.0, 60.0), (-2.0, 0.0, 3.0, 6.0), (0.0, 0.5, 1.0),
                              (-5.0, 0.0, 3.0), (0.2, 0.8), (-0.1, 0.0, 0.1)))


def test_forces_and_moments_agree(plant, matched_model):
    """JSBSim's accelerations equal Eq. 1's derivatives over a grid of 648 states.

    Tolerances: what remains after matching gravity is the rotation of the local vertical as
    the vehicle flies north over the curved Earth, V / R = 50 / 6.36e6 = 7.9e-6 rad/s in alpha'
    (and ~5e-6 rad/s^2 in q' through C_m_alphadot); V' agrees to rounding.
    """
    worst = J.rate_differences(plant, matched_model, GRID)
    assert worst[0] < 1e-8, worst       # V', m/s^2
    assert worst[1] < 1.5e-5, worst     # alpha', rad/s
    assert worst[2] < 1e-5, worst       # q', rad/s^2


@pytest.mark.parametrize("xi", [0.0, 0.5, 1.0])
def test_reduced_trim_holds_on_jsbsim(plant, matched_model, xi):
    tr = matched_model.trim(50.0, 3000.0, xi)
    plant.reset(tr)
    n = round(20.0 / plant.dt)
    hs, Vs = [], []
    for _ in range(n):
        plant.step(tr.delta_e, tr.throttle, xi, 0.0, 0.0)
        _, V, _, _, _, h = plant.state()
        hs.append(h)
        Vs.append(V)
    assert plant.state()[0] == pytest.approx(20.0)
    assert max(abs(h - 3000.0) for h in hs) < 0.5
    assert max(abs(V - 50.0) for V in Vs) < 0.05


@pytest.mark.parametrize("xi", [0.0, 0.5, 1.0])
def test_trims_of_both_plants_agree(matched_model, paper_model, xi):
    tj = J.trim(50.0, 3000.0, xi)
    tr = matched_model.trim(50.0, 3000.0, xi)
    assert math.degrees(abs(tj.alpha - tr.alpha)) < 0.05
    assert abs(tj.throttle - tr.throttle) < 0.005
    # Even with the paper's g = 9.8 the alpha difference stays within 0.05 deg.
    assert math.degrees(abs(tj.alpha - paper_model.trim(50.0, 3000.0, xi).alpha)) < 0.05


def test_stock_jsbsim_command_flies_the_aircraft(tmp_path):
    """The stock ``jsbsim`` command loads mfv and, from cruise3000 with the XML's default inputs
    (the cruise trim), holds level flight: measured +0.92 m over 20 s, because that trim uses the
    paper's g = 9.8 and JSBSim's effective gravity is 9.7706 m/s^2."""
    csv = tmp_path / "flight.csv"
    directive = tmp_path / "out.xml"
    directive.write_text(f'<?xml version="1.0"?>\n<output name="{csv}" type="CSV" rate="10">\n'
                         "  <property>position/h-sl-meters</property>\n</output>\n")
    exe = shutil.which("jsbsim") or str(Path(sys.executable).parent / "jsbsim")
    out = subprocess.run([exe, f"--root={ROOT}", "--aircraft=mfv", "--initfile=cruise3000",
                          "--end=20", f"--logdirectivefile={directive}"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    h = [float(line.split(",")[1]) for line in csv.read_text().splitlines()[1:]]
    assert len(h) > 150
    assert max(abs(x - 3000.0) for x in h) < 2.0


def test_cli_trim_prints_json():
    for plant in ("reduced", "jsbsim"):
        out = subprocess.run([sys.executable, "-m", "mfv_jsb.cli", "trim", "--plant", plant,
                              "--V", "50", "--h", "3000", "--xi", "0.5"],
                             capture_output=True, text=True, timeout=120)
        assert out.returncode == 0, out.stderr
        d = json.loads(out.stdout)
        assert set(d) == {"alpha_deg", "theta_deg", "elevator_deg", "throttle"}
        assert d["alpha_deg"] == pytest.approx(1.46, abs=0.05)


def test_cli_trim_infeasible_is_exit_2():
    out = subprocess.run([sys.executable, "-m", "mfv_jsb.cli", "trim", "--gamma-deg", "8"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert "throttle" in out.stderr and "Traceback" not in out.stderr


def test_holds_wings_level_and_lateral_modes_are_benign():
    """Symmetric flight stays symmetric; a 5 deg bank and 2 deg sideslip do not grow.

    Measured with the Navion's lateral derivatives at 50 m/s: the Dutch roll damps out within
    ~10 s; the spiral mode is nearly neutral at xi = 0 (bank 4.56 -> 4.61 deg over 50 s, time
    to double ~3400 s) and stable at xi = 1 (4.19 -> 2.90 deg). In the closed-loop missions the
    bank stays below 1e-4 rad (docs/plant-differences.md).
    """
    for xi, growth in ((0.0, 1.05), (1.0, 0.8)):
        tr = J.trim(50.0, 3000.0, xi)
        p = JSBSimPlant()
        p.reset(tr)
        for _ in range(1000):
            p.step(tr.delta_e, tr.throttle, xi, 0.0, 0.0)
        # Rounding in the rotating-Earth frames leaves ~1e-9 rad after 10 s.
        assert abs(p.props.get("attitude/phi-rad")) < 1e-7
        assert abs(p.props.get("aero/beta-rad")) < 1e-7
        p.props.set("ic/phi-rad", math.radians(5.0))
        p.props.set("ic/beta-rad", math.radians(2.0))
        p.fdm.run_ic()
        phi = []
        for _ in range(6000):
            p.step(tr.delta_e, tr.throttle, xi, 0.0, 0.0)
            phi.append(p.props.get("attitude/phi-deg"))
        assert abs(phi[-1]) < growth * abs(phi[999]), (xi, phi[999], phi[-1])
        assert abs(p.props.get("aero/beta-deg")) < 0.5     # the Dutch roll has damped out
