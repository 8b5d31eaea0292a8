"""A normal (non-editable) install carries the aircraft and the shipped scenarios.

The wheel is built from a copy of the sources (pip, isolated build), unpacked with
``pip install --target`` (its dependencies are this environment's) and used from a folder that
is not the checkout. The sdist is built and must hold what a wheel is built from.
"""

import json
import os
import shutil
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SOURCES = ("pyproject.toml", "setup.py", "MANIFEST.in", "README.md", "mfv_jsb", "aircraft", "scenarios",
           "docs/examples")
DATA = sorted([f"aircraft/mfv/{p.name}" for p in (ROOT / "aircraft" / "mfv").glob("*.xml")]
              + [f"scenarios/{p.name}" for p in (ROOT / "scenarios").glob("*.yaml")]
              + [f"scenarios/schemas/{p.name}" for p in (ROOT / "scenarios" / "schemas").glob("*.json")]
              + [f"docs/examples/{p.name}" for p in (ROOT / "docs" / "examples").glob("*.py")])


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """(source copy, wheel, sdist)."""
    tmp = tmp_path_factory.mktemp("pkg")
    src = tmp / "src"
    src.mkdir()
    for name in SOURCES:
        p = ROOT / name
        if p.is_dir():
            shutil.copytree(p, src / name, ignore=shutil.ignore_patterns("__pycache__", "data"))
        else:
            shutil.copy2(p, src / name)
    dist = tmp / "dist"
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(dist), str(src)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    proc = subprocess.run([sys.executable, "-c", f"from setuptools import build_meta as b; b.build_sdist({str(dist)!r})"],
                          cwd=src, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return src, next(dist.glob("*.whl")), next(dist.glob("*.tar.gz"))


def test_wheel_and_sdist_carry_the_aircraft_and_scenarios(built):
    _, wheel, sdist = built
    names = set(zipfile.ZipFile(wheel).namelist())
    assert {f"mfv_jsb/data/{f}" for f in DATA} <= names
    assert "mfv_jsb/__main__.py" in names
    with tarfile.open(sdist) as tar:
        members = {m.split("/", 1)[1] for m in tar.getnames() if "/" in m}
    assert set(DATA) | {"setup.py", "MANIFEST.in", "pyproject.toml"} <= members


def test_installed_package_runs_from_any_folder(built, tmp_path):
    _, wheel, _ = built
    target = tmp_path / "site"
    proc = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(target),
                           str(wheel)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "MFV_JSB_ROOT")}
    env["PYTHONPATH"] = str(target)

    def mfv(*args):
        return subprocess.run([sys.executable, "-m", "mfv_jsb", *args], cwd=work, env=env,
                              capture_output=True, text=True, timeout=600)

    where = subprocess.run([sys.executable, "-c", "import mfv_jsb.vehicle.paths as p, mfv_jsb.jit as j; "
                            "print(p.project_root()); print(j.CACHE_DIR)"],
                           cwd=work, env=env, capture_output=True, text=True)
    root, cache = where.stdout.split()
    assert Path(root) == target / "mfv_jsb" / "data", where.stdout + where.stderr
    # its own compile cache: numba's entries of the checkout are not this copy's (their paths)
    from mfv_jsb import jit
    assert cache != jit.CACHE_DIR or not jit.ENABLED
    listed = mfv("list")
    assert listed.returncode == 0, listed.stderr
    assert all(Path(f).name in listed.stdout for f in DATA if f.startswith("scenarios/") and f.endswith(".yaml"))
    ok = mfv("validate", "campaign-example.yaml")             # a bare name: the packaged file
    assert ok.returncode == 0 and "campaign" in ok.stdout, ok.stderr
    # every scenario `list` shows validates, the ones naming docs/examples' controller by path too
    every = subprocess.run([sys.executable, "-c", (
        "from mfv_jsb.cli import main\nfrom mfv_jsb.vehicle.paths import shipped_scenarios\n"
        "print([p.name for p in shipped_scenarios() if main(['validate', p.name]) != 0])")],
        cwd=work, env=env, capture_output=True, text=True, timeout=1200)
    assert every.returncode == 0 and every.stdout.strip().splitlines()[-1] == "[]", every.stdout + every.stderr
    flown = mfv("run", "example-own-controller.yaml", "--plant", "reduced", "--no-figures", "--out", "out")
    assert flown.returncode == 0, flown.stdout + flown.stderr
    source = json.loads((work / "out" / "example-own-controller" / "pid" / "metrics.json").read_text())
    assert Path(source["controller_source"]["path"]) == target / "mfv_jsb" / "data" / "docs" / "examples" / \
        "pitch_speed_pid.py"
    shutil.rmtree(work / "out")
    env["MFV_JSB_ROOT"] = str(ROOT)                            # the override still wins
    where = subprocess.run([sys.executable, "-c", "import mfv_jsb.vehicle.paths as p; print(p.project_root())"],
                           cwd=work, env=env, capture_output=True, text=True)
    assert Path(where.stdout.strip()) == ROOT, where.stdout + where.stderr
    assert list(work.iterdir()) == []
