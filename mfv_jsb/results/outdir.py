"""Output folders you can trust: whose a folder is, one writer at a time, a completion record last.

A study folder (``OUT/<study>``), campaign folder (``OUT/<campaign>``) or tuning folder
(``OUT/<tuning>``) carries:

- ``.mfv-jsb.json``, the marker: ``{"kind": "study" | "campaign" | "tune", "name": ...}``, written when
  the folder is claimed;
- ``.lock``, locked (``fcntl.flock``, exclusive, non-blocking) by the process writing the folder;
  a second writer is refused with one line (:class:`FolderError`, exit code 2). The kernel drops
  the lock when its holder exits, however it exits, so a killed run never leaves the folder
  locked. [choice] stdlib ``fcntl``, no new dependency (the project runs on POSIX);
- ``complete.json``, the completion record, removed when a writer claims the folder and written
  last (what was flown, statuses, package version, times). A folder without it is incomplete,
  whatever else it holds.

Policy [choice]: a study, campaign or tuning may write into a folder that does not exist, is empty
or is marked with its own kind. A folder of another kind (marked, or a pre-marker campaign with its
``manifest.json`` / ``results.csv``) is refused even with ``--force``: a study never overwrites
a campaign's files, nor a campaign a study's. An unmarked folder holding anything else is refused
unless ``--force`` (studies; it then becomes a study folder). A study claiming its folder clears
the previous study's files first (:func:`mfv_jsb.studies.study.fly_study`).
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import fcntl
import json
import os
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any, Literal

MARKER, LOCK, COMPLETE = ".mfv-jsb.json", ".lock", "complete.json"
Kind = Literal["study", "campaign", "tune", "frontier"]
#: The kinds of folder, each never written by another.
KINDS = ("study", "campaign", "tune", "frontier")
#: Files by which a folder written before markers existed is recognised as a campaign's.
_CAMPAIGN_FILES = ("manifest.json", "results.csv")


class FolderError(ValueError):
    """An output folder that cannot be written now (one line; exit code 2)."""


def utc_now() -> str:
    """The current UTC time, ISO 8601 to the second."""
    return _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()


def owner(folder: Path) -> tuple[str | None, str | None]:
    """(kind, name) of whatever owns ``folder``.

    Returns
    -------
    (kind, name)
        From the marker; ``("campaign", None)`` for an unmarked folder with a campaign's files;
        ``("other", None)`` for any other non-empty folder; ``(None, None)`` for a folder that
        does not exist or holds nothing but a lock file.
    """
    folder = Path(folder)
    if not folder.is_dir():
        return None, None
    try:
        marker = json.loads((folder / MARKER).read_text(encoding="utf-8"))
        return str(marker["kind"]), str(marker.get("name"))
    except (OSError, ValueError, KeyError, TypeError):
        pass
    names = {p.name for p in folder.iterdir()} - {LOCK}
    if names & set(_CAMPAIGN_FILES):
        return "campaign", None
    return ("other", None) if names else (None, None)


def check_folder(folder: Path, kind: Kind, force: bool = False) -> None:
    """Refuse a folder ``kind`` may not write into (module docstring), before anything is written.

    Raises
    ------
    FolderError
        The folder is a file, belongs to the other kind, or (without ``force``) holds other files.
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise FolderError(f"{folder}: exists and is not a folder; choose another --out")
    have, name = owner(folder)
    if have in (None, kind):
        return
    if have in KINDS:
        named = f" {name!r}" if name else ""
        raise FolderError(f"{folder}: holds the results of the {have}{named}; a {kind} never "
                          f"overwrites a {have}'s files: choose another --out or another name")
    if not force:
        hint = (", or pass --force to write there (a study's files in it are replaced, other files kept)"
                if kind == "study" else "")
        raise FolderError(f"{folder}: holds files that are not an mfv-jsb {kind}'s (no {MARKER}); "
                          f"choose another --out{hint}")


@contextlib.contextmanager
def claim(folder: Path, kind: Kind, name: str, force: bool = False) -> Iterator[Path]:
    """Hold ``folder`` for one writer: check it, lock it, drop its completion record, mark it.

    Parameters
    ----------
    folder
        The study or campaign folder (created if needed, once the checks pass).
    kind, name
        What writes it (recorded in the marker).
    force
        Take over an unmarked folder holding other files (:func:`check_folder`).

    Yields
    ------
    Path
        ``folder``, locked until the block ends.

    Raises
    ------
    FolderError
        :func:`check_folder` refuses it, or another process holds its lock.
    """
    folder = Path(folder)
    check_folder(folder, kind, force)               # nothing written for a refused folder
    folder.mkdir(parents=True, exist_ok=True)
    fd = os.open(folder / LOCK, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            if exc.errno not in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                raise
            holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "?"
            raise FolderError(f"{folder}: being written by another mfv-jsb process (pid {holder}); "
                              "wait for it to finish or choose another --out") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        check_folder(folder, kind, force)           # again, now that no one else can write it
        with contextlib.suppress(FileNotFoundError):
            (folder / COMPLETE).unlink()            # from here on the folder is incomplete
        _write_json(folder / MARKER, {"kind": kind, "name": name})
        yield folder
    finally:
        os.close(fd)                                # releases the lock


def _write_json(path: Path, data: Mapping[str, Any]) -> Path:
    from mfv_jsb.results.report import atomic_write_text, to_json
    return atomic_write_text(path, to_json(data))


def write_complete(folder: Path, kind: Kind, name: str, record: Mapping[str, Any]) -> Path:
    """Write ``complete.json`` into ``folder``: call it last, once everything else is written.

    ``record`` (what was flown, statuses, ...) is stored with ``kind``, ``name``, the package
    and JSBSim versions and ``finished_utc``.
    """
    import jsbsim

    import mfv_jsb
    return _write_json(Path(folder) / COMPLETE, {
        "kind": kind, "name": name, **record, "package_version": mfv_jsb.__version__,
        "jsbsim_version": jsbsim.__version__, "finished_utc": utc_now()})


def read_complete(folder: Path) -> dict[str, Any] | None:
    """The completion record of ``folder``, or None when it is incomplete (no or unreadable record)."""
    try:
        data = json.loads((Path(folder) / COMPLETE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


__all__ = ["COMPLETE", "LOCK", "MARKER", "FolderError", "check_folder", "claim", "owner",
           "read_complete", "utc_now", "write_complete"]
