"""A study's runs flown in forked workers (``mfv-jsb run --workers``): the same files as one after
another, run order kept, a worker's failure surfacing as it would here, no worker left behind."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mfv_jsb.results.forked import per_job_workers

ROOT = Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")

#: Scenario 2's three controllers (three compiled loops), shortened.
SHORT = """
study: {name: short, description: scenario2 shortened}
seed: 0
defaults:
  preset: paper-scenario2
  envelope: paper-scenario2
  faults: {case: 2}
  disturbance: {kind: paper}
  morphing: {kind: linear, t_start_s: 1.0, t_end_s: 3.0}
  time: {duration_s: DURATION, dt_plant_s: 0.01, dt_control_s: 0.01}
runs:
  - {name: smc, controller: smc}
  - {name: smc_rl, controller: smc_rl}
  - {name: smc_ppc, controller: smc_ppc}
"""

#: Runs the command in this process after patching the study's ``run`` and ``write_run``: each
#: run's pid goes to PIDS/<run>; a run named in FAIL raises KIND; one named in HANG sleeps.
_DRIVER = """
import os, sys, time
from pathlib import Path
import mfv_jsb.studies.study as S
from mfv_jsb.cli import main
from mfv_jsb.vehicle.model import TrimError

pids, fail, kind, hang = Path(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4]
fly = S.run

def run(spec, *rest):
    if spec.duration_s == 0.0:         # the parent's warm-up before forking (study.warm_up)
        return fly(spec, *rest)
    (pids / spec.name).write_text(str(os.getpid()))
    if spec.name == fail:
        raise {"TrimError": TrimError, "ValueError": ValueError}[kind](f"boom in {spec.name}")
    if spec.name == hang:
        time.sleep(120)
    return fly(spec, *rest)

S.run = run
sys.exit(main(sys.argv[5:]))
"""


def _scenario(tmp_path: Path, duration: float) -> Path:
    path = tmp_path / "short.yaml"
    path.write_text(SHORT.replace("DURATION", str(duration)))
    return path


def _driver(tmp_path: Path, *args: str, fail: str = "-", kind: str = "ValueError", hang: str = "-"):
    pids = tmp_path / "pids"
    pids.mkdir(parents=True, exist_ok=True)
    return [sys.executable, "-c", _DRIVER, str(pids), fail, kind, hang, *args], pids


#: Entries that hold the clock (wall times, UTC stamps): they differ from one flight to the next.
CLOCK = {"wall_s", "started_utc", "finished_utc"}


def _without_clock(data):
    if isinstance(data, dict):
        return {k: _without_clock(v) for k, v in data.items() if k not in CLOCK}
    if isinstance(data, list):
        return [_without_clock(v) for v in data]
    return data


def _files(folder: Path) -> dict[str, bytes | object]:
    """Every file below ``folder``: its bytes, or for JSON its content without the clock entries
    (and not the lock, which holds the writer's pid)."""
    out = {}
    for p in sorted(folder.rglob("*")):
        if p.is_file() and p.name != ".lock":
            rel = p.relative_to(folder).as_posix()
            out[rel] = _without_clock(json.loads(p.read_bytes())) if p.suffix == ".json" else p.read_bytes()
    return out


def test_a_study_flies_one_process_per_run_by_default(tmp_path, monkeypatch):
    import mfv_jsb.studies.study as S
    from mfv_jsb.studies.scenario import load_study

    asked = []

    def recorder(fn, items, workers=None, **kwargs):
        asked.append((len(items), workers))
        raise KeyboardInterrupt                      # stop before anything flies

    monkeypatch.setattr(S, "map_forked", recorder)
    study = load_study(_scenario(tmp_path, 1.0))
    for given in (None, 1, 2):
        with pytest.raises(KeyboardInterrupt):
            S.fly_study(study, tmp_path / "out", workers=given, force=True)
    assert asked == [(3, per_job_workers(3)), (3, 1), (3, 2)]


def test_parallel_files_equal_serial_files_on_both_plants(tmp_path):
    scenario = _scenario(tmp_path, 4.0)
    parallel = []                                     # the default: one process per run
    outs = {}
    for tag, extra in (("serial", ["--workers", "1"]), ("parallel", parallel)):
        # [choice] --no-figures: the figures are drawn here from the runs' results either way
        # (forked or in order, the same bytes: tests/test_plots.py); they took 14 of its 17 s
        cmd, pids = _driver(tmp_path / tag, "run", str(scenario), "--plant", "both",
                            "--out", str(tmp_path / tag / "out"), "--no-figures")
        proc = subprocess.run(cmd + extra, capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, proc.stdout + proc.stderr
        flew = {int(p.read_text()) for p in pids.iterdir()}
        outs[tag] = proc.stdout.replace(str(tmp_path / tag), "OUT"), flew
        assert (tmp_path / tag / "out" / "reduced" / "short" / "complete.json").exists()
    (serial_out, serial_pids), (parallel_out, parallel_pids) = outs["serial"], outs["parallel"]
    assert len(serial_pids) == 1 and len(parallel_pids) >= 2          # here / in forked workers
    assert parallel_out == serial_out                                 # the per-run lines, in order
    assert [ln.split(":")[0] for ln in serial_out.splitlines()[:3]] == \
        ["short/smc [jsbsim]", "short/smc_rl [jsbsim]", "short/smc_ppc [jsbsim]"]
    a, b = _files(tmp_path / "serial" / "out"), _files(tmp_path / "parallel" / "out")
    assert sorted(a) == sorted(b)
    assert {k.split("/")[0] for k in a} == {"jsbsim", "reduced", "compare"}
    assert any(k.endswith("timeseries.csv") for k in a) and any(k.startswith("compare/") for k in a)
    assert [k for k in a if a[k] != b[k]] == []


@pytest.mark.parametrize("kind, code", [("ValueError", 1), ("TrimError", 2)])
def test_a_run_failing_in_a_worker_fails_the_study_as_it_does_here(tmp_path, kind, code):
    # a bug (traceback, exit 1) and a known error (one line, exit 2): the same with either path
    scenario = _scenario(tmp_path, 1.0)
    seen = {}
    for workers in ("1", "2"):
        out = tmp_path / f"w{workers}"
        cmd, pids = _driver(out, "run", str(scenario), "--plant", "reduced", "--out", str(out / "runs"),
                            "--workers", workers, fail="smc_rl", kind=kind)
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        assert proc.returncode == code, proc.stderr
        last = proc.stderr.strip().splitlines()[-1]
        assert last.endswith("boom in smc_rl"), proc.stderr
        assert "short/" not in proc.stdout                          # no per-run lines
        assert not (out / "runs" / "short" / "complete.json").exists()
        assert (out / "runs" / "short" / "smc" / "metrics.json").exists()  # the run before it
        seen[workers] = last
        if kind == "TrimError":
            assert "Traceback" not in proc.stderr
    assert seen["1"] == seen["2"]


def _alive(pid: int) -> bool:
    """True while ``pid`` runs (a zombie, dead but not yet reaped, counts as alive: not reaped)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def test_an_interrupt_leaves_no_worker_behind(tmp_path):
    scenario = _scenario(tmp_path, 1.0)
    cmd, pids = _driver(tmp_path, "run", str(scenario), "--plant", "reduced", "--out",
                        str(tmp_path / "runs"), "--workers", "2", hang="smc")
    # [choice] the child starts with Ctrl-C at its default, as from a terminal: in the full suite
    # under .ci/run (xdist) the child did not act on SIGINT, twice, never when run alone; no test
    # changes the worker's ignored signals (checked after every test), so it is what the child
    # inherits there; the default set in the child (before exec) fixes it. A third time (12-21)
    # the Ctrl-C landed in fork's own hooks, where Python drops it: forked.forking holds it now
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 120.0
        while not (pids / "smc").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        worker = int((pids / "smc").read_text())
        assert worker != proc.pid and _alive(worker)
        proc.send_signal(signal.SIGINT)                           # this process only, not its workers
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130 and "interrupted" in err and "Traceback" not in err   # one line (issue 21)
    assert not _alive(worker)                                     # killed and reaped
    assert not (tmp_path / "runs" / "short" / "complete.json").exists()


@pytest.mark.parametrize("value", ["0", "-1", "two"])
def test_a_bad_workers_value_is_one_line_and_writes_nothing(tmp_path, value):
    proc = subprocess.run([sys.executable, "-m", "mfv_jsb.cli", "run", "scenario2.yaml", "--out",
                           str(tmp_path / "runs"), "--workers", value],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "--workers" in proc.stderr
    assert not (tmp_path / "runs").exists()
