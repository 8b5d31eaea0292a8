"""Compiled per-step kernels: the one switch between numba and plain Python.

Every per-step piece of maths (Eq. 1, the control laws, guidance, faults, schedules) is written
once, as a plain function over floats and flat float64 arrays, and decorated with :func:`kernel`.
With numba it is compiled on first use and cached on disk, so later processes load machine code
instead of compiling; with ``MFV_JSB_NO_JIT=1`` in the environment the same functions run as
ordinary Python and can be stepped through in a debugger.

Parameters travel as one flat float64 array per run: each module declares its fields as a
tuple of names and module-level integer offsets (numba freezes module integers as constants),
e.g. ``C1, C2 = range(2)``, and a kernel reads ``p[o + C1]`` with ``o`` its block's start, which
the loop derives from the block declarations (:mod:`mfv_jsb.loop.blocks`).

Cache invalidation [choice]: numba keys a cached function on its own file only, so a kernel that
calls a changed kernel of another module would load stale code. The cache directory is therefore
named after a hash of every module that defines kernels and of the package's folder; any edit
to one of them recompiles all, and each installed copy has its own.
``NUMBA_CACHE_DIR`` (if set) or ``~/.cache/mfv_jsb`` holds it; ``MFV_JSB_CACHE_DIR`` overrides.
The generated loops (:mod:`mfv_jsb.loop.compose`) are written to its ``composed/`` folder.
Caches of other sources untouched for a week are removed.

Two tiers [choice] (:mod:`mfv_jsb.loop.tier` decides which a command flies on): every kernel is
registered with its plain function, and :func:`use_python` rebinds every loaded module's (and
class's) reference to a kernel to its plain function, or back, so that a command can fly on the
Python path without compiling anything after the kernel modules were imported. It is the one
process-wide switch of the package, like ``MFV_JSB_NO_JIT`` but chosen at run time.

A damaged cache entry (an index or data file numba cannot read) is removed and the kernel is
compiled again, with one line on stderr per process; a cache folder that cannot be written
compiles without a cache, with one line on stderr.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

try:
    import fcntl
except ImportError:                      # no flock (Windows): processes compile side by side
    fcntl = None

#: True when the kernels are compiled (``MFV_JSB_NO_JIT`` unset, empty or "0").
ENABLED = os.environ.get("MFV_JSB_NO_JIT", "0") in ("", "0")


def _cache_dir() -> str:
    pkg = Path(__file__).resolve().parent
    # [choice] the package's folder too: numba keys its entries on each source file's path, so
    # an installed copy of the same sources beside a checkout has none of the checkout's
    # entries; with one folder name, its markers (loop/compiled_marks.py) said it had
    digest = hashlib.sha256(str(pkg).encode() + b"\0")
    for path in sorted(pkg.rglob("*.py")):
        text = path.read_bytes()
        if b"mfv_jsb.jit import" in text or path.name == "jit.py":
            digest.update(path.relative_to(pkg).as_posix().encode() + b"\0" + text)
    base = os.environ.get("MFV_JSB_CACHE_DIR") or os.environ.get("NUMBA_CACHE_DIR") or \
        os.path.join(os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "mfv_jsb")
    return os.path.join(base, f"numba-{digest.hexdigest()[:16]}")


def _prune(cache_dir: str, max_age_s: float = 7 * 86400.0) -> None:
    """Remove sibling caches of other sources not touched for ``max_age_s`` (one per edit)."""
    now = time.time()
    for old in Path(cache_dir).parent.glob("numba-*"):
        try:
            if str(old) != cache_dir and now - old.stat().st_mtime > max_age_s:
                shutil.rmtree(old, ignore_errors=True)
        except OSError:
            pass


#: id of a registered kernel (compiled dispatcher) -> its plain function, and the reverse.
_TO_PYTHON: dict[int, object] = {}
_TO_COMPILED: dict[int, object] = {}
_STATE = {"python": False, "warned": set()}
#: The lock files of the kernels this process is compiling now (:func:`_one_compiler`).
_COMPILING: set[str] = set()
#: module name -> (the module, whether it held a kernel) when :func:`_rebind` last read it.
_SCANNED: dict[str, tuple[object, bool]] = {}


def python_tier() -> bool:
    """True while :func:`use_python` has put this process on the Python path."""
    return bool(_STATE["python"]) or not ENABLED


def warn_once(key: str, message: str) -> None:
    """``message`` on stderr, once per process and ``key`` (a cache problem, say)."""
    if key not in _STATE["warned"]:
        _STATE["warned"].add(key)
        print(f"mfv-jsb: {message}", file=sys.stderr, flush=True)


def _is_kernel(obj) -> bool:
    """True for a registered kernel of either tier (its compiled dispatcher or plain function)."""
    return id(obj) in _TO_PYTHON or id(obj) in _TO_COMPILED


def _rebind_module(mod, table: dict[int, object]) -> tuple[int, bool]:
    """Replace ``mod``'s globals and its own classes' attributes found in ``table`` (by id):
    how many, and whether it holds a kernel of either tier at all."""
    d = getattr(mod, "__dict__", None)
    if not isinstance(d, dict):
        return 0, False
    n, holds = 0, False
    for name, value in list(d.items()):
        if _is_kernel(value):
            holds = True
            if (new := table.get(id(value))) is not None:
                d[name], n = new, n + 1
        elif isinstance(value, type) and value.__module__ == getattr(mod, "__name__", None):
            for attr, av in list(vars(value).items()):
                inner = av.__func__ if isinstance(av, staticmethod) else av
                if _is_kernel(inner):
                    holds = True
                    if (new := table.get(id(inner))) is not None:
                        setattr(value, attr, staticmethod(new) if inner is not av else new)
                        n += 1
    return n, holds


def _rebind(table: dict[int, object]) -> int:
    """Replace every module global and class attribute found in ``table`` (by id); how many.

    [choice] A module is read whole once: then only the modules that held a kernel (of either
    tier) are read again, and the modules imported since. A pytest worker has 1700 or more;
    reading them all took 0.2 s a switch, against a few ms now.
    """
    n = 0
    for key, mod in list(sys.modules.items()):
        seen = _SCANNED.get(key)
        if seen is not None and seen[0] is mod and not seen[1]:
            continue                     # read before, held no kernel
        m, holds = _rebind_module(mod, table)
        _SCANNED[key] = (mod, holds)
        n += m
    return n


def use_python(on: bool = True) -> None:
    """Put this process on the Python path (``on``) or back on the compiled kernels.

    Every reference a loaded module or its classes hold to a kernel is rebound to the kernel's
    plain function (which, its globals being its module's, then calls plain functions too);
    kernels of modules imported later are created in the current tier. Nothing is compiled on
    the Python path. Forked workers inherit the tier.
    """
    if not ENABLED or bool(on) == _STATE["python"]:
        return
    _STATE["python"] = bool(on)
    _rebind(_TO_PYTHON if on else _TO_COMPILED)


@contextmanager
def tier_kept() -> Iterator[None]:
    """Whichever tier the with-block puts this process on (:func:`use_python`), the tier
    before it afterwards: for a command called in a process that goes on (``cli.main(argv)``)."""
    before = _STATE["python"]
    try:
        yield
    finally:
        use_python(before)


@contextmanager
def python_path() -> Iterator[None]:
    """The Python path inside a with-block (:func:`use_python`), then the tier before it:
    for a few steps that must not wait for the compiler (a plugin's probe step)."""
    with tier_kept():
        use_python(True)
        yield


def python_function(fn):
    """The plain function of kernel ``fn`` (``fn`` itself if it is not a registered kernel)."""
    return _TO_PYTHON.get(id(fn), fn)


def _cache_writable(path: str) -> str | None:
    """None if ``path`` can hold the compile cache, else why not."""
    try:
        os.makedirs(path, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
    except OSError as exc:
        return exc.strerror or str(exc)
    return None


def _one_compiler(dispatcher) -> None:
    """One process at a time compiles ``dispatcher`` for a signature; the others wait, then load
    what it saved.

    [choice] On a cold cache, processes started together (the suite's workers, a user's two
    commands, the children of a campaign) compiled the same kernels side by side, each for
    itself. numba's compile loads from the cache first; an ``flock`` on a file beside the
    kernel's index, taken around it, makes the second process find the first's entry there.
    Inside numba's own compiler lock, so the threads of one process queue as they did; a kernel
    being compiled in this process (its callees compile inside it) is not locked again. Callees
    never call back into their callers, so two processes cannot wait on each other.
    """
    cache = getattr(dispatcher, "_cache", None)
    index = getattr(getattr(cache, "_cache_file", None), "_index_path", None)
    if not index or fcntl is None:
        return
    lock_path = index.rsplit(".", 1)[0] + ".lock"
    compile_ = dispatcher.compile

    def compile_one_at_a_time(sig):
        with global_compiler_lock:
            args, _ = sigutils.normalize_signature(sig)
            if lock_path in _COMPILING or tuple(args) in dispatcher.overloads:
                return compile_(sig)
            try:
                os.makedirs(os.path.dirname(lock_path), exist_ok=True)
                fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError:                       # no lock to be had: compile as numba would
                return compile_(sig)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX)
                _COMPILING.add(lock_path)
                return compile_(sig)
            finally:
                _COMPILING.discard(lock_path)
                os.close(fd)                      # releases the lock

    dispatcher.compile = compile_one_at_a_time


def _guard_cache(dispatcher) -> None:
    """Make a damaged cache entry of ``dispatcher`` a recompile instead of an error.

    numba reads a function's index (``.nbi``) and data (``.nbc``) files with pickle: bytes that
    are not what it wrote raise (UnpicklingError, EOFError, ...) from the first call. [choice]
    Then the function's cache files are removed, one line says so, and the load reports a
    miss: numba compiles and caches the function again, the results the same as ever. Some
    damaged bytes also make CPython's unpickler print an error of its own through
    ``sys.excepthook`` (``SystemError: deallocated bytearray object has exported buffers``,
    after a truncated then an oversized ``BYTEARRAY8``); the one line covers those too.
    """
    cache = getattr(dispatcher, "_cache", None)
    load = getattr(cache, "load_overload", None)
    if load is None:
        return

    def guarded(sig, target_context):
        printed = []                              # what CPython's pickle prints of the same bytes
        hook, sys.excepthook = sys.excepthook, lambda *exc: printed.append(exc)
        try:
            found = load(sig, target_context)
        except Exception as exc:                  # noqa: BLE001 - any unreadable entry is a miss
            cache_file = getattr(cache, "_cache_file", None)
            index = Path(getattr(cache_file, "_index_path", "") or os.devnull)
            for f in index.parent.glob(index.name.rsplit(".", 2)[0] + ".*.nb[ic]") if \
                    index.name.endswith(".nbi") else ():
                try:
                    f.unlink()
                except OSError:
                    pass
            warn_once("damaged", f"compile cache {CACHE_DIR}: a damaged entry "
                      f"({type(exc).__name__}) was removed; compiling it again")
            return None
        finally:
            sys.excepthook = hook
        for exc in printed:                       # not the damage's: printed as it would have been
            hook(*exc)
        return found

    cache.load_overload = guarded


if ENABLED:
    import numba
    from numba.core import config as _numba_config
    from numba.core import sigutils
    from numba.core.compiler_lock import global_compiler_lock

    prange = numba.prange
    offset = numba.int64
    CACHE_DIR = _cache_dir()
    _prune(CACHE_DIR)
    #: Why the cache folder cannot be written (then kernels compile without a cache), or None.
    CACHE_PROBLEM = _cache_writable(CACHE_DIR)

    def kernel(fn=None, *, parallel: bool = False, inline: bool = False, allocates: bool = False):
        """``numba.njit(cache=True)`` into :data:`CACHE_DIR`; ``parallel=True`` enables ``prange``;
        ``inline=True`` inlines the kernel into its callers (numba's ``inline="always"``), so
        constants they pass fold into its arithmetic; ``allocates=True`` for a kernel that
        creates arrays. Registered for :func:`use_python`; on the Python path it returns the
        plain function.

        [choice] A kernel only reads and writes the arrays it is given, so it is compiled
        without numba's reference counting (``_nrt=False``) unless it allocates or runs a
        ``prange``: with it every call passing an array paid an atomic increment and decrement
        per array (dozens per control step, on counters the threads of a batch share): the
        largest part of the reduced batch's loss against 37818b4 (0.83 of its throughput per
        CPU second with them, 0.99-1.03 without; benchmarks/compare_revisions.py --quantity batch_cpu)."""
        def deco(f):
            if CACHE_PROBLEM is not None:
                warn_once("readonly", f"compile cache {CACHE_DIR} cannot be written "
                          f"({CACHE_PROBLEM}); compiling without a cache")
            saved = _numba_config.CACHE_DIR
            _numba_config.CACHE_DIR = CACHE_DIR   # read once, when the dispatcher is created
            try:
                d = numba.njit(cache=CACHE_PROBLEM is None, parallel=parallel,
                               inline="always" if inline else "never", _nrt=parallel or allocates)(f)
            finally:
                _numba_config.CACHE_DIR = saved
            _guard_cache(d)
            _one_compiler(d)
            _TO_PYTHON[id(d)], _TO_COMPILED[id(f)] = f, d
            return f if _STATE["python"] else d
        return deco if fn is None else deco(fn)
else:
    prange = range
    offset = int
    CACHE_DIR = ""
    CACHE_PROBLEM = None

    def kernel(fn=None, *, parallel: bool = False, inline: bool = False, allocates: bool = False):
        """Pure-Python fallback (``MFV_JSB_NO_JIT=1``): the function itself."""
        del parallel, inline, allocates
        return (lambda f: f) if fn is None else fn


def block(fields: tuple[str, ...], values) -> tuple[float, ...]:
    """``values`` as a tuple of floats, checked against the block's ``fields``."""
    out = tuple(float(v) for v in values)
    if len(out) != len(fields):
        raise ValueError(f"parameter block has {len(out)} values for {len(fields)} fields")
    return out
