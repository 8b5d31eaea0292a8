"""Independent jobs shared out to forked copies of this process (figures, on a multi-core machine).

[choice] A study's or a campaign's figures are independent and each takes 0.1-0.6 s of
matplotlib drawing, most of a warm ``mfv-jsb run``. ``os.fork`` gives every copy the run
results (and the modules already loaded) without pickling them; each job writes its own files
(atomically) and this process waits for all. The processes take the jobs in order, each the
next one not yet taken as it comes free, so one long figure does not hold back the ones after it.
Where fork is missing (Windows) or only one core is there, the jobs run in order in this
process: the files are the same either way.

:func:`map_forked` shares out jobs that return values (a study's runs): the workers send each
value back through a pipe and this process receives them in the order given. It forks only
where that is safe (:func:`fork_safe`) and else runs the jobs here in order.
"""

from __future__ import annotations

import gc
import multiprocessing
import os
import signal
import sys
import threading
import time
import traceback
from collections.abc import Callable, Hashable, Iterator, Sequence
from contextlib import contextmanager
from functools import partial
from multiprocessing.connection import Connection, wait
from typing import Any, TypeVar

T = TypeVar("T")
R = TypeVar("R")


#: Most local worker processes per core. [choice] Past a few per core a process only adds
#: memory and start-up (``campaign --workers 100000`` forked until the machine stalled); a
#: cluster is ``--scheduler``'s.
MAX_WORKERS_PER_CORE = 4


def cores() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:          # not Linux
        return os.cpu_count() or 1


def default_workers(n_jobs: int) -> int:
    """Processes to use for ``n_jobs`` jobs: at most the cores this process may run on."""
    return max(1, min(n_jobs, cores()))


def per_job_workers(n_jobs: int) -> int:
    """Processes for ``n_jobs`` jobs of about equal length (a study's runs): one per job, at most
    :data:`MAX_WORKERS_PER_CORE` per core.

    [choice] With fewer processes than jobs the last round leaves cores idle: three runs on two
    cores in two processes take the wall of two runs, in three the system shares the cores and
    they take that of one and a half. Measured 2026-12-21 (``mfv-jsb bench``'s ``study_sharing``:
    scenario2's three JSBSim runs flown bare, five pairs side by side per set): medians 0.62 /
    0.59 / 0.81 s in three processes against 0.78 / 0.70 / 0.83 s in two; one set of five
    the other way, 0.65 against 0.61 s (the machine's noise is of that size).
    """
    return max(1, min(n_jobs, MAX_WORKERS_PER_CORE * cores()))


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
    pids = []

    def work() -> None:
        for job in _next(jobs, taken):
            job()
    try:
        with forking() as mask:
            for _ in range(workers - 1):
                pids.append(_fork(work, mask=mask))
        for job in _next(jobs, taken):
            job()
    finally:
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


@contextmanager
def forking() -> Iterator[set[signal.Signals]]:
    """The span in which a caller forks its workers; yields the signal mask each worker restores
    first (:func:`_fork` does; a pool's worker start, :func:`pool_worker_start`).

    [choice] Ctrl-C (SIGINT) is held, blocked, until every worker is forked and recorded, then
    delivered here. Python drops an exception raised inside fork's own hooks ("Exception
    ignored in", e.g. logging's lock release after each fork): a Ctrl-C landing there was
    lost and the command flew on (2026-12-21, under .ci/run's load).

    [choice] The collector is frozen meanwhile (``gc.freeze()``): what exists then is left out
    of its scans, else a worker's collection would walk every object of this process (numba,
    JSBSim, the runs), costing time and copying each page it touches (copy-on-write).
    """
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    gc.freeze()
    try:
        yield mask
    finally:
        gc.unfreeze()
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)     # a held Ctrl-C is raised here


def _fork(work: Callable[[], None], before: Callable[[], None] = lambda: None,
          mask: set[signal.Signals] | None = None) -> int:
    """Fork a worker that calls ``before`` then ``work`` and exits; its pid. Call it inside
    :func:`forking`, giving its ``mask``, which the worker restores first.

    The worker exits with 0, or 1 after printing the traceback of an exception on stderr, or
    130 quietly on an interrupt (Ctrl-C reaches every process of the group; this process
    reports it). The standard streams are flushed first, else each copy would write their
    buffers again.
    """
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid:
        return pid
    code = 0                                          # a worker: its jobs, then exit
    try:
        if mask is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)   # a Ctrl-C held meanwhile: here
        before()
        work()
    except KeyboardInterrupt:
        code = 130
    except BaseException:                             # noqa: BLE001 - reported, then exit 1
        traceback.print_exc()
        code = 1
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)


def fork_safe() -> bool:
    """True when forking this process is safe.

    [choice] Safe means POSIX fork exists, this process runs one thread, and numba's threading
    layer has not been launched (a forked child would inherit its locks but not its threads).
    """
    if "fork" not in multiprocessing.get_all_start_methods() or threading.active_count() != 1:
        return False
    numba = sys.modules.get("numba")
    if numba is not None:
        try:
            numba.threading_layer()
            return False                              # launched: its pool would not survive fork
        except ValueError:                            # "not initialized": no threads yet
            pass
    return True


def exit_with_parent(parent: int, poll_s: float = 0.5) -> None:
    """Worker start: the worker exits when ``parent`` (the process that started it) dies.

    On Linux the kernel kills it at once (``prctl(PR_SET_PDEATHSIG, SIGKILL)``); everywhere a
    daemon thread polls ``os.getppid()`` every ``poll_s`` and exits when the worker has been
    re-parented (the fallback, and the guard for a parent that died before ``prctl`` ran).
    """
    if sys.platform.startswith("linux"):
        import ctypes
        try:
            ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))   # 1: PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(poll_s)
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def pool_worker_start(parent: int, mask: set[signal.Signals] | None = None) -> None:
    """A pool worker's start: restore the signal ``mask`` it was forked under (:func:`forking`),
    then :func:`exit_with_parent`."""
    if mask is not None:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
    exit_with_parent(parent)


class WorkerTraceback(Exception):
    """The traceback of an exception raised in a forked worker (the ``__cause__`` it carries here)."""


def head_start(prepare: Callable[[], object] | None) -> None:
    """Call ``prepare`` (if any) as a head start: what it raises is dropped.

    The one rule for the work a command does early, on time it would spend waiting for its
    workers (e.g. importing what comes after them): a head start never fails its command,
    which does the same work again, and meets its error there, when it needs it.

    Parameters
    ----------
    prepare : callable, optional
        Called once with no argument; its value is ignored.
    """
    if prepare is None:
        return
    try:
        prepare()
    except Exception:                                 # noqa: BLE001 - a head start only
        pass


def map_forked(fn: Callable[[T], R], items: Sequence[T], workers: int | None = None, *,
               key: Callable[[T], Hashable] | None = None,
               on_result: Callable[[int, R], None] | None = None,
               before_fork: Callable[[], object] | None = None,
               while_forked: Callable[[], object] | None = None) -> list[R]:
    """``[fn(x) for x in items]``, computed in forked workers; ``on_result`` called in order.

    Each worker takes the next item not yet taken, preferring (with ``key``) one whose key it
    has done before, then one whose key no worker has started (see :func:`_take`), and sends
    each value back (pickled) as it is done. This process only receives: it calls
    ``on_result(i, value)`` for item 0, 1, ... as soon as it and every earlier one are in.
    Without fork, with one worker or one item, or when forking is unsafe (:func:`fork_safe`),
    the items are done here in order, ``on_result`` after each, exactly as the loop would.

    Parameters
    ----------
    fn : callable
        Called once per item, in a worker; its value must pickle.
    items : sequence
        The items, in the order their values are returned.
    workers : int, optional
        Worker processes (default :func:`default_workers`), at most one per item.
    key : callable, optional
        What an item shares with others (e.g. a compiled loop): a worker does the items of a
        key it has done before first, and a key nobody has started before one somebody has.
    on_result : callable, optional
        Called here with (index, value), in index order.
    before_fork : callable, optional
        Called here first, only when the workers will be forked: what it loads, every worker
        has without loading it (forking is checked again after it).
    while_forked : callable, optional
        Called here once the workers are forked, while they work (what this process needs
        after them, e.g. the figures' imports, off the critical path; a value a worker sends
        meanwhile waits in its pipe), as a :func:`head_start`.

    Returns
    -------
    list
        The values, in the order of ``items``.

    Raises
    ------
    Exception
        What ``fn`` raised for the first failing item (in order), once every earlier item's
        value is in, its worker's traceback as ``__cause__`` (:class:`WorkerTraceback`); the
        other workers are then killed. On any exit other than success (an interrupt included)
        every worker is killed and reaped: none outlives this call.
    RuntimeError
        A worker ended (killed, crashed) before sending an item it had taken.
    """
    n = len(items)
    workers = default_workers(n) if workers is None else max(1, min(workers, n))
    if workers > 1 and before_fork is not None and fork_safe():
        before_fork()
    if workers == 1 or not fork_safe():
        values = []
        for i, item in enumerate(items):
            values.append(fn(item))
            if on_result:
                on_result(i, values[-1])
        return values
    keys_of = {}
    keys = [keys_of.setdefault(key(x) if key else i, len(keys_of)) for i, x in enumerate(items)]
    taken = multiprocessing.Array("b", n)             # taken[i]: item i has a worker (with its lock)
    started = multiprocessing.Array("b", len(keys_of), lock=False)   # under taken's lock
    parent, readers, pids, done = os.getpid(), [], [], False
    try:
        with forking() as mask:
            for _ in range(workers):
                reader, writer = multiprocessing.Pipe(duplex=False)

                def start(mine: Connection = reader, others: tuple[Connection, ...] = tuple(readers)) -> None:
                    exit_with_parent(parent)
                    for r in (mine, *others):         # this process's ends
                        r.close()
                pid = _fork(partial(_serve, fn, items, keys, taken, started, writer), before=start, mask=mask)
                writer.close()
                readers.append(reader)
                pids.append(pid)
        head_start(while_forked)
        values = _collect(readers, n, on_result)
        done = True
        return values
    finally:
        for pid in pids:
            if not done:
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
            os.waitpid(pid, 0)
        for reader in readers:
            reader.close()


def _take(taken, started, keys: Sequence[int], mine: set[int]) -> int | None:
    """The next item for a worker that has done the keys ``mine`` (None: none is left).

    [choice] In order of the items: the first of a key the worker has done (its compiled loop
    is loaded), else the first of a key no worker has started (with an empty cache, distinct
    loops compile side by side), else the first left (its key is being done elsewhere; with a
    warm cache it loads, with an empty one it compiles again, rather than wait: as fast on an
    idle core).
    """
    with taken.get_lock():
        free = [i for i in range(len(keys)) if not taken[i]]
        if not free:
            return None
        i = next((i for i in free if keys[i] in mine), None)
        if i is None:
            i = next((i for i in free if not started[keys[i]]), free[0])
        taken[i], started[keys[i]] = 1, 1
        return i


def _serve(fn: Callable[[T], R], items: Sequence[T], keys: Sequence[int], taken, started,
           writer: Connection) -> None:
    """A worker's loop: take an item, send ``(i, True, value)`` or ``(i, False, (exc, traceback))``."""
    mine: set[int] = set()
    while (i := _take(taken, started, keys, mine)) is not None:
        mine.add(keys[i])
        try:
            writer.send((i, True, fn(items[i])))
        except Exception as exc:                      # noqa: BLE001 - sent, raised by the parent
            writer.send((i, False, (_picklable(exc), traceback.format_exc())))
    writer.close()


def _picklable(exc: Exception) -> Exception:
    """``exc`` if it survives pickling, else a RuntimeError with its type and message."""
    import pickle
    try:
        pickle.loads(pickle.dumps(exc))
        return exc
    except Exception:                                 # noqa: BLE001 - any unpicklable exception
        return RuntimeError(f"{type(exc).__name__}: {exc}")


def _collect(readers: Sequence[Connection], n: int,
             on_result: Callable[[int, Any], None] | None) -> list[Any]:
    """Receive the ``n`` values from the workers' pipes; deliver them in order (see map_forked)."""
    got: dict[int, tuple[bool, Any]] = {}
    values: list[Any] = []
    live = list(readers)
    while len(values) < n:
        while len(values) in got:
            ok, payload = got.pop(len(values))
            if not ok:
                exc, text = payload
                raise exc from WorkerTraceback(f"in a forked worker:\n{text}")
            values.append(payload)
            if on_result:
                on_result(len(values) - 1, payload)
        if len(values) == n:
            break
        if not live:
            raise RuntimeError(f"a forked worker ended without sending item {len(values)} (killed?)")
        for reader in wait(live):
            try:
                i, ok, payload = reader.recv()
                got[i] = (ok, payload)
            except EOFError:
                live.remove(reader)
    return values
