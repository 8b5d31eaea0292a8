"""The machine around a run (issue 21, item 6): a full disk, an interrupted ``run --workers 2``,
a bad ``MFV_JSB_ROOT``, ``--out ""`` and absurd ``--workers`` are each one line with the
documented exit code, and leave no worker and no completion record behind."""

import contextlib
import errno
import io
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mfv_jsb.cli import main, max_workers
from mfv_jsb.results import atomic
from mfv_jsb.results.outdir import COMPLETE
from test_trust import _alive, _children          # /proc readers (tests/ is on sys.path)

ROOT = Path(__file__).resolve().parent.parent


def study(folder: Path, plant: str = "reduced", duration: float = 5.0, runs: int = 2) -> Path:
    path = folder / "s.yaml"
    path.write_text(f"study: {{name: s}}\ndefaults:\n  plant: {plant}\n  controller: smc_ppc\n"
                    f"  preset: paper-scenario2\n  time: {{duration_s: {duration}}}\nruns:\n"
                    + "".join(f"  - name: r{i}\n" for i in range(runs)))
    return path


def cli(*args: str) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(list(args))
        except SystemExit as exc:
            code = exc.code
    return code, err.getvalue()


def mfv(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mfv_jsb", *args], capture_output=True, text=True,
                          timeout=600, env={**os.environ, **(env or {})})


def one_line(proc: subprocess.CompletedProcess, code: int, *needles: str) -> None:
    assert proc.returncode == code, proc.stdout + proc.stderr
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr, proc.stderr
    for n in needles:
        assert n in proc.stderr, proc.stderr


# ----------------------------------------------------------------------------- a full disk

def test_a_full_disk_is_one_line_naming_the_file_exit_1_and_no_completion_record(tmp_path, monkeypatch):
    """The atomic writer's write fails with ENOSPC on the third file: before, a traceback."""
    calls = []
    real = os.fsync

    def fsync(fd):
        calls.append(fd)
        if len(calls) == 3:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd)
    monkeypatch.setattr(atomic.os, "fsync", fsync)
    out = tmp_path / "out"
    code, err = cli("run", str(study(tmp_path)), "--out", str(out), "--workers", "1", "--no-figures")
    assert code == 1, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith(f"mfv-jsb run: cannot write {out / 's'}") and "No space left on device" in lines[0]
    assert not (out / "s" / COMPLETE).exists()
    assert not list(out.rglob("*.tmp"))                        # the half-written file was removed


def _tmpfs(where: Path, size: str):
    where.mkdir()
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({proc.stderr.strip()})")
    return where


@pytest.mark.skipif(not sys.platform.startswith("linux") or os.geteuid() != 0, reason="mounts a tmpfs (root)")
def test_a_really_full_disk_on_the_command_line(tmp_path):
    """A 64 kB tmpfs as --out: the run's time series does not fit."""
    disk = _tmpfs(tmp_path / "disk", "64k")
    try:
        proc = mfv("run", str(study(tmp_path, duration=20.0, runs=1)), "--out", str(disk), "--workers", "1",
                   "--no-figures")
        one_line(proc, 1, "cannot write", "No space left on device", str(disk / "s"))
        assert not (disk / "s" / COMPLETE).exists()
    finally:
        subprocess.run(["umount", str(disk)], check=False)


# ----------------------------------------------------------------------------- interrupts

def _from_a_terminal(*args: str) -> subprocess.Popen:
    """``mfv-jsb ARGS`` in a session of its own, with Ctrl-C at its default, as from a terminal
    (tests/test_study_workers.py says why: under .ci/run's xdist the child did not act on SIGINT)."""
    return subprocess.Popen([sys.executable, "-m", "mfv_jsb", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def _interrupt(proc: subprocess.Popen, workers: list[int], group: bool) -> tuple[str, str, list[int]]:
    """Ctrl-C to ``proc`` (``group``: to every process of its group, as a terminal sends it); its
    stdout, stderr, and the ``workers`` that outlived it (killed after being listed)."""
    (os.killpg if group else os.kill)(proc.pid, signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    left = [w for w in workers if _alive(w)]
    for w in left:
        os.kill(w, signal.SIGKILL)
    return stdout, stderr, left


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("group", [False, True], ids=["parent", "process group"])
def test_an_interrupted_run_with_two_workers_is_one_line_exit_130_and_no_worker_left(tmp_path, group):
    out = tmp_path / "out"
    proc = _from_a_terminal("run", str(study(tmp_path, "jsbsim", 140.0, 4)), "--out", str(out),
                            "--workers", "2", "--no-figures")
    t0 = time.monotonic()
    while len(_children(proc.pid)) < 2 and proc.poll() is None and time.monotonic() - t0 < 300:
        time.sleep(0.05)
    assert proc.poll() is None, proc.communicate()
    workers = _children(proc.pid)
    time.sleep(0.5)                                   # flying, not starting
    stdout, stderr, left = _interrupt(proc, workers, group)
    assert proc.returncode == 130, stdout + stderr
    assert stderr.count("\n") == 1 and "Traceback" not in stderr, stderr
    assert stderr.startswith(f"mfv-jsb run: interrupted; {out / 's'} is incomplete")
    assert not left, f"workers {left} outlived the interrupt"
    assert not (out / "s" / COMPLETE).exists()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_an_interrupted_campaign_is_one_line_exit_130_and_no_worker_left(tmp_path):
    # Ctrl-C in a terminal (the whole process group) while the campaign's fork pool flies: its
    # workers restore the Ctrl-C the pool was forked under (forked.pool_worker_start)
    text = (ROOT / "scenarios" / "campaign-scenario2.yaml").read_text().replace(
        "base: scenario2.yaml", f"base: {ROOT / 'scenarios' / 'scenario2.yaml'}")
    (tmp_path / "c.yaml").write_text(text)
    out = tmp_path / "out"
    proc = _from_a_terminal("campaign", str(tmp_path / "c.yaml"), "--plant", "jsbsim", "--max-samples", "200",
                            "--workers", "2", "--out", str(out))
    t0 = time.monotonic()
    while not (out / "campaign-scenario2" / "results.csv").exists() and proc.poll() is None \
            and time.monotonic() - t0 < 300:
        time.sleep(0.05)
    workers = _children(proc.pid)
    time.sleep(1.0)                                   # flying
    stdout, stderr, left = _interrupt(proc, workers, group=True)
    assert proc.returncode == 130, stdout + stderr
    assert len(workers) >= 2 and not left, (workers, left)      # the pool (and any helper of it)
    assert stderr.count("\n") == 1 and "Traceback" not in stderr, stderr
    assert stderr.startswith("mfv-jsb campaign: interrupted; the rows written are kept"), stderr


# ----------------------------------------------------------------------------- bad settings

@pytest.mark.parametrize("args", [["list"], ["validate", "scenario2.yaml"], ["trim"]])
def test_a_bad_mfv_jsb_root_is_one_line_exit_2(tmp_path, args):
    one_line(mfv(*args, env={"MFV_JSB_ROOT": str(tmp_path / "nowhere")}), 2,
             f"MFV_JSB_ROOT='{tmp_path / 'nowhere'}': no aircraft/mfv/mfv.xml there")


@pytest.mark.parametrize("command", ["run", "campaign", "tune", "timestep", "modes"])
def test_an_empty_out_is_one_line_exit_2(tmp_path, command):
    args = [command] + ([] if command == "modes" else [str(study(tmp_path))])
    before = sorted(os.listdir(tmp_path))
    proc = subprocess.run([sys.executable, "-m", "mfv_jsb", *args, "--out", ""], capture_output=True, text=True,
                          timeout=300, cwd=tmp_path)
    one_line(proc, 2, "--out: expected a folder, got an empty name")
    assert sorted(os.listdir(tmp_path)) == before             # nothing written in the current folder


@pytest.mark.parametrize("command", ["run", "campaign", "tune", "rerun"])
def test_absurd_workers_are_one_line_exit_2(command):
    args = {"rerun": ["rerun", "nowhere", "0"]}.get(command, [command, "x.yaml"])
    t0 = time.monotonic()
    proc = mfv(*args, "--workers", "100000")
    one_line(proc, 2, f"--workers: must be a whole number from 1 to {max_workers()}, got 100000")
    assert time.monotonic() - t0 < 60                           # before: campaign did not answer in 120 s
