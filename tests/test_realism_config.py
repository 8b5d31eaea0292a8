"""The realism: section (profiles, overrides, errors) and the switched-off JSBSim path."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mfv_jsb.plants.jsbsim import JSBSimPlant, trim
from mfv_jsb.realism.config import PROFILES, Realism
from mfv_jsb.realism.plant import jsbsim_properties
from mfv_jsb.studies.scenario import ScenarioError, parse_study, resolved

BASE = {"study": {"name": "r"}, "runs": [{"name": "a", "controller": "smc_ppc"}]}


def _realism(section) -> Realism:
    return parse_study(dict(BASE, defaults={"realism": section})).runs[0].realism


def test_default_is_ideal_and_realistic_turns_every_effect_on():
    assert parse_study(BASE).runs[0].realism == Realism() == PROFILES["ideal"]
    assert Realism().effects == ()
    assert _realism({"profile": "realistic"}) == PROFILES["realistic"]
    assert set(PROFILES["realistic"].effects) == {"actuators", "engine", "sensors", "turbulence",
                                                  "gust", "mass", "span"}


def test_overrides_apply_key_by_key_over_the_profile():
    r = _realism({"profile": "realistic", "gust": {"enabled": False},
                  "actuators": {"elevator": {"rate_limit_deg_s": 30}},
                  "sensors": {"theta": {"bias_deg": 0.5}}})
    real = PROFILES["realistic"]
    assert "gust" not in r.effects and r.gust.amplitude_mps == real.gust.amplitude_mps
    assert r.actuators.elevator.rate_limit_rad_s == pytest.approx(math.radians(30))
    assert r.actuators.elevator.time_constant_s == real.actuators.elevator.time_constant_s
    assert r.sensors.theta.bias == pytest.approx(math.radians(0.5))
    assert r.sensors.theta.noise_std == real.sensors.theta.noise_std
    on = _realism({"engine": {"enabled": True, "time_constant_s": 0.8}})   # ideal + one effect
    assert on.effects == ("engine",) and on.engine.time_constant_s == 0.8


def test_resolved_round_trips():
    study = parse_study(dict(BASE, defaults={"realism": {"profile": "realistic",
                                                         "turbulence": {"probability_of_exceedance": 1e-3}}}))
    assert parse_study(resolved(study)) == study


@pytest.mark.parametrize("section, where", [
    ({"profile": "rough"}, "realism.profile: unknown realism profile"),
    ({"mass": {"enabled": "yes"}}, "realism.mass.enabled: expected true or false"),
    ({"sensors": {"q": {"noise_std_deg": 0.1}}}, "realism.sensors.q.noise_std_deg: unknown key"),
    ({"turbulence": {"probability_of_exceedance": 0.5}}, "probability_of_exceedance: must be one of"),
    ({"actuators": {"elevator": {"min_deg": 25}}}, "realism.actuators.elevator.max_deg: must be > min_deg"),
    ({"engine": {"time_constant_s": 0}}, "realism.engine.time_constant_s: must be > 0"),
])
def test_bad_realism_is_one_line_naming_the_field(section, where):
    with pytest.raises(ScenarioError) as exc:
        parse_study(dict(BASE, defaults={"realism": section}), "s.yaml")
    msg = str(exc.value)
    assert msg.startswith("s.yaml: defaults.") and where in msg and "\n" not in msg


def test_switched_off_jsbsim_is_bitwise_the_plain_aircraft():
    """Every realism parameter written but every switch 0: the same trajectory, bit for bit."""
    tr = trim(50.0, 3000.0, 0.0)
    props = jsbsim_properties(Realism())
    assert props and all(v == 0.0 for k, v in props.items() if k.endswith("-on"))

    def fly(write: bool) -> np.ndarray:
        plant = JSBSimPlant()
        plant.reset(tr)
        if write:
            for k, v in props.items():
                plant.props.set(k, v)
        out = []
        for k in range(600):
            xi = min(1.0, k / 400)
            plant.step(tr.delta_e + 0.02 * ((k // 150) % 2), tr.throttle + 0.1 * ((k // 200) % 2), xi, 0.0, 0.0)
            out.append(plant.state() + (plant.props.get("inertia/ixx-slugs_ft2"),
                                        plant.props.get("velocities/p-rad_sec")))
        return np.array(out)

    assert np.array_equal(fly(False), fly(True))
