"""Controller files imported by path, each under a module name unique to its resolved path.

A controller named by a file (``some/dir/tecs.py:TECS``) is imported from that file, never by
its stem: ``tecs.py`` and ``v2/tecs.py`` are two modules, and ``ctl/json.py`` never stands for
(or shadows) the standard library's ``json``. The file ``/abs/dir/tecs.py`` becomes module
``mfv_jsb.control.plugins.d<hex of /abs/dir>.tecs``:

- its folder is a package of its own, ``mfv_jsb.control.plugins.d<hex>``, whose ``__path__`` is
  that folder, so a plugin imports the files beside it *relatively* (``from . import helpers``,
  ``from .helpers import f``), each again unique to its folder. [choice] Nothing is put on
  ``sys.path``: an absolute ``import helpers`` of a sibling fails (the message says to import
  it relatively), as it would in an installed package.
- the name is derived from the path alone (hex of the folder's bytes), so any process that
  imports this package can import the module again by name: a spawned or Dask worker
  unpickling a run's parameters (a dataclass of the plugin's module) or a generated loop that
  names the plugin's kernel (:mod:`mfv_jsb.loop.compose`).

:func:`load_file` imports a file and turns every way its import can fail (a syntax error, an
import error, an exception or ``SystemExit`` raised at import) into one :class:`PluginError`
line naming the file and, where there is one, the line. :func:`source` is a run's provenance of
its controller: where its code came from and the sha256 of that file.
"""

from __future__ import annotations

import hashlib
import importlib.abc
import importlib.machinery
import importlib.util
import keyword
import os
import sys
import traceback
from pathlib import Path
from types import ModuleType
from typing import Any

#: The package every controller file is imported under.
PACKAGE = __name__
__path__: list[str] = []          # a package: its submodules are the plugin folders (_Folders)


class PluginError(ValueError):
    """A controller file that cannot be imported (one line: the file, the line, the problem)."""


def _folder_package(folder: Path) -> str:
    return f"{PACKAGE}.d{os.fsencode(str(folder)).hex()}"


def module_name(path: Path) -> str:
    """The module name of the controller file at resolved ``path`` (unique to that path)."""
    return f"{_folder_package(path.parent)}.{path.stem}"


class _EmptyLoader(importlib.abc.Loader):
    """Loader of a plugin folder's package: an empty module whose ``__path__`` is the folder."""

    def create_module(self, spec):        # noqa: D102 - importlib's hook: the default module
        return None

    def exec_module(self, module) -> None:  # noqa: D102 - nothing to run
        pass


class _Folders(importlib.abc.MetaPathFinder):
    """Finds ``mfv_jsb.control.plugins.d<hex>``: the package of the folder the hex spells."""

    def find_spec(self, fullname, path=None, target=None):   # noqa: D102 - importlib's hook
        head, _, tail = fullname.rpartition(".")
        if head != PACKAGE or not tail.startswith("d"):
            return None
        try:
            folder = os.fsdecode(bytes.fromhex(tail[1:]))
        except ValueError:
            return None
        if not os.path.isdir(folder):
            return None
        spec = importlib.machinery.ModuleSpec(fullname, _EmptyLoader(), is_package=True)
        spec.submodule_search_locations = [folder]
        return spec


if not any(isinstance(f, _Folders) for f in sys.meta_path):
    sys.meta_path.append(_Folders())


def _where(exc: BaseException, path: Path) -> str:
    """``file line N`` of the innermost frame of ``exc`` inside ``path`` (else the file alone)."""
    if isinstance(exc, SyntaxError) and exc.filename and exc.lineno:
        return f"{exc.filename} line {exc.lineno}"
    frames = [f for f in traceback.extract_tb(exc.__traceback__) if Path(f.filename) == path]
    return f"{path} line {frames[-1].lineno}" if frames else str(path)


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def load_file(path: Path) -> ModuleType:
    """Import the controller file at ``path`` (resolved) under :func:`module_name`; once per process.

    Raises
    ------
    PluginError
        Not a ``.py`` file, a stem that is no module name, or any failure of its import (the
        file and line where it failed).
    """
    try:
        path = Path(path).resolve()
        found = path.is_file()
    except (OSError, ValueError) as exc:               # a NUL byte, a name too long, a loop
        raise PluginError(f"{str(path)[:200]!r} is not a usable path ({exc})") from None
    if path.suffix != ".py":
        raise PluginError(f"{path} is not a Python file (.py)")
    if not path.stem.isidentifier() or keyword.iskeyword(path.stem):
        raise PluginError(f"{path}: {path.stem!r} is not a Python module name (letters, digits, _)")
    if not found:
        raise PluginError(f"no such file {path}")
    name = module_name(path)
    if name in sys.modules:
        return sys.modules[name]
    try:
        importlib.import_module(_folder_package(path.parent))
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    except (Exception, SystemExit) as exc:       # noqa: BLE001 - the plugin's fault, in one line
        sys.modules.pop(name, None)
        hint = ""
        if isinstance(exc, ImportError) and exc.name and (path.parent / f"{exc.name}.py").is_file():
            hint = f" (a file beside it is imported relatively: from . import {exc.name})"
        what = "exited at import" if isinstance(exc, SystemExit) else "import failed"
        raise PluginError(f"{_where(exc, path)}: {what}: {_one_line(exc)}{hint}") from None
    return module


def sha256(path: Path | str) -> str:
    """Hex sha256 of the file at ``path``."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def source(cls: type, kind: str) -> dict[str, Any]:
    """Where controller ``cls`` came from: ``kind`` (package, entry point, module, file), its
    module and class, the file and its sha256 (None for code without a file)."""
    module = sys.modules.get(cls.__module__)
    path = getattr(module, "__file__", None)
    out: dict[str, Any] = {"kind": kind, "class": cls.__qualname__, "name": cls.name}
    if kind != "file":
        out["module"] = cls.__module__
    out["path"] = str(Path(path).resolve()) if path else None
    try:
        out["sha256"] = sha256(path) if path else None
    except OSError:
        out["sha256"] = None
    return out
