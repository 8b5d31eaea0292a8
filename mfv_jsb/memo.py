"""Results of pure functions kept on disk beside the compile cache, as floats that round-trip bitwise.

A warm command need not redo a computation whose inputs and code have not changed. The user
is the reduced model's trim (:meth:`mfv_jsb.vehicle.model.ReducedModel.trim`): cheap in itself
(under 10 ms), but its root finder imports ``scipy.optimize``, 0.15 s of a warm ``mfv-jsb run``
that is otherwise spent importing and loading compiled kernels.

Keys [choice]: SHA-256 over the package's whole source (every ``*.py`` of ``mfv_jsb``, so any
edit anywhere misses: a stale entry cannot outlive a code change), the versions of Python,
NumPy, SciPy and numba, the function's name and every input as bytes (floats as their IEEE
bits; the caller passes the data it reads, e.g. the aircraft's packed tables, so changed data
misses). Values are stored as ``float.hex``, exact both ways.

Where [choice]: ``memo/`` in :data:`mfv_jsb.jit.CACHE_DIR`, named after the kernels' source like
the compile cache: an empty compile cache is an empty memo, and without compiled kernels
(``MFV_JSB_NO_JIT=1``) nothing is kept. Each entry is one line ``key values check``, ``check``
a digest of the rest: a line that does not parse or check is ignored (recomputed and written
again), never trusted. Entries go to one of 256 files by key, at most :data:`BUCKET_SIZE` a
file (the oldest dropped), so the memo stays under a megabyte however many distinct inputs a
campaign trims; two processes writing one file at once may drop an entry, never corrupt one.
"""

from __future__ import annotations

import hashlib
import os
import secrets
import sys
from collections.abc import Callable, Sequence
from functools import lru_cache
from pathlib import Path

from mfv_jsb import jit

#: Entries kept per bucket file (256 files by the key's first byte).
BUCKET_SIZE = 16


@lru_cache(maxsize=1)
def source_digest() -> str:
    """SHA-256 (hex) of every ``*.py`` under the package (paths and contents) and of the
    versions of Python, NumPy, SciPy and numba that run it (read once per process: 7 ms)."""
    import numpy
    import scipy

    pkg = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(pkg.rglob("*.py")):
        digest.update(path.relative_to(pkg).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    versions = [sys.version, numpy.__version__, scipy.__version__]
    if jit.ENABLED:
        import numba
        versions.append(numba.__version__)
    digest.update("\0".join(versions).encode())
    return digest.hexdigest()


def memo_dir() -> Path | None:
    """The memo's folder (``memo/`` in the compile cache), or None without compiled kernels."""
    return Path(jit.CACHE_DIR, "memo") if jit.CACHE_DIR else None


def _check(key: str, values: str) -> str:
    return hashlib.sha256(f"{key} {values}".encode()).hexdigest()[:16]


def _entries(path: Path) -> dict[str, str]:
    """The valid entries of a bucket file (key -> values text); unreadable or bad lines left out."""
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError):
        return {}
    out = {}
    for line in lines:
        parts = line.split(" ")
        if len(parts) == 3 and len(parts[0]) == 64 and _check(parts[0], parts[1]) == parts[2]:
            out[parts[0]] = parts[1]
    return out


def _decode(values: str, size: int) -> tuple[float, ...] | None:
    try:
        out = tuple(float.fromhex(v) for v in values.split(","))
    except ValueError:
        return None
    return out if len(out) == size else None


def remembered(name: str, key: bytes, size: int, compute: Callable[[], Sequence[float]]
               ) -> tuple[float, ...]:
    """``compute()`` (``size`` floats), or the same floats bit for bit from an earlier call.

    Parameters
    ----------
    name
        What is computed (part of the key), e.g. ``"ReducedModel.trim"``.
    key
        Every input of ``compute`` as bytes (floats as their IEEE bits, arrays' ``tobytes()``).
    size
        How many floats ``compute`` returns; an entry of another length is not trusted.
    compute
        A pure function of ``key`` and the package's code. Its exceptions propagate and
        nothing is kept.

    Notes
    -----
    The memo is an optimisation only: a folder that cannot be read or written (read-only, full)
    means computing every time, never an error.
    """
    folder = memo_dir()
    if folder is None:
        return tuple(compute())
    digest = hashlib.sha256(b"\0".join([source_digest().encode(), name.encode(), key])).hexdigest()
    path = folder / f"{digest[:2]}.txt"
    entries = _entries(path)
    found = _decode(entries[digest], size) if digest in entries else None
    if found is not None:
        return found
    values = tuple(compute())
    if len(values) != size:
        raise ValueError(f"{name} computed {len(values)} values for {size}")
    entries.pop(digest, None)
    entries[digest] = ",".join(float(v).hex() for v in values)
    kept = list(entries.items())[-BUCKET_SIZE:]
    _replace(path, "".join(f"{k} {v} {_check(k, v)}\n" for k, v in kept))
    return values


def _replace(path: Path, text: str) -> None:
    """Put ``text`` in ``path`` through a temporary file and a rename; errors ignored.

    [choice] Not fsynced (results/atomic.py is): a campaign writes an entry per dispersed start
    point, and an entry lost or cut short by a crash is only recomputed (its check fails).
    """
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    except OSError:
        try:
            tmp.unlink()
        except OSError:
            pass
