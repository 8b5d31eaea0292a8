"""`mfv-jsb tune`: a small tuning improves on its start, reproducibly (1 vs 2 workers, resume),
writes a preset file a scenario loads by path, and bad tuning files are refused."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from mfv_jsb.studies.scenario import load_preset_file, load_study
from mfv_jsb.studies.schema import ScenarioError
from mfv_jsb.studies.tune import TuneError, tune
from mfv_jsb.studies.tune_spec import gain_of, load_tuning

# SMC+PPC strict under fault case 2 leaves the speed funnel at 13.6 s (throttle saturated as the
# climb starts); 20 s runs show it and keep the tuning seconds long.
CASES = """\
study: {name: cases}
defaults:
  plant: reduced
  controller: smc_ppc
  preset: strict
  disturbance: {kind: paper}
  time: {duration_s: 20.0}
  breach_rule: saturate
runs:
  - {name: case2, faults: {case: 2}}
"""

TUNING = """\
tune: {name: small, description: "two gains, three samples"}
controller: smc_ppc
preset: strict
scenario: cases.yaml
gains:
  k2: {low: 1.0, high: 50.0, scale: log}
  guidance.k_p: {low: 0.003, high: 0.03, scale: log}
objective: {noncompliant: 1000, outside_time: 100, rms_e2: 1}
optimizer: {population: 4, generations: 2, sigma0: 0.3}
seed: 3
training:
  samples: 3
  seed: 1
  dispersions:
    disturbance.scale: {uniform: {low: 0.5, high: 1.5}}
    uncertainty.CD: {normal: {mean: 1.0, std: 0.05, low: 0.85, high: 1.15}}
validation: {samples: 4, seed: 2, jsbsim_samples: 1}
"""


def mfv(*args):
    return subprocess.run([sys.executable, "-m", "mfv_jsb.cli", *args], capture_output=True,
                          text=True, timeout=900)


def write(folder: Path, tuning: str = TUNING, cases: str = CASES) -> Path:
    (folder / "cases.yaml").write_text(cases)
    path = folder / "small.yaml"
    path.write_text(tuning)
    return path


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    """The small tuning, 3 generations in this process (workers=1)."""
    d = tmp_path_factory.mktemp("tune")
    out = tune(load_tuning(write(d)), d / "out", generations=3, workers=1)
    return d, out


def test_small_tuning_improves_on_its_start_and_writes_everything(straight):
    d, out = straight
    s = out.state
    assert s.generation == 3 and len(s.history) == 3
    assert s.best["objective"] < s.baseline["objective"]
    assert s.baseline["gains"] == {"k2": 5.0, "guidance.k_p": 0.018}   # the strict preset's
    record = json.loads((out.tune_dir / "tune.json").read_text())
    assert record["best"]["gains"] == s.best["gains"]
    assert [h["generation"] for h in record["history"]] == [1, 2, 3]
    assert record["history"][-1]["best_so_far"] == s.best["objective"]
    for name in ("tuned.yaml", "convergence.png", "summary.md", "state.pkl", "tune.yaml", "scenario.yaml"):
        assert (out.tune_dir / name).is_file(), name
    summary = (out.tune_dir / "summary.md").read_text()
    assert "| reduced (4 samples) | all cases | tuned |" in summary
    assert "| jsbsim (1 samples) | all cases | baseline |" in summary
    # The held-out set is not the training set: other draws of the same distributions.
    tuning = load_tuning(d / "small.yaml")
    assert tuning.training.draws(0) != tuning.validation.draws(0)
    assert out.validation["reduced"]["arms"]["tuned"]["all cases"]["rows"] == 4


def test_tuned_preset_file_loads_by_path_in_a_scenario(straight, tmp_path):
    _, out = straight
    controller, params = load_preset_file(out.tune_dir / "tuned.yaml")
    assert controller == "smc_ppc"
    for path, value in out.state.best["gains"].items():
        assert gain_of(params, path) == value                          # exact round trip
    sub = tmp_path / "studies"
    sub.mkdir()
    scenario = sub / "s.yaml"
    scenario.write_text(CASES.replace("preset: strict", f"preset: {out.tune_dir / 'tuned.yaml'}"))
    assert load_study(scenario).runs[0].params == params
    # relative to the scenario file
    (sub / "tuned.yaml").write_text((out.tune_dir / "tuned.yaml").read_text())
    scenario.write_text(CASES.replace("preset: strict", "preset: tuned.yaml"))
    assert load_study(scenario).runs[0].params == params
    scenario.write_text(CASES.replace("preset: strict", "preset: missing.yaml"))
    with pytest.raises(ScenarioError, match=r"defaults\.preset: no such preset file .*line 5"):
        load_study(scenario)
    scenario.write_text(CASES.replace("controller: smc_ppc", "controller: smc\n  envelope: strict")
                        .replace("preset: strict", "preset: tuned.yaml"))
    with pytest.raises(ScenarioError, match="is for controller 'smc_ppc', not 'smc'"):
        load_study(scenario)


def test_same_best_gains_with_two_workers_and_after_resume(straight, tmp_path):
    """1 worker (this process) vs 2 worker processes; 2 generations then --resume to 3."""
    _, ref = straight
    path = write(tmp_path)
    first = tune(load_tuning(path), tmp_path / "out", generations=2, workers=2)
    assert first.state.generation == 2
    with pytest.raises(TuneError, match="pass --resume"):
        tune(load_tuning(path), tmp_path / "out", generations=3, workers=2)
    resumed = tune(load_tuning(path), tmp_path / "out", generations=3, workers=2, resume=True)
    assert resumed.state.best == ref.state.best
    assert resumed.state.history == ref.state.history
    assert resumed.state.baseline == ref.state.baseline


def test_resume_refuses_a_changed_tuning_file(straight, tmp_path):
    d, out = straight
    path = write(tmp_path, TUNING.replace("seed: 3", "seed: 4"))
    with pytest.raises(TuneError, match="different tuning"):
        tune(load_tuning(path), out.tune_dir.parent, generations=3, workers=1, resume=True)


BAD = [
    ("k2: {low: 1.0", "k_2: {low: 1.0", "gains.k_2: not a tunable gain; did you mean 'k2'?"),
    ("k2: {low: 1.0", "attitude.mu0: {low: 1.0", "gains.attitude.mu0: not a tunable gain"),
    ("high: 50.0, scale: log}", "high: 0.5, scale: log}", "gains.k2.high: must be > low"),
    ("k2: {low: 1.0, high: 50.0, scale: log}", "k2: {low: 0.0, high: 50.0, scale: log}",
     "gains.k2.low: must be > 0 for scale: log"),
    ("k2: {low: 1.0, high: 50.0", "k2: {low: 6.0, high: 50.0", "gains.k2: the start value 5"),
    ("guidance.k_p: {low: 0.003, high: 0.03, scale: log}", "guidance.k_p: {low: -1.0, high: 0.03}",
     "gains.guidance.k_p: bound -1 is refused by the parameters"),
    ("rms_e2: 1}", "rms_e3: 1}", "objective.rms_e3: unknown key; did you mean 'rms_e2'?"),
    ("{noncompliant: 1000, outside_time: 100, rms_e2: 1}", "{noncompliant: 0}",
     "objective: needs at least one weight > 0"),
    ("{samples: 4, seed: 2,", "{samples: 4, seed: 1,", "validation.seed: equals training.seed"),
    ("jsbsim_samples: 1}", "jsbsim_samples: 9}", "validation.jsbsim_samples: must be <= samples"),
    ("population: 4, generations: 2, sigma0: 0.3}\nseed: 3\ntraining:\n  samples: 3",
     "population: 20, generations: 2, sigma0: 0.3}\nseed: 3\ntraining:\n  samples: 60000",
     "optimizer.population: population x training.samples x scenario runs = 1,200,000"),
    ("population: 4", "population: 1", "optimizer.population: must be in 2..1,000"),
    ("samples: 3", "samples: 0", "training.samples: must be in 1..100,000"),
    ("scenario: cases.yaml", "scenario: nope.yaml", "scenario: no such scenario file"),
    ("preset: strict", "preset: stricter", "preset: unknown preset 'stricter' for controller 'smc_ppc'"),
    ("sigma0: 0.3", "sigma0: 2", "optimizer.sigma0: must be in (0, 1]"),
    ("    disturbance.scale: {uniform: {low: 0.5, high: 1.5}}\n", "    disturbance.scale: -1\n",
     "training.dispersions.disturbance.scale: must be >= 0"),
]


@pytest.mark.parametrize("old,new,message", BAD, ids=[b[2].split(":")[0] for b in BAD])
def test_bad_tuning_files_are_refused_in_one_line(tmp_path, old, new, message):
    assert old in TUNING
    path = write(tmp_path, TUNING.replace(old, new, 1))
    with pytest.raises(ScenarioError) as exc:
        load_tuning(path)
    text = str(exc.value)
    assert "\n" not in text and text.startswith(str(path)) and message in text, text


def test_a_scenario_flying_other_gains_is_refused(tmp_path):
    path = write(tmp_path, cases=CASES.replace("breach_rule: saturate", "breach_rule: saturate\n  gains: {k2: 6.0}"))
    with pytest.raises(ScenarioError, match="scenario: run 'case2' .* other parameters than the start"):
        load_tuning(path)


def test_cli_refuses_a_bad_file_with_exit_2_and_writes_nothing(tmp_path):
    path = write(tmp_path, TUNING.replace("k2: {low: 1.0", "kp: {low: 1.0"))
    out = tmp_path / "out"
    proc = mfv("tune", str(path), "--out", str(out))
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "gains.kp: not a tunable gain" in proc.stderr
    assert "Traceback" not in proc.stderr and not out.exists()


def test_shipped_tuning_file_validates():
    path = Path(__file__).resolve().parent.parent / "scenarios" / "tune-smc-ppc-strict.yaml"
    proc = mfv("validate", str(path))
    assert proc.returncode == 0 and "ok, tuning 'tune-smc-ppc-strict'" in proc.stdout, proc.stderr
    tuning = load_tuning(path)
    assert tuning.controller == "smc_ppc" and tuning.preset == "strict"
    assert [r.name for r in tuning.runs] == [f"case{i}" for i in range(1, 6)]
    assert all(r.breach_rule == "saturate" and r.plant == "reduced" for r in tuning.runs)


def test_cli_on_a_dask_cluster_gives_the_same_gains(straight, tmp_path):
    distributed = pytest.importorskip("distributed")
    _, ref = straight
    cluster = distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                       dashboard_address=None)
    try:
        proc = mfv("tune", str(write(tmp_path)), "--out", str(tmp_path / "out"), "--generations", "3",
                   "--scheduler", cluster.scheduler_address)
    finally:
        cluster.close()
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "small: 3 generation(s)" in proc.stdout and "\r[" not in proc.stderr   # no bar when piped
    record = json.loads((tmp_path / "out" / "small" / "tune.json").read_text())
    assert record["best"] == json.loads(json.dumps(ref.state.best))
    assert record["history"] == json.loads(json.dumps(ref.state.history))
