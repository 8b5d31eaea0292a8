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
named after a hash of every module that defines kernels; any edit to one of them recompiles all.
``NUMBA_CACHE_DIR`` (if set) or ``~/.cache/mfv_jsb`` holds it; ``MFV_JSB_CACHE_DIR`` overrides.
The generated loops (:mod:`mfv_jsb.loop.compose`) are written to its ``composed/`` folder.
Caches of other sources untouched for a week are removed.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import time
from pathlib import Path

#: True when the kernels are compiled (``MFV_JSB_NO_JIT`` unset, empty or "0").
ENABLED = os.environ.get("MFV_JSB_NO_JIT", "0") in ("", "0")


def _cache_dir() -> str:
    pkg = Path(__file__).resolve().parent
    digest = hashlib.sha256()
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


if ENABLED:
    import numba
    from numba.core import config as _numba_config

    prange = numba.prange
    offset = numba.int64
    CACHE_DIR = _cache_dir()
    _prune(CACHE_DIR)

    def kernel(fn=None, *, parallel: bool = False, inline: bool = False, allocates: bool = False):
        """``numba.njit(cache=True)`` into :data:`CACHE_DIR`; ``parallel=True`` enables ``prange``;
        ``inline=True`` inlines the kernel into its callers (numba's ``inline="always"``), so
        constants they pass fold into its arithmetic; ``allocates=True`` for a kernel that
        creates arrays.

        [choice] A kernel only reads and writes the arrays it is given, so it is compiled
        without numba's reference counting (``_nrt=False``) unless it allocates or runs a
        ``prange``: with it every call passing an array paid an atomic increment and decrement
        per array (dozens per control step, on counters the threads of a batch share): the
        largest part of the reduced batch's loss against 37818b4 (0.83 of its throughput per
        CPU second with them, 0.99-1.03 without; benchmarks/compare_revisions.py --quantity batch_cpu)."""
        def deco(f):
            saved = _numba_config.CACHE_DIR
            _numba_config.CACHE_DIR = CACHE_DIR   # read once, when the dispatcher is created
            try:
                return numba.njit(cache=True, parallel=parallel, inline="always" if inline else "never",
                                  _nrt=parallel or allocates)(f)
            finally:
                _numba_config.CACHE_DIR = saved
        return deco if fn is None else deco(fn)
else:
    prange = range
    offset = int
    CACHE_DIR = ""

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
