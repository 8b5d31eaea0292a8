"""Results you can trust (issue 10, part 3): completion records, the folder policy, one writer per
folder, campaign workers that die with their parent. The issue's findings are reproduced with
real processes: a study killed after its first run in a folder holding another study, two
``mfv-jsb run`` on one ``--out``, a study named like a campaign, a killed campaign parent."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mfv_jsb.results.outdir import COMPLETE, LOCK, MARKER, FolderError, claim, read_complete
from mfv_jsb.studies.scenario import parse_study
from mfv_jsb.studies.study import fly_study


def study_yaml(name: str, runs: list[str], plant: str = "reduced", duration: float = 5.0) -> str:
    return (f"study: {{name: {name}}}\ndefaults:\n  plant: {plant}\n  controller: smc_ppc\n"
            f"  preset: paper-scenario2\n  time: {{duration_s: {duration}}}\nruns:\n"
            + "".join(f"  - name: {r}\n" for r in runs))


CAMPAIGN = """\
campaign: {{name: {name}}}
base: base.yaml
plant: {plant}
samples: {samples}
seed: 3
dispersions:
  elevator.lambda: {{uniform: {{low: 0.6, high: 1.0}}}}
"""


def mfv(*args, **kw):
    return subprocess.run([sys.executable, "-m", "mfv_jsb.cli", *args], capture_output=True,
                          text=True, timeout=600, **kw)


def start(*args):
    return subprocess.Popen([sys.executable, "-m", "mfv_jsb.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def wait_for(predicate, timeout=300.0, what="condition"):
    t0 = time.monotonic()
    while not predicate():
        if time.monotonic() - t0 > timeout:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.02)


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def one_line_refusal(proc, *needles):
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr, proc.stderr
    for n in needles:
        assert n in proc.stderr, proc.stderr


def snapshot(d: Path) -> dict[str, bytes]:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*"))
            if p.is_file() and p.name != LOCK}


# ----------------------------------------------------------------------------- completion record

def test_complete_json_is_written_last_and_names_every_run(tmp_path):
    out = fly_study(parse_study(__import__("yaml").safe_load(study_yaml("s", ["a", "b"]))), tmp_path)
    rec = read_complete(out.study_dir)
    assert rec["kind"] == "study" and rec["name"] == "s" and rec["all_ok"] is True
    assert {k: v["status"] for k, v in rec["runs"].items()} == {"a": "ok", "b": "ok"}
    assert rec["package_version"] and rec["finished_utc"] >= rec["started_utc"]
    newest = max(p.stat().st_mtime_ns for p in out.study_dir.rglob("*") if p.is_file()
                 and p.name not in (LOCK,))
    assert (out.study_dir / COMPLETE).stat().st_mtime_ns == newest


@pytest.mark.parametrize("workers", [1, 2])
def test_interrupted_study_in_another_studys_folder_leaves_nothing_old(tmp_path, workers):
    """In process: study 'shared' (runs a, b) complete, then a different study of the same name
    (runs c, d) interrupted after its first run: only c is there, and no completion record.
    With two workers (where this process may fork) d may have flown beside c: c is there,
    nothing old, no completion record."""
    import yaml
    first = parse_study(yaml.safe_load(study_yaml("shared", ["a", "b"])))
    fly_study(first, tmp_path)

    def stop_after_first(i, n, r):
        raise KeyboardInterrupt

    second = parse_study(yaml.safe_load(study_yaml("shared", ["c", "d"])))
    with pytest.raises(KeyboardInterrupt):
        fly_study(second, tmp_path, progress=stop_after_first, workers=workers)
    d = tmp_path / "shared"
    names = sorted(p.name for p in d.iterdir())
    if workers == 1:
        assert names == sorted([".lock", MARKER, "c"])
    else:
        assert names in (sorted([".lock", MARKER, "c"]), sorted([".lock", MARKER, "c", "d"]))
    assert read_complete(d) is None


def test_a_run_folder_cut_short_is_cleared_and_a_users_folder_stays(tmp_path):
    """What a run's worker killed mid-write leaves (a folder with only a temporary file, or an
    empty one) is a previous study's and goes; a folder with anything else in it stays."""
    from mfv_jsb.studies.study import clear_previous
    (tmp_path / "y").mkdir()
    (tmp_path / "y" / ".timeseries.csv.0a1b2c3d4e5f.tmp").write_text("t,V\n0,")
    (tmp_path / "z").mkdir()
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / ".timeseries.csv.0a1b2c3d4e5f.tmp").write_text("")
    (tmp_path / "mine" / "notes.txt").write_text("keep")
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "metrics.json").write_text("{}")
    clear_previous(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine"]
    assert (tmp_path / "mine" / "notes.txt").read_text() == "keep"


def test_killed_study_after_its_first_run_is_incomplete_and_clean(tmp_path):
    """The issue's finding with real processes: SIGKILL after the first run of a different
    study in the same --out. Before: one run new, the rest, summary and figures old, nothing
    marking it. Now: the old study's files are gone, there is no complete.json, and the
    kernel released the lock, so the next run proceeds."""
    out = tmp_path / "out"
    old = write(tmp_path / "old.yaml", study_yaml("shared", ["a", "b", "c"]))
    assert mfv("run", str(old), "--out", str(out)).returncode == 0
    d = out / "shared"
    assert read_complete(d) is not None and (d / "summary.md").exists()
    new = write(tmp_path / "new.yaml", study_yaml("shared", ["x", "y", "z"], plant="jsbsim",
                                                  duration=140.0))
    p = start("run", str(new), "--out", str(out))
    wait_for(lambda: (d / "x" / "events.json").exists() or p.poll() is not None, what="run x")
    p.kill()
    p.wait()
    assert p.returncode == -signal.SIGKILL, "the study finished before it could be killed"
    left = {q.name for q in d.iterdir()}
    assert not left & {"a", "b", "c", "summary.md", "summary.json", "figures", COMPLETE}, left
    assert read_complete(d) is None
    proc = mfv("run", str(old), "--out", str(out), "--no-figures")   # not locked by the dead process
    assert proc.returncode == 0, proc.stderr
    assert set(read_complete(d)["runs"]) == {"a", "b", "c"}
    assert not {"x", "y", "z"} & {q.name for q in d.iterdir()}


# ----------------------------------------------------------------------------- one writer

def test_second_writer_is_refused_while_the_first_runs(tmp_path):
    """Two `mfv-jsb run` on one --out: the second exits 2 with one line while the first holds
    the lock; the first finishes with a complete, consistent folder."""
    out = tmp_path / "out"
    f = write(tmp_path / "s.yaml", study_yaml("busy", ["a", "b", "c"], plant="jsbsim",
                                              duration=140.0))
    first = start("run", str(f), "--out", str(out))
    lock = out / "busy" / LOCK
    wait_for(lambda: (lock.exists() and lock.read_text().strip() == str(first.pid))
             or first.poll() is not None, what="the first writer's lock")
    second = mfv("run", str(f), "--out", str(out))
    assert first.poll() is None, "the first run ended before the second started"
    one_line_refusal(second, "being written by another mfv-jsb process", f"pid {first.pid}")
    assert first.wait(timeout=600) == 0, first.stderr.read()
    rec = read_complete(out / "busy")
    summary = json.loads((out / "busy" / "summary.json").read_text())
    assert set(rec["runs"]) == set(summary["runs"]) == {"a", "b", "c"}


def test_claim_refuses_a_held_folder_in_process(tmp_path):
    with claim(tmp_path / "d", "study", "d"):
        with pytest.raises(FolderError, match="being written by another"):
            with claim(tmp_path / "d", "study", "d"):
                pass
    with claim(tmp_path / "d", "study", "d"):      # released
        pass


# ----------------------------------------------------------------------------- folder policy

@pytest.fixture(scope="module")
def campaign_dir(tmp_path_factory):
    """A small finished campaign named 'clash' in OUT/clash."""
    tmp = tmp_path_factory.mktemp("campaign")
    write(tmp / "base.yaml", study_yaml("arms", ["p"], duration=10.0))
    c = write(tmp / "c.yaml", CAMPAIGN.format(name="clash", plant="reduced", samples=3))
    proc = mfv("campaign", str(c), "--workers", "1", "--out", str(tmp / "out"))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return tmp, tmp / "out" / "clash"


def test_campaign_records_completion_only_when_complete(campaign_dir, tmp_path):
    tmp, d = campaign_dir
    rec = read_complete(d)
    assert rec["kind"] == "campaign" and rec["samples_done"] == 3 and rec["rows"] == 3
    assert rec["statuses"] == {"ok": 3}
    part = tmp_path / "out"
    c = tmp / "c.yaml"
    assert mfv("campaign", str(c), "--workers", "1", "--out", str(part), "--max-samples", "1",
               "--no-figures").returncode == 0
    assert read_complete(part / "clash") is None and (part / "clash" / "summary.md").exists()
    assert mfv("campaign", str(c), "--workers", "1", "--out", str(part), "--resume",
               "--no-figures").returncode == 0
    assert read_complete(part / "clash")["rows"] == 3


def test_study_named_like_a_campaign_cannot_overwrite_it(campaign_dir, tmp_path):
    tmp, d = campaign_dir
    before = snapshot(d)
    f = write(tmp_path / "s.yaml", study_yaml("clash", ["a"]))
    for extra in ((), ("--force",)):
        one_line_refusal(mfv("run", str(f), "--out", str(d.parent), *extra),
                         "holds the results of the campaign 'clash'")
    assert snapshot(d) == before


def test_campaign_named_like_a_study_cannot_overwrite_it(tmp_path):
    out = tmp_path / "out"
    f = write(tmp_path / "s.yaml", study_yaml("clash", ["a"]))
    assert mfv("run", str(f), "--out", str(out)).returncode == 0
    before = snapshot(out / "clash")
    write(tmp_path / "base.yaml", study_yaml("arms", ["p"], duration=10.0))
    c = write(tmp_path / "c.yaml", CAMPAIGN.format(name="clash", plant="reduced", samples=2))
    for extra in ((), ("--resume",)):
        one_line_refusal(mfv("campaign", str(c), "--workers", "1", "--out", str(out), *extra),
                         "holds the results of the study 'clash'")
    assert snapshot(out / "clash") == before


def test_unmarked_folder_needs_force_and_keeps_foreign_files(tmp_path):
    out = tmp_path / "out"
    write(out / "mine" / "notes.txt", "a user's file")
    write(out / "mine" / "old" / "metrics.json", "{}")        # a run folder of an older study
    f = write(tmp_path / "s.yaml", study_yaml("mine", ["a"]))
    proc = mfv("run", str(f), "--out", str(out))
    one_line_refusal(proc, "not an mfv-jsb study's", "--force")
    assert sorted(p.name for p in (out / "mine").iterdir()) == ["notes.txt", "old"]  # untouched
    proc = mfv("run", str(f), "--out", str(out), "--force", "--no-figures")
    assert proc.returncode == 0, proc.stderr
    names = {p.name for p in (out / "mine").iterdir()}
    assert "notes.txt" in names and "old" not in names and read_complete(out / "mine")


def test_plant_both_refuses_before_flying_either(tmp_path):
    """--plant both with the second study folder not writable as a study: nothing flown."""
    out = tmp_path / "out"
    write(out / "reduced" / "two" / "results.csv", "x\n")          # a campaign's file
    f = write(tmp_path / "s.yaml", study_yaml("two", ["a"]))
    one_line_refusal(mfv("run", str(f), "--plant", "both", "--out", str(out)), "campaign")
    assert not (out / "jsbsim").exists()


# ----------------------------------------------------------------------------- workers die with the parent

def _children(pid: int) -> list[int]:
    kids = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                stat = (p / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                kids.append(int(p.name))
    return kids


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_campaign_workers_exit_when_the_parent_is_killed(tmp_path):
    write(tmp_path / "base.yaml", study_yaml("arms", ["p", "q"], duration=140.0))
    c = write(tmp_path / "c.yaml", CAMPAIGN.format(name="long", plant="jsbsim", samples=400))
    out = tmp_path / "out"
    parent = start("campaign", str(c), "--workers", "2", "--out", str(out))
    results = out / "long" / "results.csv"

    def workers():
        # forked workers carry the parent's command line, spawned ones spawn_main's: every child
        # but multiprocessing's resource tracker (spawn only)
        return [k for k in _children(parent.pid) if "resource_tracker" not in _cmdline(k)]
    wait_for(lambda: (len(workers()) == 2 and results.exists()
                      and results.read_text().count("\n") >= 2) or parent.poll() is not None,
             what="two workers flying")
    assert parent.poll() is None, parent.stderr.read()
    pids = workers()
    assert all(_alive(p) for p in pids)
    os.kill(parent.pid, signal.SIGKILL)
    parent.wait()
    t0 = time.monotonic()
    while any(_alive(p) for p in pids) and time.monotonic() - t0 < 5.0:
        time.sleep(0.05)
    alive = [p for p in pids if _alive(p)]
    for p in alive:                                 # do not leave them behind if the test fails
        os.kill(p, signal.SIGKILL)
    assert not alive, f"workers {alive} outlived their parent by 5 s"
