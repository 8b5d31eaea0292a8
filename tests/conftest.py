"""Shared fixtures: the aircraft data and models, built once per session."""

from pathlib import Path

import pytest
from _pytest.scope import Scope

from mfv_jsb import jit
from mfv_jsb.vehicle import aero
from mfv_jsb.vehicle.model import ReducedModel


@pytest.fixture(scope="session")
def aero_data():
    return aero.load_aircraft()


@pytest.fixture(scope="session")
def paper_model(aero_data):
    return ReducedModel(aero_data)


@pytest.fixture(autouse=True)
def _tier_left_as_found():
    """Every test leaves its worker on the tier it found (:func:`mfv_jsb.jit.use_python`). A
    test that left it on the Python path made each later test of that worker fly there: a tiny
    tuning of tests/test_smc_ppc_ftc.py took 84-115 s in the suite, 3-5 s alone (2026-12-21)."""
    def name(python: bool) -> str:
        return "Python" if python else "compiled"

    before = jit.python_tier()
    yield
    if (after := jit.python_tier()) != before:
        jit.use_python(before)
        pytest.fail(f"the test left this process on the {name(after)} tier; it found it on the "
                    f"{name(before)} tier")


def _module_fixture_instances(item) -> list[tuple]:
    """The module-scoped fixture instances ``item`` uses: (module, fixture, the indices of the
    module-wide parameters of the item, which tell a parametrized fixture's instances apart)."""
    defs = getattr(getattr(item, "_fixtureinfo", None), "name2fixturedefs", {})
    names = sorted(name for name, d in defs.items() if d and d[-1].scope == "module")
    if not names:
        return []
    callspec = getattr(item, "callspec", None)
    wide = () if callspec is None else tuple(sorted(
        (arg, i) for arg, i in callspec.indices.items()
        if callspec._arg2scope.get(arg, Scope.Function) >= Scope.Module))
    return [(item.module.__name__, name, wide) for name in names]


def pytest_collection_modifyitems(config, items):
    """Under pytest-xdist (``-n``, the README's test command): the tests that share a
    module-scoped fixture instance run in one worker (``--dist loadgroup``), so its flights are
    flown once, not once per worker; every other test goes to whichever worker is free.

    [choice] One group per set of tests linked through a shared instance (union-find), not one
    per module: a module's unrelated fixtures (tests/test_campaign.py's small campaign and each
    of its two shipped campaigns) then go to different workers, and no worker is left with a
    whole module at the end while the other waits (measured: test_campaign.py alone kept one
    worker busy for about half the suite's wall time).
    """
    parent: dict = {}

    def find(x):
        while parent.setdefault(x, x) != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    uses = [(item, _module_fixture_instances(item)) for item in items]
    for _, instances in uses:
        for other in instances[1:]:
            parent[find(other)] = find(instances[0])
    for item, instances in uses:
        if instances:
            item.add_marker(pytest.mark.xdist_group(group_name(*find(instances[0]))))


def group_name(module: str, fixture: str, wide: tuple) -> str:
    """The xdist group of the tests sharing ``module``'s ``fixture`` instance ``wide``.

    No "]" or "@" in it: xdist reads the group after the last "@" of "nodeid@group" only when no
    "]" follows it, so a name like "f[a=0]" left its tests spread over the workers, each flying
    the fixture again (tests/test_cli.py's two studies were flown four times).
    """
    return f"{module}::{fixture}" + "".join(f"/{a}={i}" for a, i in wide)


@pytest.fixture
def cli_here(capsys, monkeypatch):
    """``mfv-jsb ARGS`` answered in this process by :func:`mfv_jsb.cli.main`, returned as a
    finished :class:`subprocess.CompletedProcess` (exit code, stdout, stderr), ``cwd`` its folder.

    [choice] (issue 23, a suite that stays short) for bad input, refused before anything flies:
    a child process spends 2-3 s of CPU importing numpy, numba and the kernels before it reads
    the file; the same handler (``cli.main``, bad input -> one line, exit 2) answers here.
    Commands that fly stay in a child (the tier switch and worker pools are process-wide).
    """
    import subprocess

    from mfv_jsb.cli import main

    def call(*args, cwd=None) -> subprocess.CompletedProcess:
        if cwd is not None:
            monkeypatch.chdir(cwd)
        capsys.readouterr()
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:                 # argparse's own refusals
            code = exc.code
        out, err = capsys.readouterr()
        return subprocess.CompletedProcess(["mfv-jsb", *args], code, out, err)
    return call


@pytest.fixture
def figures_not_drawn(monkeypatch):
    """``plots.write_figure`` that records each figure (the PNG's name -> the Figure) and draws
    nothing: for a test of which figures a study writes, under which names and titles.

    [choice] (issue 23, a suite that stays short) drawing is 0.3-1 s of CPU a figure; the tests
    that check drawn files (tests/test_plots.py, tests/test_report.py) draw them. In this
    process only: call ``study_figures`` with ``workers=1``.
    """
    from mfv_jsb.results import plots

    seen: dict = {}

    def record(fig, path, dpi=plots.DPI):
        seen[Path(path).name] = fig
        return plots.figure_files(path)
    monkeypatch.setattr(plots, "write_figure", record)
    return seen
