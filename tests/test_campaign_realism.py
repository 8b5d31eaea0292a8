"""Campaign dispersion of the realism effects (issue 12 item 6): the sample seed drives each
sample's sensor noise and turbulence, and the intensities are dispersible parameters."""

from pathlib import Path

import numpy as np
import pytest

from mfv_jsb.campaign.spec import load_campaign
from mfv_jsb.control import preset
from mfv_jsb.loop.simulate import run
from mfv_jsb.realism.blocks import wind

BASE = """\
study: {name: arms}
defaults:
  plant: reduced
  controller: smc_ppc_ftc
  preset: strict-realistic
  faults: {case: 1}
  disturbance: {kind: paper}
  time: {duration_s: 3.0}
  breach_rule: saturate
  realism: {profile: realistic}
runs:
  - {name: ftc}
"""

CAMPAIGN = """\
campaign: {name: real, description: realism intensities}
base: base.yaml
samples: 4
seed: 5
dispersions:
  realism.turbulence.scale: 1.0
"""


def write(folder: Path, dispersions: str = "", base: str = BASE) -> Path:
    (folder / "base.yaml").write_text(base)
    path = folder / "c.yaml"
    path.write_text(CAMPAIGN + dispersions)
    return path


def test_same_sample_same_series_other_sample_other_noise_and_turbulence(tmp_path):
    """Fixed intensities: samples differ only by their seed; a sample flown twice is identical."""
    c = load_campaign(write(tmp_path))
    (a,), (a2,), (b,) = c.specs(0), c.specs(0), c.specs(1)
    assert a.seed == a2.seed != b.seed
    ra, ra2, rb = run(a), run(a2), run(b)
    for col in ("V_meas", "theta_meas_deg", "V", "e2"):
        assert np.array_equal(ra.series[col], ra2.series[col]), col
        assert not np.array_equal(ra.series[col], rb.series[col]), col
    assert not np.array_equal(wind(a), wind(b))


def test_intensities_reach_the_plant_and_the_sensors(tmp_path):
    """realism.turbulence.scale scales the wind the plant flies exactly; noise_scale scales every
    channel's noise_std; scale 0 is still air, and its run differs from a turbulent one."""
    c = load_campaign(write(tmp_path, "  realism.sensors.noise_scale: {choice: {values: [0.0, 3.0]}}\n"
                            .replace("realism.turbulence.scale: 1.0", "")))
    (base,) = c.study.runs
    s1 = c.specs(0, {"realism.turbulence.scale": 1.0, "realism.sensors.noise_scale": 3.0})[0]
    s2 = c.specs(0, {"realism.turbulence.scale": 2.5, "realism.sensors.noise_scale": 0.0})[0]
    s0 = c.specs(0, {"realism.turbulence.scale": 0.0, "realism.sensors.noise_scale": 0.0})[0]
    gust = base.realism.gust
    assert s2.realism.turbulence.scale == 2.5 and s2.realism.gust == gust
    assert s1.realism.sensors.V.noise_std == pytest.approx(3.0 * base.realism.sensors.V.noise_std)
    assert s2.realism.sensors.q.noise_std == 0.0 and s2.realism.sensors.V.bias == base.realism.sensors.V.bias
    w0, w1, w2 = wind(s0), wind(s1), wind(s2)
    assert np.allclose(w2 - w0, 2.5 * (w1 - w0), rtol=1e-12, atol=1e-12)   # gust part cancels
    assert np.abs(w1 - w0).max() > 0.5
    r0, r2 = run(s0), run(s2)
    assert not np.array_equal(r0.series["V"], r2.series["V"])
    # noise 0: V_meas is the lagged, delayed, biased, quantized truth, the same for any seed
    other = c.specs(1, {"realism.turbulence.scale": 0.0, "realism.sensors.noise_scale": 0.0})[0]
    assert np.array_equal(r0.series["V_meas"], run(other).series["V_meas"])


def test_batch_flies_realism_runs_as_the_single_run_does(tmp_path):
    """The reduced campaign path (loop.batch) keeps each run's realism series (sensor noise,
    wind) in its state: two samples flown together give the single runs' series exactly."""
    from mfv_jsb.loop.batch import run_batch

    c = load_campaign(write(tmp_path))
    specs = [c.specs(i)[0] for i in (0, 1)]
    batch = run_batch(specs, log_every=1)
    for i, spec in enumerate(specs):
        single = run(spec).series
        for col in ("e2", "V_meas", "theta_deg"):
            n = single[col].size
            assert np.array_equal(batch.logs[col][i][:n], single[col]), (i, col)


def test_shipped_realistic_strict_campaign_loads():
    """scenarios/campaign-strict-realistic.yaml: campaign-strict's dispersions (same values) plus
    the realism intensities, on arms with the realistic profile; campaign-strict stays ideal."""
    root = Path(__file__).resolve().parents[1] / "scenarios"
    real, ideal = (load_campaign(root / f) for f in ("campaign-strict-realistic.yaml", "campaign-strict.yaml"))
    assert real.samples == ideal.samples == 1000 and real.seed == ideal.seed
    assert dict(real.dispersions).items() >= dict(ideal.dispersions).items()
    assert {n for n in real.parameters if n.startswith("realism.")} == {
        "realism.turbulence.scale", "realism.sensors.noise_scale", "realism.sensors.V.bias",
        "realism.gust.amplitude_mps", "realism.gust.t_start_s"}
    assert all(spec.realism.profile == "realistic" for spec in real.study.runs)
    assert (real.study.runs[0].controller, real.study.runs[0].params) == (
        "smc_ppc_ftc", preset("smc_ppc_ftc", "strict-realistic"))
    assert not any(spec.realism.effects for spec in ideal.study.runs)


def test_a_noise_factor_that_takes_a_channel_out_of_its_range_is_refused(tmp_path):
    """issue 21, item 5: the factor's own range is wide; each channel's noise range still holds."""
    from mfv_jsb.studies.schema import ScenarioError
    ok = write(tmp_path, "  realism.sensors.noise_scale: {uniform: {low: 0.0, high: 40.0}}\n")
    assert load_campaign(ok).dispersions[-1][0] == "realism.sensors.noise_scale"
    bad = write(tmp_path, "  realism.sensors.noise_scale: {uniform: {low: 0.0, high: 60.0}}\n")
    with pytest.raises(ScenarioError, match=r"c\.yaml: dispersions\.realism\.sensors\.noise_scale: its value 60 "
                                            r"is refused for arm 'ftc': Sensors\.V\.noise_std must be in \[0, 10\] m/s"):
        load_campaign(bad)
