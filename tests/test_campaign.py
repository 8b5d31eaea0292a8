"""Monte Carlo campaigns: the schema, reproducible draws, executors, resume, failures, rerun, summary,
and the plant uncertainty factors honoured alike by JSBSim and the reduced model."""

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mfv_jsb.campaign import runner as C
from mfv_jsb.loop.batch import run_batch
from mfv_jsb.campaign.spec import PARAMETERS, load_campaign, sample_seed
from mfv_jsb.campaign import summary
from mfv_jsb.campaign.summary import wilson
from mfv_jsb.control import preset
from mfv_jsb.mission.faults import paper_case
from mfv_jsb.vehicle.model import ReducedModel, SCALE_NAMES
from mfv_jsb.plants import jsbsim as J
from mfv_jsb.loop.simulate import COLUMNS, RunSpec, run

ROOT = Path(__file__).resolve().parent.parent
SCENARIO2 = ROOT / "scenarios" / "scenario2.yaml"

BASE = """\
study: {name: arms}
defaults:
  plant: reduced
  preset: paper-scenario2
  envelope: paper-scenario2
  faults: {case: 2}
  disturbance: {kind: paper}
  time: {duration_s: 60.0}
runs:
  - {name: smc_ppc, controller: smc_ppc}
  - {name: smc, controller: smc}
"""

SMALL = """\
campaign: {name: small, description: two arms and five dispersions}
base: base.yaml
samples: 12
seed: 11
dispersions:
  elevator.lambda: {uniform: {low: 0.5, high: 1.0}}
  elevator.t_loe_s: {choice: {values: [20.0, 30.0]}}
  throttle.bias.amplitude: {normal: {mean: 0.4, std: 0.05}}
  uncertainty.Cm: {normal: {mean: 1.0, std: 0.05, low: 0.85, high: 1.15}}
  initial.dh: {uniform: {low: -3.0, high: 3.0}}
"""


def mfv(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "mfv_jsb.cli", *args], capture_output=True,
                          text=True, timeout=600, cwd=cwd)


def write_campaign(folder: Path, text: str = SMALL, base: str = BASE, name: str = "c.yaml") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "base.yaml").write_text(base)
    path = folder / name
    path.write_text(text)
    return path


def rows_of(campaign_dir: Path) -> list[dict[str, str]]:
    with open(campaign_dir / "results.csv", newline="") as fh:
        return sorted(csv.DictReader(fh), key=lambda r: (int(r["sample"]), r["arm"]))


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """The small campaign flown by one local worker: the reference rows."""
    d = tmp_path_factory.mktemp("small")
    path = write_campaign(d)
    proc = mfv("campaign", str(path), "--workers", "1", "--out", str(d / "out"))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return path, d / "out" / "small", rows_of(d / "out" / "small")


# --------------------------------------------------------------------------- draws and schema

def test_draws_depend_on_seed_index_and_name_only(tmp_path):
    c = load_campaign(write_campaign(tmp_path))
    more = SMALL.replace("dispersions:\n", "dispersions:\n  disturbance.scale: {uniform: {low: 0.5, high: 1.5}}\n")
    c2 = load_campaign(write_campaign(tmp_path, more, name="c2.yaml"))
    for i in (0, 5, 11):
        a, b = c.draws(i), c2.draws(i)
        assert {k: b[k] for k in a} == a          # another parameter leaves these draws alone
        assert a == c.draws(i)                   # and a draw is a pure function
    assert c.draws(0) != c.draws(1)
    assert sample_seed(11, 3) == sample_seed(11, 3) != sample_seed(12, 3)
    assert {c.draws(i)["elevator.t_loe_s"] for i in range(12)} <= {20.0, 30.0}
    spec = c.specs(4)[0]
    d = c.draws(4)
    assert spec.faults.elevator.lambda_ == d["elevator.lambda"]
    assert spec.faults.throttle.bias.amplitude == d["throttle.bias.amplitude"]
    assert spec.scales == {"Cm": d["uncertainty.Cm"]} and spec.h0_offset == d["initial.dh"]
    assert set(PARAMETERS) >= {f"uncertainty.{k}" for k in SCALE_NAMES}


@pytest.mark.parametrize("name", ["campaign-scenario2.yaml", "campaign-example.yaml"])
def test_shipped_campaigns_load(name):
    c = load_campaign(ROOT / "scenarios" / name)
    assert c.arms and c.dispersions and {r.plant for r in c.study.runs} == {"reduced"}
    assert c.samples == (1000 if name == "campaign-scenario2.yaml" else 50)
    out = mfv("list").stdout
    assert "campaigns:\n" in out and f"  {name}" in out.split("campaigns:")[1]


def test_wilson_interval_known_values():
    lo, hi = wilson(5, 10)
    assert (lo, hi) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert wilson(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert wilson(10, 10)[1] == 1.0 and all(math.isnan(x) for x in wilson(0, 0))


@pytest.mark.parametrize("n", [1, 7, 40, 400, 1000])
@pytest.mark.parametrize("confidence", [0.9, 0.95, 0.99])
def test_wilson_interval_is_scipy_s(n, confidence):
    from scipy.stats import binomtest
    for k in sorted({0, 1, n // 3, n // 2, n - 1, n} & set(range(n + 1))):
        ci = binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
        lo, hi = wilson(k, n, confidence)
        assert lo == pytest.approx(0.0 if k == 0 else ci.low, abs=1e-14)
        assert hi == pytest.approx(1.0 if k == n else ci.high, abs=1e-14)


BAD = [
    ("dispersions:\n  elevator.lamda: 0.5\n", "dispersions.elevator.lamda", "did you mean 'elevator.lambda'"),
    ("dispersions:\n  elevator.lambda: {uniform: {low: 0.9, high: 0.5}}\n", "high", "must be > low"),
    ("dispersions:\n  elevator.lambda: {normal: {mean: 0.8, std: 0.1}}\n", "elevator.lambda",
     "outside the parameter's range"),
    ("dispersions:\n  uncertainty.CL: {gauss: {mean: 1, std: 0.1}}\n", "uncertainty.CL.gauss",
     "unknown distribution"),
    ("dispersions:\n  elevator.t_loe_s: {choice: {values: []}}\n", "values", "non-empty list"),
    ("dispersions: {}\n", "dispersions", "at least one"),
    # realism intensities: ranges, and an effect no arm has on (BASE is the ideal profile)
    ("dispersions:\n  realism.sensors.noise_scale: {uniform: {low: -1.0, high: 1.0}}\n",
     "realism.sensors.noise_scale", "outside the parameter's range"),
    ("dispersions:\n  realism.engine.time_constant_s: 0.0\n", "realism.engine.time_constant_s",
     "must be in [0.01, 10] s"),
    # issue 21, item 5: a dispersion of a realism intensity stays inside the value's documented range
    ("dispersions:\n  realism.turbulence.scale: {uniform: {low: 0.0, high: 1e300}}\n",
     "realism.turbulence.scale", "highest value 1e+300 is outside the parameter's range: must be in [0, 10]"),
    ("dispersions:\n  realism.sensors.V.bias: {normal: {mean: 0.0, std: 0.1}}\n",
     "realism.sensors.V.bias", "lowest value -inf is outside the parameter's range"),
    ("dispersions:\n  realism.turbulence.scale: 1.0\n", "dispersions.realism.turbulence.scale",
     "no arm of base.yaml has realism turbulence on"),
]


@pytest.mark.parametrize("dispersions, field, problem", BAD)
def test_bad_campaign_is_one_line_exit_2_nothing_written(tmp_path, dispersions, field, problem, cli_here):
    head = SMALL.split("dispersions:")[0]
    path = write_campaign(tmp_path, head + dispersions)
    proc = cli_here("campaign", str(path), "--out", str(tmp_path / "out"))
    assert proc.returncode == 2, proc.stdout + proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert str(path) in lines[0] and field in lines[0] and problem in lines[0], lines[0]
    assert "(line " in lines[0]
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("edit, where, problem", [
    (("samples: 12", "samples: 0"), "samples", "must be >= 1"),
    (("base: base.yaml", "base: nowhere.yaml"), "base", "no such scenario file"),
    (("seed: 11", "seed: -1"), "seed", "must be >= 0"),
])
def test_bad_top_level_fields(tmp_path, edit, where, problem, cli_here):
    path = write_campaign(tmp_path, SMALL.replace(*edit))
    proc = cli_here("campaign", str(path), "--out", str(tmp_path / "out"))
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert f": {where}: " in proc.stderr and problem in proc.stderr, proc.stderr
    assert not (tmp_path / "out").exists()


def test_bad_base_scenario_is_named_by_its_own_file(tmp_path, cli_here):
    path = write_campaign(tmp_path, base=BASE.replace("controller: smc}", "controller: smk}"))
    proc = cli_here("campaign", str(path), "--out", str(tmp_path / "out"))
    assert proc.returncode == 2, proc.stderr
    assert "base.yaml: runs[1].controller: unknown controller 'smk'" in proc.stderr
    assert not (tmp_path / "out").exists()


def test_scheduler_without_the_extra_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)     # import distributed -> ImportError
    with pytest.raises(C.CampaignError, match=r"mfv-jsb\[cluster\]"):
        C.make_executor(None, "tcp://127.0.0.1:1")


# --------------------------------------------------------------------------- executors

@pytest.fixture(scope="module")
def dask_address():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                       dashboard_address=None)
    yield cluster.scheduler_address
    cluster.close()


def test_same_rows_with_one_worker_two_workers_and_dask(small, tmp_path, dask_address):
    path, _, reference = small
    assert len(reference) == 12 * 2
    assert len({(r["sample"], r["arm"]) for r in reference}) == 24
    for name, extra in (("two", ["--workers", "2"]), ("dask", ["--scheduler", dask_address])):
        # [choice] the rows are what is compared; the summary figures are drawn here either way
        proc = mfv("campaign", str(path), *extra, "--out", str(tmp_path / name), "--no-figures")
        assert proc.returncode == 0, proc.stdout + proc.stderr
        assert rows_of(tmp_path / name / "small") == reference, name


def test_a_summary_without_figures_leaves_none_of_an_earlier_one(small, tmp_path):
    import shutil
    path, d, reference = small
    copy = tmp_path / "copy"
    shutil.copytree(d, copy)
    assert any((copy / "figures").iterdir())
    written = summary.write_summary(load_campaign(path), copy, reference, draw=False)
    assert not list((copy / "figures").iterdir()) and all(p.exists() for p in written)
    md = (copy / "summary.md").read_text()
    assert "## Figures" not in md and "figures/" not in md and "## Worst samples" in md
    assert json.loads((copy / "summary.json").read_text())["figures"] == []


def test_summary_figures_forked_are_the_files_drawn_in_order(small, tmp_path):
    path, d, reference = small
    campaign = load_campaign(path)
    rows = [summary.typed(r) for r in reference]
    forked = summary.figures(campaign, rows, tmp_path / "a", workers=2)
    serial = summary.figures(campaign, rows, tmp_path / "b", workers=1)
    assert [p.name for p in forked] == [p.name for p in serial]
    names = ["max_errors_hist"] + [f"vs_{n}" for n in ("elevator.lambda", "elevator.t_loe_s",
                                                      "throttle.bias.amplitude", "uncertainty.Cm", "initial.dh")]
    assert [p.name for p in forked] == [f"{n}{ext}" for n in names for ext in (".png", ".pdf")]
    assert sorted(x.name for x in (tmp_path / "a").iterdir()) == sorted(p.name for p in forked)
    for p, q in zip(forked, serial):
        assert p.read_bytes() == q.read_bytes(), p.name          # forked or in order, the same files
        assert p.read_bytes() == (d / "figures" / p.name).read_bytes()   # and the command's own


def test_summary_is_the_same_bytes_whatever_order_the_rows_finished_in(small, tmp_path):
    # Workers finish samples in any order; the summary takes them in (sample, arm) order, so its
    # tables and figures (overlapping markers blend in drawing order) depend on the results only.
    path, _, reference = small
    campaign = load_campaign(path)
    shuffled = [reference[i] for i in np.random.default_rng(3).permutation(len(reference))]
    a = summary.write_summary(campaign, tmp_path / "a", reference)
    b = summary.write_summary(campaign, tmp_path / "b", shuffled)
    assert [p.name for p in a] == [p.name for p in b]
    for p, q in zip(a, b):
        assert p.read_bytes() == q.read_bytes(), p.name


def test_existing_campaign_needs_resume_and_the_same_files(small, tmp_path):
    path, d, _ = small
    proc = mfv("campaign", str(path), "--out", str(d.parent))
    assert proc.returncode == 2 and "--resume" in proc.stderr
    other = write_campaign(tmp_path, SMALL.replace("seed: 11", "seed: 12"))
    proc = mfv("campaign", str(other), "--out", str(d.parent), "--resume")
    assert proc.returncode == 2 and "different campaign" in proc.stderr, proc.stderr
    proc = mfv("campaign", str(path), "--out", str(d.parent), "--resume")   # complete: nothing to do
    assert proc.returncode == 0 and "12/12 samples, 24 rows (0 now" in proc.stdout, proc.stdout


def test_stopped_and_resumed_campaign_has_every_sample_once(small, tmp_path):
    path, _, reference = small
    out = tmp_path / "out"
    proc = mfv("campaign", str(path), "--workers", "2", "--out", str(out), "--max-samples", "5", "--no-figures")
    assert proc.returncode == 0 and "7 samples to go" in proc.stdout, proc.stdout + proc.stderr
    d = out / "small"
    assert len(rows_of(d)) == 10
    with open(d / "results.csv", "a") as fh:        # an interruption mid-row
        fh.write("7,smc,smc,reduced,123,ok,flew 60 s,0.7")
    proc = mfv("campaign", str(path), "--workers", "2", "--out", str(out), "--resume", "--no-figures")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert rows_of(d) == reference
    text = (d / "results.csv").read_text()
    assert text.endswith("\n") and len(text.splitlines()) == 1 + 24


def test_a_failing_head_start_does_not_fail_the_campaign(small, tmp_path):
    # the head start is called once, while the workers fly; what it raises is dropped (the
    # command does the same work again when it needs it), as with map_forked's
    path, _, reference = small
    calls = []

    def head_start():
        calls.append(1)
        raise ImportError("dropped: a head start only")
    outcome = C.fly_campaign(load_campaign(path), tmp_path, workers=2, max_samples=2,
                             while_flying=head_start)
    assert calls == [1] and outcome.written == 4
    assert rows_of(outcome.campaign_dir) == [r for r in reference if int(r["sample"]) < 2]


def test_diverging_and_failing_samples_are_rows(tmp_path):
    text = SMALL.split("dispersions:")[0].replace("samples: 12", "samples: 10") + (
        "dispersions:\n"
        "  elevator.lambda: {choice: {values: [1.0, 0.0]}}\n"   # 0: the elevator is lost at 20 s
        "  elevator.t_loe_s: 20.0\n"
        "  elevator.bias.amplitude: 0.2\n"                       # rad, from 50 s
        "  uncertainty.CL: {choice: {values: [1.0, 1.0, 1.0, 0.3]}}\n")  # 0.3: no trim exists
    path = write_campaign(tmp_path, text)
    proc = mfv("campaign", str(path), "--workers", "2", "--out", str(tmp_path / "out"), "--no-figures")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    d = tmp_path / "out" / "small"
    rows = rows_of(d)
    assert len(rows) == 20
    status = {(int(r["sample"]), r["arm"]): r for r in rows}
    errors = [r for r in rows if r["status"] == "error"]
    assert errors and all(r["uncertainty.CL"] == "0.3" and "TrimError" in r["message"] for r in errors)
    lost = [r for r in rows if r["uncertainty.CL"] == "1.0" and r["elevator.lambda"] == "0.0"]
    assert lost and all(r["status"] not in ("ok", "error") for r in lost), [r["status"] for r in lost]
    assert any(r["status"] == "ok" for r in status.values())
    s = json.loads((d / "summary.json").read_text())
    for arm in ("smc_ppc", "smc"):
        c = s["arms"][arm]["compliance"]["guaranteed"]["both"]
        assert c["n"] == 10 - sum(r["status"] == "error" for r in rows if r["arm"] == arm)
    assert len(s["failures"]) == sum(r["status"] != "ok" for r in rows)


# --------------------------------------------------------------------------- scale: both plants

def _shipped(tmp_path: Path, samples: int, plant: str) -> Path:
    text = (ROOT / "scenarios" / "campaign-scenario2.yaml").read_text()
    text = text.replace("samples: 1000", f"samples: {samples}").replace(
        "base: scenario2.yaml", f"base: {SCENARIO2}").replace("plant: reduced", f"plant: {plant}")
    path = tmp_path / f"campaign-{plant}.yaml"
    path.write_text(text)
    return path


#: [choice] (issue 23, a suite that stays short) 40 reduced samples still fly 8 chunks on the 2
#: workers as 200 did (``runner._chunk_size``: about 4 a slot) and 6 JSBSim samples one chunk each;
#: the summary's worst-5 lists need 5 samples and the rerun sample 3; the compliance rate > 0.95
#: now means at most 1 of 40 samples out (was 9 of 200).
@pytest.fixture(scope="module", params=[("reduced", 40), ("jsbsim", 6)], ids=["reduced-40", "jsbsim-6"])
def big(request, tmp_path_factory):
    plant, n = request.param
    tmp = tmp_path_factory.mktemp(plant)
    # [choice] the summary's 17 figures drawn for the reduced campaign only: the same code draws
    # them from the rows whatever the plant, and they were about half of the JSBSim fixture's time
    figures = [] if plant == "reduced" else ["--no-figures"]
    proc = mfv("campaign", str(_shipped(tmp, n, plant)), "--workers", "2", "--out", str(tmp / "out"),
               *figures)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return plant, n, tmp / "out" / "campaign-scenario2"


def test_shipped_campaign_finishes_with_its_summary(big):
    plant, n, d = big
    rows = rows_of(d)
    assert len(rows) == 3 * n and {r["plant"] for r in rows} == {plant}
    s = json.loads((d / "summary.json").read_text())
    assert s["samples_done"] == n and set(s["arms"]) == {"smc", "smc_rl", "smc_ppc"}
    for arm, a in s["arms"].items():
        for band in ("plotted", "guaranteed"):
            c = a["compliance"][band]["both"]
            lo, hi = c["ci95"]
            assert c["n"] == n and lo <= c["rate"] <= hi, (arm, band, c)
        p = a["percentiles"]["max_abs_e1_deg"]
        assert p["p50"] <= p["p90"] <= p["p99"] <= p["p100"]
        assert len(a["worst"]["max_abs_e2"]) == 5
    # SMC+PPC keeps e1 inside +-mu1 in the paper's Scenario 2; under these dispersions too.
    assert s["arms"]["smc_ppc"]["compliance"]["plotted"]["e1"]["rate"] > 0.95
    md = (d / "summary.md").read_text()
    assert "Wilson" in md and "## Worst samples" in md
    if plant == "jsbsim":                                        # flown with --no-figures
        assert not (d / "figures").exists() and "## Figures" not in md and s["figures"] == []
        return
    figs = {p.name for p in (d / "figures").glob("*.png")}
    assert "max_errors_hist.png" in figs and "vs_uncertainty.CL.png" in figs and len(figs) == 17
    # each PNG has its vector copy beside it, and nothing else is there
    assert {p.name for p in (d / "figures").iterdir()} == figs | {f[:-4] + ".pdf" for f in figs}
    assert set(s["figures"]) == figs and "## Figures" in md


def test_rerun_reproduces_a_sample(big, tmp_path):
    plant, _, d = big
    sample = 3
    proc = mfv("rerun", str(d), str(sample))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "matches the campaign rows" in proc.stdout
    out = d / "rerun" / f"sample-{sample}"
    rows = {r["arm"]: r for r in rows_of(d) if r["sample"] == str(sample)}
    for arm, row in rows.items():
        m = json.loads((out / arm / "metrics.json").read_text())
        assert m["status"] == row["status"]
        for key in ("max_abs_e1_deg", "max_abs_e2", "max_abs_h_err"):
            assert m[key] == float(row[key]), (arm, key)
        assert m["rms_e1_deg"] == pytest.approx(float(row["rms_e1_deg"]), rel=1e-12)
        assert m["envelope"]["e2"]["plotted"] == pytest.approx(float(row["frac_plotted_e2"]), abs=1e-12)
        header = (out / arm / "timeseries.csv").read_text().splitlines()[0].split(",")
        pose = ["lat_deg", "lon_deg", "roll_deg", "heading_deg"] if plant == "jsbsim" else []
        assert header[:len(COLUMNS)] == list(COLUMNS)            # the contract columns first
        n = len(header) - len(pose)                              # a JSBSim run logs its pose last
        assert header[n - 2:n] == ["breached1", "breached2"] and header[n:] == pose   # after the judged flags
    assert (out / "summary.md").exists() and any((out / "figures").iterdir())
    info = json.loads((out / "rerun.json").read_text())
    assert info["matches"] and info["seed"] == int(rows["smc"]["seed"])
    # the arms flown one after another in this process give the same files (the default flies
    # them in forked workers)
    # [choice] without figures: they are drawn here from the same runs either way
    serial = tmp_path / "serial"
    proc = mfv("rerun", str(d), str(sample), "--workers", "1", "--out", str(serial), "--no-figures")
    assert proc.returncode == 0 and "matches the campaign rows" in proc.stdout, proc.stdout + proc.stderr
    assert not (serial / f"sample-{sample}" / "figures").exists()
    assert "## Figures" not in (serial / f"sample-{sample}" / "summary.md").read_text()
    for arm in rows:
        for name in ("timeseries.csv", "events.json"):
            assert (serial / f"sample-{sample}" / arm / name).read_bytes() == (out / arm / name).read_bytes()


SCALES = {"CL": 0.9, "CD": 1.2, "Cm": 1.15, "CL_de": 0.8, "CD_de": 1.1, "Cm_de": 0.85}


def test_jsbsim_honours_the_same_uncertainty_factors(aero_data, paper_model):
    """The agreement of tests/test_jsbsim_plant.py with every factor away from 1 (same tolerances)."""
    plant = J.JSBSimPlant(scales=SCALES)
    for name, k in SCALES.items():
        assert plant.props.get(f"uncertainty/{name}-scale") == k
    plant.reset(paper_model.trim(50.0, 3000.0, 0.0))
    model = ReducedModel(aero_data, g=plant.effective_gravity(), scales=SCALES)
    nominal = ReducedModel(aero_data, g=plant.effective_gravity())
    states = [(40.0, -2.0, 0.0, -5.0, 0.2, -0.1), (50.0, 3.0, 0.5, 0.0, 0.8, 0.0),
              (60.0, 6.0, 1.0, 3.0, 0.5, 0.1), (50.0, 0.0, 0.3, 2.0, 0.6, 0.05)]
    worst = J.rate_differences(plant, model, states)
    moved = max(abs(model.derivatives((V, math.radians(a), math.radians(a), q, 3000.0),
                                      (math.radians(de), thr), xi)[3]
                    - nominal.derivatives((V, math.radians(a), math.radians(a), q, 3000.0),
                                          (math.radians(de), thr), xi)[3])
                for V, a, xi, de, thr, q in states)
    assert worst[0] < 1e-8 and worst[1] < 1.5e-5 and worst[2] < 1e-5, worst
    assert moved > 1e-2                       # the factors change the dynamics well beyond that
    tj, tr = J.trim(50.0, 3000.0, 0.5, scales=SCALES), model.trim(50.0, 3000.0, 0.5)
    assert math.degrees(abs(tj.alpha - tr.alpha)) < 0.05 and abs(tj.throttle - tr.throttle) < 0.005
    assert J.JSBSimPlant().props.get("uncertainty/CL-scale") == 1.0      # default: nominal


def test_run_spec_scales_on_both_paths_and_offsets():
    ppc = preset("smc_ppc", "paper-scenario2")
    spec = RunSpec(name="s", plant="reduced", controller="smc_ppc", params=ppc,
                   envelopes=(ppc.attitude, ppc.velocity), faults=paper_case(2), duration_s=20.0,
                   plant_scales=(("CL", 0.9), ("Cm_de", 1.1)), V0_offset=0.2, h0_offset=-2.0)
    r = run(spec)
    b = run_batch([spec], log_every=1)
    for c in COLUMNS:
        np.testing.assert_array_equal(b.logs[c][0], r.series[c], err_msg=c)
    assert r.series["V"][0] == pytest.approx(50.2) and r.series["h"][0] == pytest.approx(2998.0)
    assert r.series["e2"][0] == pytest.approx(0.2)
    j = run(RunSpec(**{**spec.__dict__, "plant": "jsbsim"}))
    assert j.ok and abs(j.series["alpha_deg"][0] - r.series["alpha_deg"][0]) < 0.05
    with pytest.raises(ValueError, match="unknown plant scale"):
        RunSpec(name="s", plant="reduced", controller="smc_ppc", params=ppc,
                envelopes=(ppc.attitude, ppc.velocity), plant_scales=(("CLx", 1.0),))


# --------------------------------------------------------------------------- bad input (issue 10)

def _one_line_exit_2(proc) -> str:
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    return lines[0]


@pytest.mark.parametrize("damage, fragment", [
    (lambda d: (d / "manifest.json").write_text("{not json"), "manifest.json: damaged, not readable JSON"),
    (lambda d: (d / "manifest.json").write_text('{"campaign": "small"}'), "damaged, missing samples"),
    (lambda d: (d / "manifest.json").write_text("[1, 2]"), "damaged, missing campaign"),
    (lambda d: (d / "manifest.json").unlink(), "not a campaign folder (no manifest.json)"),
    (lambda d: (d / "results.csv").unlink(), "results.csv: missing"),
    (lambda d: (d / "results.csv").write_bytes(b"\xff\xfe\x00garbage\n"), "results.csv: cannot read it"),
    (lambda d: (d / "campaign.yaml").unlink(), "campaign.yaml: (file): no such file"),
])
def test_rerun_of_a_damaged_campaign_folder_is_one_line(small, tmp_path, damage, fragment, cli_here):
    import shutil
    _, d, _ = small
    copy = tmp_path / "small"
    shutil.copytree(d, copy)
    damage(copy)
    before = sorted(copy.rglob("*"))
    line = _one_line_exit_2(cli_here("rerun", str(copy), "3"))
    assert fragment in line, line
    assert sorted(copy.rglob("*")) == before


@pytest.mark.parametrize("content", ["{not json", '{"campaign": "small"}'])
def test_resume_into_a_damaged_campaign_folder_is_one_line(small, tmp_path, content, cli_here):
    import shutil
    path, d, _ = small
    shutil.copytree(d, tmp_path / "out" / "small")
    (tmp_path / "out" / "small" / "manifest.json").write_text(content)
    line = _one_line_exit_2(cli_here("campaign", str(path), "--out", str(tmp_path / "out"), "--resume"))
    assert "manifest.json: damaged" in line, line


@pytest.mark.parametrize("address, fragment", [
    ("::not an address::", "--scheduler ::not an address::: no Dask scheduler answers there"),
    ("tcp://127.0.0.1:9", "no Dask scheduler answers there"),        # nothing listens on port 9
])
def test_scheduler_that_does_not_parse_or_answer_leaves_nothing(tmp_path, address, fragment, cli_here,
                                                               monkeypatch):
    pytest.importorskip("distributed")
    from mfv_jsb.campaign import runner
    # [choice] answered here with a 2 s wait, not the shipped 10 s: nothing listens on port 9,
    # so the wait's length changes nothing but the suite's time
    monkeypatch.setattr(runner, "SCHEDULER_TIMEOUT", "2s")
    path = write_campaign(tmp_path)
    line = _one_line_exit_2(cli_here("campaign", str(path), "--scheduler", address, "--out", str(tmp_path / "out")))
    assert fragment in line, line
    assert not (tmp_path / "out" / "small").exists()               # no half-made campaign to block the next run


@pytest.mark.parametrize("edit, base_edit, fragment", [
    (("samples: 12", "samples: 1000000000"), None, "give 2,000,000,000 rows (samples x arms): more than the cap 200,000"),
    (("samples: 12", "samples: 100000"), ("duration_s: 60.0", "{duration_s: 60.0, dt_plant_s: 0.001}"),
     "give 12,000,000,000 plant steps"),
])
def test_campaign_work_is_estimated_and_capped(tmp_path, edit, base_edit, fragment, cli_here):
    base = BASE if base_edit is None else BASE.replace("time: {duration_s: 60.0}", "time: " + base_edit[1])
    path = write_campaign(tmp_path, SMALL.replace(*edit), base=base)
    line = _one_line_exit_2(cli_here("validate", str(path)))
    assert fragment in line and ": samples: " in line and "(line 3)" in line, line


def test_base_that_is_not_a_scenario_is_not_echoed(tmp_path, cli_here):
    path = write_campaign(tmp_path, SMALL.replace("base: base.yaml", "base: /etc/passwd"))
    if not Path("/etc/passwd").is_file():
        pytest.skip("no /etc/passwd here")
    line = _one_line_exit_2(cli_here("campaign", str(path), "--out", str(tmp_path / "out")))
    assert line.startswith("mfv-jsb campaign: /etc/passwd: ") and "root:" not in line, line
    assert not (tmp_path / "out").exists()


# --------------------------------------------------------------------------- workers: fork or spawn

JSBSIM_SMALL = SMALL.replace("samples: 12", "samples: 4").replace("name: small", "name: jsb")


def test_jsbsim_campaign_rows_equal_single_fresh_runs_of_the_same_samples(tmp_path):
    """Rows flown by two (forked) workers, each flying several samples with its memoised trims
    and once-parsed aircraft, equal bitwise a fresh run of each arm alone with the study's own
    metrics (``study.metrics_of``, fault events included)."""
    from mfv_jsb.studies.study import metrics_of

    path = write_campaign(tmp_path, JSBSIM_SMALL,
                          BASE.replace("plant: reduced", "plant: jsbsim").replace("60.0", "20.0"))
    proc = mfv("campaign", str(path), "--workers", "2", "--out", str(tmp_path / "out"), "--no-figures")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rows = rows_of(tmp_path / "out" / "jsb")
    campaign = load_campaign(path)
    assert len(rows) == 8 and {r["plant"] for r in rows} == {"jsbsim"}
    J._trim.cache_clear()
    for r in rows:
        spec = next(s for s in campaign.specs(int(r["sample"])) if s.name == r["arm"])
        m = metrics_of(run(spec))
        for k in ("max_abs_e1_deg", "max_abs_e2", "rms_e1_deg", "rms_e2", "de_min_deg",
                  "throttle_max", "alpha_max_deg", "max_abs_h_err", "max_abs_h_err_after_70s"):
            assert r[k] == C._cell(float("nan") if m[k] is None else m[k]), (r["sample"], r["arm"], k)
        assert r["frac_guaranteed_e1"] == C._cell(m["envelope"]["e1"]["guaranteed"])
        assert r["frac_plotted_e2"] == C._cell(m["envelope"]["e2"]["plotted"])
        assert int(r["steps"]) == m["steps"] and r["status"] == m["status"]


_START_METHOD = """
import sys, threading
from mfv_jsb.campaign.runner import _start_method
first = _start_method()
if sys.argv[1] == "warm":                       # the warm-up before forking launches no threads
    from mfv_jsb.campaign.runner import warm_jsbsim_arms
    from mfv_jsb.campaign.spec import load_campaign
    warm_jsbsim_arms(load_campaign(sys.argv[2], plant_override="jsbsim"))
    print(first, _start_method())
elif sys.argv[1] == "thread":
    stop = threading.Event()
    threading.Thread(target=stop.wait).start()
    print(first, _start_method())
    stop.set()
else:
    import numba
    import numpy as np

    @numba.njit(parallel=True)
    def total(x):
        s = 0.0
        for i in numba.prange(x.size):
            s += x[i]
        return s

    total(np.ones(1000))                      # launches numba's threading layer
    print(first, _start_method())
"""


@pytest.mark.skipif(not hasattr(__import__("os"), "fork"), reason="needs os.fork")
@pytest.mark.parametrize("then, after", [("thread", "spawn"), ("numba", "spawn"), ("warm", "fork")])
def test_workers_are_forked_only_while_forking_is_safe(then, after):
    campaign = str(ROOT / "scenarios" / "campaign-scenario2.yaml")
    proc = subprocess.run([sys.executable, "-c", _START_METHOD, then, campaign], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["fork", after]
