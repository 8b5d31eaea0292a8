"""Jobs shared out to forked workers (results/forked.py): every job runs once, a free worker takes
the next one, failures surface."""

from __future__ import annotations

import os
import time

import pytest

from mfv_jsb.results.forked import MAX_WORKERS_PER_CORE, cores, default_workers, per_job_workers, run_forked

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")


def _writer(path, text):
    return lambda: path.write_text(text + f" {os.getpid()}")


def _waiting_for(path, then):
    """A job that waits (up to a minute) for ``path`` to exist, then runs ``then``."""
    def job():
        deadline = time.monotonic() + 60.0
        while not path.exists() and time.monotonic() < deadline:
            time.sleep(0.005)
        then()
    return job


def test_every_job_runs_once(tmp_path):
    jobs = [_writer(tmp_path / f"{i}.txt", str(i)) for i in range(7)]
    run_forked(jobs, workers=3)
    written = {p.name: p.read_text().split() for p in tmp_path.iterdir()}
    assert sorted(written) == [f"{i}.txt" for i in range(7)]
    assert all(written[f"{i}.txt"][0] == str(i) for i in range(7))
    assert len({int(w[1]) for w in written.values()}) <= 3


def test_a_free_worker_takes_the_next_job(tmp_path):
    # job 0 cannot end before job 3 has run: the other process must take jobs 1, 2 and 3 (striped
    # in advance, job 2 would wait behind job 0 in its process and job 0 would end first)
    files = [tmp_path / f"{i}.txt" for i in range(4)]
    jobs = [_waiting_for(files[3], _writer(files[0], "0"))] + [_writer(f, str(i)) for i, f in enumerate(files) if i]
    run_forked(jobs, workers=2)
    pid = {i: int(f.read_text().split()[1]) for i, f in enumerate(files)}
    assert pid[1] == pid[2] == pid[3] != pid[0]
    assert os.getpid() in pid.values()                         # this process takes jobs too


def test_a_failing_worker_is_reported(tmp_path, capfd):
    # whichever process takes a job first: here it waits for the worker's failure, in the worker it fails
    here, failed = os.getpid(), tmp_path / "failed"

    def job():
        if os.getpid() == here:
            _waiting_for(failed, _writer(tmp_path / "here.txt", "here"))()
        else:
            failed.write_text("")
            raise ValueError("worker job failed")
    with pytest.raises(RuntimeError, match="1 of 1 forked worker"):
        run_forked([job, job], workers=2)
    assert (tmp_path / "here.txt").exists()
    assert "worker job failed" in capfd.readouterr().err


def test_a_failing_job_here_raises_its_own_error_after_the_workers(tmp_path):
    # the worker's first job waits until a job has failed here, so both take one
    here, failed = os.getpid(), tmp_path / "failed"

    def job():
        if os.getpid() == here:
            failed.write_text("")
            raise KeyError("here")
        _waiting_for(failed, _writer(tmp_path / "b.txt", "b"))()
    with pytest.raises(KeyError):
        run_forked([job, job, job], workers=2)
    assert (tmp_path / "b.txt").exists()                   # the worker ran on, and was waited for


def test_one_worker_or_one_job_runs_in_order_here(tmp_path):
    order = []
    run_forked([lambda: order.append(1), lambda: order.append(2)], workers=1)
    assert order == [1, 2]
    assert default_workers(1) == 1 and default_workers(100) >= 1


def test_a_study_s_jobs_take_one_process_each_up_to_four_per_core():
    most = MAX_WORKERS_PER_CORE * cores()
    assert per_job_workers(0) == 1 and per_job_workers(1) == 1
    assert per_job_workers(3) == min(3, most)         # 3 runs on 2 cores: 3 processes, not 2
    assert per_job_workers(10 * most) == most
    assert default_workers(3) == min(3, cores())      # figures and the rest: the cores


# --------------------------------------------------------------------------- map_forked


def _in_a_fresh_process(code: str) -> None:
    """Run ``code`` in a fresh interpreter, which prints ok: this one (pytest) may have launched
    numba's threads, and then map_forked does not fork."""
    import subprocess
    import sys
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.stdout.strip() == "ok", proc.stderr


def test_map_forked_returns_values_in_order_from_workers():
    _in_a_fresh_process("import os; from mfv_jsb.results.forked import map_forked\n"
                        "seen = []\n"
                        "out = map_forked(lambda x: (x * x, os.getpid()), list(range(7)), workers=3,\n"
                        "                 on_result=lambda i, v: seen.append(i))\n"
                        "assert [v for v, _ in out] == [x * x for x in range(7)], out\n"
                        "assert seen == list(range(7)), seen\n"
                        "pids = {p for _, p in out}\n"
                        "assert os.getpid() not in pids and 1 <= len(pids) <= 3, pids\n"
                        "print('ok')\n")


def test_map_forked_gives_this_process_its_head_start_while_the_workers_work():
    _in_a_fresh_process("import os; from mfv_jsb.results.forked import map_forked\n"
                        "here = []\n"
                        "def head_start():\n"
                        "    here.append(os.getpid())\n"
                        "    raise ImportError('dropped: a head start only')\n"
                        "out = map_forked(lambda x: x + 1, [1, 2, 3], workers=2, while_forked=head_start)\n"
                        "assert out == [2, 3, 4] and here == [os.getpid()], (out, here)\n"
                        "alone = map_forked(lambda x: x, [1, 2], workers=1, while_forked=head_start)\n"
                        "assert alone == [1, 2] and len(here) == 1, here      # not forked: not called\n"
                        "print('ok')\n")


@pytest.mark.parametrize("call", [
    "forked.map_forked(lambda x: time.sleep(0.3) or x, [1, 2, 3], workers=2)",
    "forked.run_forked([lambda: time.sleep(0.3)] * 3, workers=3)"], ids=["map_forked", "run_forked"])
def test_a_ctrl_c_while_the_workers_are_forked_is_not_lost(call):
    # Python drops an exception raised inside fork's own hooks ("Exception ignored in"); a
    # Ctrl-C landing there (logging's lock release after each fork, 2026-12-21 under .ci/run)
    # was lost and the command flew on. Here the hook itself sends it, at every fork: it must
    # reach this process once the workers are forked, and no worker may outlive the call.
    _in_a_fresh_process(
        "import os, signal, time\n"
        "from mfv_jsb.results import forked\n"
        "os.register_at_fork(after_in_parent=lambda: os.kill(os.getpid(), signal.SIGINT))\n"
        "pids = []\n"
        "real = forked._fork\n"
        "forked._fork = lambda *a, **k: pids.append(real(*a, **k)) or pids[-1]\n"
        "try:\n"
        f"    {call}\n"
        "except KeyboardInterrupt:\n"
        "    def reaped(pid):\n"
        "        try:\n"
        "            os.waitpid(pid, os.WNOHANG)\n"
        "        except ChildProcessError:\n"
        "            return True\n"
        "        return False\n"
        "    print('ok' if len(pids) == 2 and all(map(reaped, pids)) else f'left {pids}')\n"
        "else:\n"
        "    print('the interrupt was lost')\n")


def test_a_ctrl_c_while_a_campaign_pool_is_forked_is_not_lost():
    # the campaign's fork pool forks all its workers at once (make_executor): the same rule
    _in_a_fresh_process(
        "import multiprocessing, os, signal\n"
        "from mfv_jsb.campaign.runner import make_executor\n"
        "os.register_at_fork(after_in_parent=lambda: os.kill(os.getpid(), signal.SIGINT))\n"
        "try:\n"
        "    make_executor(2, None)\n"
        "except KeyboardInterrupt:\n"
        "    print('ok' if not multiprocessing.active_children() else 'workers left')\n"
        "else:\n"
        "    print('the interrupt was lost')\n")


def test_the_workers_take_ctrl_c_as_this_process_does():
    # Ctrl-C is held while they are forked; each worker restores the mask first, so a Ctrl-C in
    # a terminal (the whole group) reaches them, a study's runs and a campaign's pool alike
    _in_a_fresh_process(
        "import signal\n"
        "from mfv_jsb.campaign.runner import make_executor\n"
        "from mfv_jsb.results.forked import map_forked\n"
        "def held(_=None):\n"
        "    return signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, [])\n"
        "assert map_forked(held, [1, 2], workers=2) == [False, False]\n"
        "ex, n, close = make_executor(2, None)\n"
        "assert [ex.submit(held).result() for _ in range(4)] == [False] * 4\n"
        "close()\n"
        "assert not held()\n"
        "print('ok')\n")


def test_map_forked_runs_here_in_order_when_forking_is_unsafe():
    import threading

    from mfv_jsb.results.forked import map_forked
    stop = threading.Event()
    t = threading.Thread(target=stop.wait)
    t.start()                                       # a second thread: forking is not safe
    try:
        calls = []
        out = map_forked(lambda x: calls.append(("fn", x)) or os.getpid(), [1, 2, 3], workers=3,
                         on_result=lambda i, v: calls.append(("on", i)))
    finally:
        stop.set()
        t.join()
    assert out == [os.getpid()] * 3
    assert calls == [("fn", 1), ("on", 0), ("fn", 2), ("on", 1), ("fn", 3), ("on", 2)]


def test_a_worker_takes_its_own_key_then_an_unstarted_one():
    import multiprocessing

    from mfv_jsb.results.forked import _take
    keys = [0, 0, 1, 0, 2]
    taken, started = multiprocessing.Array("b", 5), multiprocessing.Array("b", 3, lock=False)
    assert _take(taken, started, keys, set()) == 0           # worker A: the first
    assert _take(taken, started, keys, set()) == 2           # worker B: key 0 started, 1 not
    assert _take(taken, started, keys, {0}) == 1             # A again: its own key first
    assert _take(taken, started, keys, {1}) == 4             # B: its key done, 2 not started
    assert _take(taken, started, keys, {1, 2}) == 3          # B: only key 0 is left
    assert _take(taken, started, keys, {0}) is None


@pytest.mark.skipif(not hasattr(os, "sched_getaffinity"), reason="needs CPU affinity (Linux)")
def test_campaign_and_tuning_defaults_count_the_cores_this_process_may_use(monkeypatch):
    """A cluster job given one core of an 8-core node: one local worker with one numba thread,
    not 8 workers (os.cpu_count() counts the node)."""
    from mfv_jsb.campaign import runner
    from mfv_jsb.studies import tune

    monkeypatch.setattr(os, "cpu_count", lambda: 8)
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0})
    assert cores() == 1 and runner.threads_per_worker(1) == 1
    executor, slots, close = runner.make_executor(None, None)
    try:
        assert slots == 1 and executor.submit(int, "7").result() == 7
    finally:
        close()
    with tune.open_workers(None, None) as pool:           # one worker: this process, no pool
        assert pool.executor is None and pool.slots == 1
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(range(4)))
    assert runner.threads_per_worker(2) == 2 and runner.threads_per_worker(8) == 1
