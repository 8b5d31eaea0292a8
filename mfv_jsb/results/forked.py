"""Independent jobs shared out to forked copies of this process (figures, on a multi-core machine).

[choice] A study's or a campaign's figures are independent and each takes 0.1-0.6 s of
matplotlib drawing, most of a warm ``mfv-jsb run``. ``os.fork`` gives every copy the run
results (and the modules already loaded) without pickling them; each job writes its own files
(atomically) and this process waits for all. The processes take the jobs in order, each the
next one not yet taken as it comes free, so one long figure does not hold back the ones after it.
Where fork is missing (Windows) or only one core is there, the jobs run in order in this
process: the files are the same either way.
"""

from __future__ import annotations

import gc
import multiprocessing
import os
import sys
import traceback
from collections.abc import Callable, Iterator, Sequence


def default_workers(n_jobs: int) -> int:
    """Processes to use for ``n_jobs`` jobs: at most the cores this process may run on."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:          # not Linux
        cores = os.cpu_count() or 1
    return max(1, min(n_jobs, cores))


def run_forked(jobs: Sequence[Callable[[], object]], workers: int | None = None) -> None:
    """Run every job once, in this process and ``workers - 1`` forked copies of it.

    Each process takes the next job not yet taken (in the order given, so give the longest
    first) until none is left. A forked copy whose job fails prints its traceback on stderr
    and stops; a job failing here stops this process's share. Either way the other processes
    finish the remaining jobs, and this one waits for every copy before it raises.

    Parameters
    ----------
    jobs : sequence of callables
        Each takes no argument and writes its own output; return values are dropped.
    workers : int, optional
        Processes including this one (default :func:`default_workers`); with one (or without
        ``os.fork``) the jobs run here in order.

    Raises
    ------
    RuntimeError
        A job failed in a forked worker (its traceback is printed on stderr by the worker).
        A job failing here raises its own exception, after the workers have ended.
    """
    workers = default_workers(len(jobs)) if workers is None else max(1, min(workers, len(jobs)))
    if workers == 1 or not hasattr(os, "fork"):
        for job in jobs:
            job()
        return
    taken = multiprocessing.Value("q", 0)      # the next job's index, in shared memory, with its lock
    sys.stdout.flush()
    sys.stderr.flush()
    pids = []
    # [choice] what exists now is left out of the collector's scans (gc.freeze): a worker's
    # collection would otherwise walk every object of this process (numba, JSBSim, the runs),
    # costing time and copying each page it touches (copy-on-write); unfrozen here after the forks
    gc.freeze()
    try:
        for _ in range(workers - 1):
            pid = os.fork()
            if pid == 0:                                          # a worker: its jobs, then exit
                code = 0
                try:
                    for job in _next(jobs, taken):
                        job()
                except BaseException:                             # noqa: BLE001 - reported, then exit 1
                    traceback.print_exc()
                    code = 1
                finally:
                    sys.stdout.flush()
                    sys.stderr.flush()
                    os._exit(code)
            pids.append(pid)
        gc.unfreeze()
        for job in _next(jobs, taken):
            job()
    finally:
        gc.unfreeze()
        failed = [pid for pid in pids if os.waitpid(pid, 0)[1] != 0]
    if failed:
        raise RuntimeError(f"{len(failed)} of {workers - 1} forked worker(s) failed (see stderr)")


def _next(jobs: Sequence[Callable[[], object]], taken) -> Iterator[Callable[[], object]]:
    """The jobs not yet taken by any process, taking each (``taken``: a shared counter)."""
    while True:
        with taken.get_lock():
            i = taken.value
            taken.value = i + 1
        if i >= len(jobs):
            return
        yield jobs[i]
