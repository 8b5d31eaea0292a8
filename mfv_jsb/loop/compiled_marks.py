"""The compile cache's markers: which generated loops have flown compiled, per plant.

[choice] A marker ``<cache>/tiers/<loop module>.<plant>`` is written after a loop has flown
compiled; numba's own index files do not say whether every kernel a loop calls was compiled.
:mod:`mfv_jsb.loop.tier` reads them to choose a command's tier; :func:`mfv_jsb.loop.simulate.run`
writes them (apart from :mod:`~mfv_jsb.loop.tier`, which imports the simulator).
"""

from __future__ import annotations

import os
from pathlib import Path

from mfv_jsb import jit


def _marker_dir() -> Path | None:
    return Path(jit.CACHE_DIR, "tiers") if jit.CACHE_DIR else None


def _marker(layout, plant: str) -> Path | None:
    from mfv_jsb.loop.compose import loop_name
    folder = _marker_dir()
    return None if folder is None else folder / f"{loop_name(layout)}.{plant}"


def is_cached(layout, plant: str) -> bool:
    """True when ``layout``'s loop on ``plant`` has flown compiled with this cache (its marker)."""
    path = _marker(layout, plant)
    return path is not None and path.is_file()


def any_cached() -> bool:
    """True when some loop has flown compiled with this cache: the kernels every loop shares
    (the tables, the atmosphere, Eq. 1, the schedules) are compiled in it then."""
    folder = _marker_dir()
    try:
        return folder is not None and any(p.is_file() for p in folder.iterdir())
    except OSError:
        return False


def mark_compiled(layout, plant: str) -> None:
    """Record that ``layout``'s loop flew compiled on ``plant`` (errors ignored: only a hint).

    [choice] A cache that holds a loop holds the kernels every command shares (:func:`any_cached`),
    the CSV writer (:func:`mfv_jsb.results.csv_text.load_writer`) among them: it is compiled
    with each new marker's loop, while the command waits for the compiler anyway (3.3 s once).
    """
    if not jit.ENABLED or jit.python_tier() or jit.CACHE_PROBLEM is not None:
        return
    path = _marker(layout, plant)
    if path is None or path.exists():
        return
    from mfv_jsb.results.csv_text import load_writer

    load_writer()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        tmp.write_text("compiled\n")
        os.replace(tmp, path)
    except OSError:
        pass
