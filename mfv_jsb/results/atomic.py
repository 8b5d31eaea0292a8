"""Files written atomically: the bytes go to a temporary file in the target's folder, which is
then moved over the target with ``os.replace``; an interrupted write leaves either the previous
file or none, never a truncated one that looks complete.

Every result file (:mod:`mfv_jsb.results.report`, :mod:`mfv_jsb.results.plots`, comparisons,
campaigns) is written through these two functions.
"""

from __future__ import annotations

import os
import secrets
from pathlib import Path

__all__ = ["atomic_write_bytes", "atomic_write_text"]


def atomic_write_bytes(path: Path | str, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder + ``os.replace``).

    Parameters
    ----------
    path : path-like
        Target file; its folder is created if needed.
    data : bytes
        The whole content.

    Returns
    -------
    Path
        The target path.

    Raises
    ------
    OSError
        The write failed (a full disk: ``errno.ENOSPC``); its ``filename`` is ``path``.

    Notes
    -----
    On any error the temporary file is removed and the target is left as it was (absent
    or with its previous content).
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        # not tempfile.mkstemp: its files are private (0600); these get the usual umask modes
        tmp = path.parent / f".{path.name}.{secrets.token_hex(6)}.tmp"
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    except OSError as exc:
        raise _naming(exc, path) from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(exc, OSError):
            raise _naming(exc, path) from None
        raise
    return path


def _naming(exc: OSError, path: Path) -> OSError:
    """``exc`` naming the target ``path`` (a failed write names no file; a full disk must)."""
    exc.filename, exc.filename2 = str(path), None
    return exc


def atomic_write_text(path: Path | str, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; see :func:`atomic_write_bytes`."""
    return atomic_write_bytes(path, text.encode("utf-8"))
