"""Which controllers exist: the package's own, third-party ones and ones named by import path.

- the package's: :data:`BUILTIN` (one line per controller file);
- third-party packages: an entry point in the group ``mfv_jsb.controllers`` whose value is a
  :class:`~mfv_jsb.control.interface.Controller` subclass, e.g. in their ``pyproject.toml``::

      [project.entry-points."mfv_jsb.controllers"]
      pitch_pid = "mypkg.pitch_pid:PitchSpeedPID"

- an import path ``module:Class`` anywhere a controller name is accepted (a scenario's
  ``controller:``), the scenario file's folder being importable, or a file path
  ``some/dir/file.py:Class`` relative to that folder (the file's folder is made importable and
  the file imported as module ``file``). Like any plugin system, this runs the code the name
  points to: only fly scenario files you trust.
"""

from __future__ import annotations

import importlib
import sys
from functools import lru_cache
from importlib.metadata import entry_points
from pathlib import Path
from typing import Sequence

from mfv_jsb.control.interface import Controller, check

#: The package's controllers, as import paths.
BUILTIN = ("mfv_jsb.control.smc_ppc:SmcPpc", "mfv_jsb.control.smc:Smc",
           "mfv_jsb.control.smc_rl:SmcRl", "mfv_jsb.control.smc_ppc_ftc:SmcPpcFtc")
#: The entry-point group third-party controllers register in.
ENTRY_POINT_GROUP = "mfv_jsb.controllers"


def _load(path: str) -> type[Controller]:
    module, _, attr = path.partition(":")
    if not module or not attr:
        raise KeyError(f"controller {path!r}: expected a registered name or module:Class")
    try:
        obj = importlib.import_module(module)
        for part in attr.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError) as exc:
        raise KeyError(f"controller {path!r}: cannot import it ({exc})") from None
    try:
        return check(obj)
    except ValueError as exc:
        raise KeyError(str(exc)) from None


@lru_cache(maxsize=1)
def registered() -> dict[str, type[Controller]]:
    """Name -> controller: the package's, then the entry points' (a clash keeps the package's)."""
    out = {}
    for path in BUILTIN:
        cls = _load(path)
        out[cls.name] = cls
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        try:
            cls = check(ep.load())
        except Exception as exc:                    # noqa: BLE001 - a broken plugin is reported
            print(f"mfv-jsb: entry point {ep.name} = {ep.value}: {exc}", file=sys.stderr)
            continue
        out.setdefault(cls.name, cls)
    return out


def resolve(name: str, search_path: Sequence[str] = ()) -> type[Controller]:
    """The controller called ``name``: a registered name or an import path ``module:Class``.

    ``search_path`` folders are made importable first (a scenario file's folder).

    Raises
    ------
    KeyError
        One line naming the valid names, or why the import path does not resolve.
    """
    known = registered()
    if name in known:
        return known[name]
    if ":" not in name:
        raise KeyError(f"unknown controller {name!r}; valid: {', '.join(sorted(known))} "
                       "or module:Class")
    module, _, attr = name.rpartition(":")
    folders = list(search_path)
    if module.endswith(".py"):                     # a file, relative to the first search folder
        path = Path(search_path[0] if search_path else ".", module).resolve()
        folders.append(str(path.parent))
        name = f"{path.stem}:{attr}"
    for folder in folders:
        if folder not in sys.path:
            sys.path.insert(0, folder)
    return _load(name)
