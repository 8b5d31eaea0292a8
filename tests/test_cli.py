"""The mfv-jsb command end to end: the paper's two studies on JSBSim, their files, bad input."""

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

ROOT = Path(__file__).resolve().parent.parent
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def mfv(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "mfv_jsb.cli", *args], capture_output=True,
                          text=True, timeout=600, cwd=cwd)


@pytest.fixture(scope="module", params=["scenario1", "scenario2"])
def study(request, tmp_path_factory):
    out = tmp_path_factory.mktemp("runs")
    proc = mfv("run", str(ROOT / "scenarios" / f"{request.param}.yaml"), "--out", str(out))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    d = out / request.param
    runs = {p.name: json.loads((p / "metrics.json").read_text())
            for p in sorted(d.iterdir()) if (p / "metrics.json").exists()}
    return request.param, d, runs, proc


def test_every_run_ok_with_its_files(study):
    name, d, runs, _ = study
    assert len(runs) == (5 if name == "scenario1" else 3)
    for run, m in runs.items():
        assert m["status"] == "ok", run
        for f in ("timeseries.csv", "metrics.json", "scenario.resolved.yaml", "events.json"):
            assert (d / run / f).stat().st_size > 0
        header = (d / run / "timeseries.csv").read_text().splitlines()[0].split(",")
        assert header[:20] == ["t", "V", "alpha_deg", "theta_deg", "q_dps", "h", "xi", "V_d", "h_d",
                               "theta_d_deg", "e1_deg", "e2", "mu1_deg", "mu2", "s1", "s2",
                               "de_cmd_deg", "de_deg", "throttle_cmd", "throttle"]
        resolved = (d / run / "scenario.resolved.yaml").read_text()
        assert "jsbsim_version" in resolved and "package_version" in resolved and "seed" in resolved


def test_inputs_within_limits_and_altitude_tracked(study):
    _, _, runs, _ = study
    for run, m in runs.items():
        assert -20.0 <= m["de_min_deg"] and m["de_max_deg"] <= 20.0, run
        assert 0.0 <= m["throttle_min"] and m["throttle_max"] <= 1.0, run
        # After 70 s (10 s after the climb ends) altitude is held: measured 1.45 m for SMC+PPC
        # and 5.6 m for the baselines, whose guidance gain k_p is 4x smaller (Table 5).
        bound = 3.0 if run.startswith("case") or run == "smc_ppc" else 10.0
        assert m["max_abs_h_err_after_70s"] < bound, (run, m["max_abs_h_err_after_70s"])


def test_smc_ppc_inside_the_guaranteed_band(study):
    _, _, runs, _ = study
    ppc = {k: v for k, v in runs.items() if k.startswith("case") or k == "smc_ppc"}
    assert ppc
    for run, m in ppc.items():
        assert m["envelope"]["e1"]["guaranteed"] == 1.0, run
        assert m["envelope"]["e2"]["guaranteed"] == 1.0, run
        assert m["envelope"]["e1"]["plotted"] == 1.0, run   # e1 also stays inside +-mu1


def test_orderings_as_they_come_out(study):
    """Scenario 1: the healthy case 1 tracks best. Scenario 2: the controller comparison on this
    model, recorded as measured (the summary says so).

    Scenario 2 pitch: SMC+PPC best (0.146 deg) as in the paper, but SMC-RL (2.87) is worse than
    SMC (2.21), against the paper. Speed: SMC+PPC is the worst (0.150 m/s vs 0.015 for SMC): with
    delta = 100 its velocity law acts like a gain k2 = 5 on e2, too weak against the 0.44
    throttle bias at 50 s (steady e2 ~ g2 * 0.44 / k2 = 0.15 m/s), and it leaves +-mu2.
    """
    name, d, runs, _ = study
    e1 = {k: m["max_abs_e1_deg"] for k, m in runs.items()}
    e2 = {k: m["max_abs_e2"] for k, m in runs.items()}
    if name == "scenario1":
        assert min(e1, key=e1.get) == "case1" and min(e2, key=e2.get) == "case1"
        return
    assert e1["smc_ppc"] < e1["smc"] < e1["smc_rl"]
    assert e2["smc"] < e2["smc_rl"] < e2["smc_ppc"]
    text = (d / "summary.md").read_text()
    assert "this study agrees" in text and "CONTRADICTS" in text
    assert "SMC-RL is WORSE" in text


def test_summary_tables_and_figures(study):
    name, d, _, _ = study
    md = (d / "summary.md").read_text()
    data = json.loads((d / "summary.json").read_text())
    assert "Paper reports / this study" in md and data
    expected = range(3, 10) if name == "scenario1" else range(10, 16)
    figs = sorted((d / "figures").glob("*.png"))
    numbers = {int(p.name[3:5]) for p in figs if p.name.startswith("fig")}
    assert numbers == set(expected)
    for p in figs:
        assert p.read_bytes()[:8] == PNG_MAGIC, p
        img = imread(p)
        # the distinct colours, each pixel packed into one integer (the PNG's 8-bit channels, exact):
        # [choice] np.unique(axis=0) over the rows took 2-6 s a figure, this 0.05 s
        packed = np.zeros(img.shape[:2], dtype=np.uint32)
        for c in range(img.shape[-1]):
            packed = (packed << 8) | np.rint(img[..., c] * 255).astype(np.uint32)
        assert img.std() > 0.02 and len(np.unique(packed)) > 20, p


def test_piped_output_has_no_progress_bar(study):
    _, _, _, proc = study
    assert "\r" not in proc.stderr and "[#" not in proc.stderr


BAD = [
    ("start outside speed limits", "study: {name: x}\nruns:\n  - {name: a, controller: smc_ppc, plant: reduced,"
     " speed_limits: {V_min: 60}}\n", "runs[0].references.speed.V0 / runs[0].speed_limits.V_min"),
    ("no initial trim", "study: {name: x}\nruns:\n  - {name: a, controller: smc_ppc, plant: reduced}\n"
     "  - {name: b, controller: smc_ppc, plant: reduced, references: {speed: {V0: 21}}}\n",
     "runs[1].references.speed.V0"),
    ("starts underground", "study: {name: x}\nruns:\n  - {name: a, controller: smc_ppc, plant: reduced,"
     " initial: {dh: -3000}}\n", "runs[0].references.altitude.h0 + initial.dh"),
    ("unknown key", "study: {name: x}\nrunz: []\n", "runz"),
    ("wrong type", "study: {name: x}\nruns:\n  - {name: a, controller: smc_ppc, time: {duration_s: abc}}\n",
     "duration_s"),
    ("lambda out of range", "study: {name: x}\nruns:\n  - name: a\n    controller: smc_ppc\n"
     "    faults: {elevator: {lambda: 1.5}}\n", "lambda"),
    ("yaml syntax", "study: {name: x\nruns: [\n", "line"),
]


@pytest.mark.parametrize("label, text, field", BAD, ids=[b[0] for b in BAD])
def test_bad_input_exit_2_one_line_nothing_written(tmp_path, label, text, field, cli_here):
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    out = tmp_path / "out"
    proc = cli_here("run", str(f), "--out", str(out))
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr
    assert "bad.yaml" in lines[0] and field in lines[0]
    assert not out.exists()


def test_missing_file_and_validate(tmp_path, cli_here):
    proc = cli_here("run", str(tmp_path / "nope.yaml"), "--out", str(tmp_path / "o"))
    assert proc.returncode == 2 and "nope.yaml" in proc.stderr
    assert not (tmp_path / "o").exists()
    ok = cli_here("validate", str(ROOT / "scenarios" / "example.yaml"))
    assert ok.returncode == 0, ok.stderr


def test_list_shows_presets_and_scenarios(cli_here):
    proc = cli_here("list")
    assert proc.returncode == 0
    assert "paper-scenario1" in proc.stdout and "strict" in proc.stdout
    assert "scenario2.yaml" in proc.stdout


def test_validate_accepts_campaign_files(tmp_path, cli_here):
    ok = cli_here("validate", str(ROOT / "scenarios" / "campaign-scenario2.yaml"))
    assert ok.returncode == 0 and "campaign" in ok.stdout, ok.stderr
    bad = tmp_path / "c.yaml"
    bad.write_text("campaign: {name: x}\n")
    proc = cli_here("validate", str(bad))
    assert proc.returncode == 2 and "c.yaml" in proc.stderr and "base" in proc.stderr


def test_throttle_bias_reading_explains_the_speed_error(tmp_path):
    """Sensitivity: with case 2's throttle bias read as 0.5 % (not 50 %) of full throttle, SMC+PPC's
    speed error falls from 0.150 to 0.113 m/s (measured, reduced plant) and stays inside +-mu2
    99 % of the time; what remains is the throttle saturating at the start of the climb."""
    from mfv_jsb.studies.scenario import load_study
    from mfv_jsb.studies.study import fly_study
    out = fly_study(load_study(ROOT / "scenarios" / "scenario2-bias-percent.yaml", "reduced"), tmp_path,
                    figures=False)
    m = out.metrics["smc_ppc"]
    assert out.all_ok
    assert m["max_abs_e2"] < 0.13
    assert m["envelope"]["e2"]["plotted"] > 0.95
    assert m["envelope"]["e1"]["plotted"] == 1.0


# --------------------------------------------------------------------------- bad input, every subcommand
# In-process (main() returns the exit code; argparse's exit is a SystemExit): an uncaught exception
# would fail the test with its traceback.

SMALL = ("study: {name: small}\ndefaults: {plant: reduced, controller: smc_ppc, time: {duration_s: 2}}\n"
         "runs:\n  - {name: a}\n")


def refused(capsys, *args: str) -> str:
    """Run ``mfv-jsb args`` in this process; assert exit 2 and one stderr line; return it."""
    from mfv_jsb.cli import main
    try:
        code = main(list(args))
    except SystemExit as exc:
        code = exc.code
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert code == 2, (code, captured.out, captured.err)
    assert len(lines) == 1 and "Traceback" not in captured.err, captured.err
    return lines[0]


@pytest.mark.parametrize("args, fragment", [
    (["modes", "--xi", "5"], "--xi: must be in [0, 1], got 5"),
    (["modes", "--h", "1e6"], "--h: is above the standard-atmosphere table"),
    (["trim", "--h", "200000"], "--h: is above the standard-atmosphere table"),
    (["trim", "--V", "-3"], "--V: must be > 0 m/s"),
    (["trim", "--xi", "nan"], "--xi: must be in [0, 1]"),
    (["trim", "--V", "15"], "no trim"),
    (["modes", "--V", "400", "--xi", "0"], "no trim"),             # default --out runs/modes: not made
    (["validate", "/dev/zero"], "/dev/zero: (file): larger than 1 MB"),
    (["run", "/dev/zero"], "larger than 1 MB"),
    (["timestep", "--factors", "100000"], "--factors: must be a whole number from 1 to 1000"),
    (["timestep", "--factors", "1000"], "at --factors 1000: more than the caps"),
    (["bench", "--reps", "0"], "--reps: must be a whole number from 1"),
    (["campaign", "c.yaml", "--workers", "0"], "--workers: must be a whole number from 1"),
    (["rerun", "nowhere", "x"], "argument sample"),
    (["rerun", "nowhere", "0"], "not a campaign folder"),
    (["rerun", "nowhere", "0", "--workers", "0"], "--workers: must be a whole number from 1"),
    (["run", "scenario1.yaml", "--duration", "0"], "--duration: expected a positive number of seconds"),
    (["run", "scenario1.yaml", "--duration", "nan"], "--duration: expected a positive number of seconds"),
    (["run", "scenario1.yaml", "--duration", "abc"], "argument --duration: invalid float value"),
    (["run", "scenario1.yaml", "--duration", "0.015"],
     "--duration 0.015 (runs[0].time.duration_s): must be a whole number of control steps"),
    (["list", "extra"], "unrecognized arguments"),
    (["fly"], "invalid choice"),
])
def test_bad_options_are_one_line_exit_2(capsys, tmp_path, monkeypatch, args, fragment):
    monkeypatch.chdir(tmp_path)
    line = refused(capsys, *args)
    assert fragment in line, line
    assert list(tmp_path.iterdir()) == []                      # nothing written


def _out_cases(tmp_path):
    a_file = tmp_path / "a-file"
    a_file.write_text("x")
    return {"a file": a_file, "under a file": a_file / "sub", "under /proc": Path("/proc/mfv-jsb-test")}


@pytest.mark.parametrize("case", ["a file", "under a file", "under /proc"])
@pytest.mark.parametrize("command", ["run", "timestep", "campaign", "modes"])
def test_out_folder_that_cannot_be_written_is_refused_before_flying(capsys, tmp_path, case, command):
    study = tmp_path / "s.yaml"
    study.write_text(SMALL)
    campaign = tmp_path / "c.yaml"
    campaign.write_text("campaign: {name: c}\nbase: s.yaml\nsamples: 2\ndispersions: {disturbance.scale: 1}\n")
    out = _out_cases(tmp_path)[case]
    before = sorted(tmp_path.rglob("*"))
    args = {"run": ["run", str(study)], "timestep": ["timestep", str(study)],
            "campaign": ["campaign", str(campaign)], "modes": ["modes", "--xi", "0"]}[command]
    line = refused(capsys, *args, "--out", str(out))
    assert "--out" in line and "cannot write there" in line, line
    assert sorted(tmp_path.rglob("*")) == before               # no run flew, nothing written


def test_read_only_out_folder_is_refused(capsys, tmp_path):
    import os
    if os.geteuid() == 0:
        pytest.skip("root writes into read-only folders; the /proc and file cases cover the check")
    study = tmp_path / "s.yaml"
    study.write_text(SMALL)
    ro = tmp_path / "ro"
    ro.mkdir(mode=0o555)
    line = refused(capsys, "run", str(study), "--out", str(ro))
    assert "cannot write there" in line and not list(ro.iterdir())


def test_plant_both_when_every_run_stops_at_its_first_step(tmp_path):
    """Both plants breach the strict funnel at t = 0 (a 4 m/s start offset): the comparison says
    there is nothing to compare instead of failing on a missing series (KeyError 'theta_deg')."""
    study = tmp_path / "s.yaml"
    study.write_text("study: {name: stops}\ndefaults: {controller: smc_ppc, preset: strict, "
                     "time: {duration_s: 2}}\nruns:\n  - {name: a, initial: {dV: 4}}\n")
    proc = mfv("run", str(study), "--plant", "both", "--out", str(tmp_path / "o"))
    assert proc.returncode == 1, proc.stderr                  # the runs ended early
    assert "Traceback" not in proc.stderr
    assert "nothing to compare" in proc.stdout
    doc = json.loads((tmp_path / "o" / "compare" / "stops" / "compare.json").read_text())
    assert doc["runs"]["a"]["samples"] == 0


def test_no_figures_writes_everything_else_and_complete(tmp_path):
    """--no-figures (scripted sweeps): data, summaries and complete.json, no figures anywhere
    (the drawn overlays and study figures are checked in test_compare and test_plots)."""
    study = tmp_path / "s.yaml"
    study.write_text(SMALL)
    bare = tmp_path / "bare"
    proc = mfv("run", str(study), "--plant", "both", "--no-figures", "--out", str(bare))
    assert proc.returncode == 0, proc.stderr
    assert not list(bare.rglob("*.png")) and not list(bare.rglob("*.pdf"))
    for plant in ("jsbsim", "reduced"):
        d = bare / plant / "small"
        assert (d / "complete.json").exists() and (d / "a" / "timeseries.csv").exists()
        assert "## Figures" not in (d / "summary.md").read_text()
        assert json.loads((d / "summary.json").read_text())["figures"] == []
    assert json.loads((bare / "compare" / "small" / "compare.json").read_text())["runs"]["a"]["figures"] == []


def test_duration_shortens_every_longer_run_and_is_recorded(tmp_path):
    """--duration 0.5: run a (2 s) flies 0.5 s, run b (0.3 s) keeps its own; the resolved files
    say what flew."""
    import yaml
    study = tmp_path / "s.yaml"
    study.write_text(SMALL + "  - {name: b, time: {duration_s: 0.3}}\n")
    proc = mfv("run", str(study), "--duration", "0.5", "--no-figures", "--out", str(tmp_path / "o"))
    assert proc.returncode == 0, proc.stderr
    for run, seconds in (("a", 0.5), ("b", 0.3)):
        d = tmp_path / "o" / "small" / run
        assert yaml.safe_load((d / "scenario.resolved.yaml").read_text())["run"]["time"]["duration_s"] == seconds
        t = np.loadtxt(d / "timeseries.csv", delimiter=",", skiprows=1, usecols=0)
        assert t[-1] == pytest.approx(seconds) and len(t) == round(seconds / 0.01) + 1


def test_help_text_on_every_option_and_positional():
    from mfv_jsb.cli import _parser
    p = _parser()
    sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
    missing = [f"{name} {a.dest}" for name, sp in sub.choices.items() for a in sp._actions
               if not a.help or a.help == argparse.SUPPRESS]
    missing += [a.dest for a in p._actions if not a.help]
    assert not missing, missing


def test_verbose_after_the_subcommand_and_version(capsys):
    from mfv_jsb.cli import main
    import mfv_jsb
    assert main(["list", "-v"]) == 0 and "presets:" in capsys.readouterr().out
    proc = subprocess.run([sys.executable, "-m", "mfv_jsb", "--version"], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stdout.strip() == f"mfv-jsb {mfv_jsb.__version__}"


def test_list_into_a_closed_pipe_is_quiet():
    proc = subprocess.Popen([sys.executable, "-m", "mfv_jsb", "list"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    proc.stdout.close()                                        # the reader is gone before it writes
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 0 and err == "", err


def test_program_started_with_stdout_closed_ends_cleanly():
    # `mfv-jsb list >&-`: Python sets sys.stdout to None; the exit's flush must not trip on it.
    proc = subprocess.run([sys.executable, "-m", "mfv_jsb", "list"], stderr=subprocess.PIPE,
                          text=True, preexec_fn=lambda: os.close(1), timeout=120)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr


def test_bare_name_finds_a_shipped_scenario(capsys, tmp_path, monkeypatch):
    from mfv_jsb.cli import main
    monkeypatch.chdir(tmp_path)
    assert main(["validate", "scenario2-bias-percent.yaml"]) == 0
    assert "ok, study" in capsys.readouterr().out
