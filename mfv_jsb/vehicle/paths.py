"""Where the project's data live: the JSBSim root (aircraft/) resolved from the installed package."""

from __future__ import annotations

import os
from pathlib import Path


def project_root() -> Path:
    """The JSBSim root holding ``aircraft/mfv/mfv.xml``.

    Resolved from the package location (``pip install -e .`` keeps ``aircraft/`` beside
    ``mfv_jsb/``), never from the working directory. ``MFV_JSB_ROOT`` overrides it.

    Raises
    ------
    FileNotFoundError
        If no aircraft file is found there.
    """
    env = os.environ.get("MFV_JSB_ROOT")
    root = Path(env) if env else Path(__file__).resolve().parents[2]
    if not (root / "aircraft" / "mfv" / "mfv.xml").is_file():
        raise FileNotFoundError(
            f"aircraft/mfv/mfv.xml not found under {root}; install the project with "
            "`pip install -e .` from its checkout or set MFV_JSB_ROOT")
    return root


def aircraft_file(root: Path | None = None) -> Path:
    """Path of the aircraft XML under ``root`` (default: :func:`project_root`)."""
    return (root or project_root()) / "aircraft" / "mfv" / "mfv.xml"
