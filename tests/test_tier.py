"""The tiered start (mfv_jsb/loop/tier.py): a command whose loops are not compiled flies on the
Python path, which is allowed only because every shipped study's files are the same bytes on
either tier; the choice, the markers, ``mfv-jsb warm`` and ``-v``; a damaged or unwritable
compile cache."""

from __future__ import annotations

import json
import os
import random
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest

from mfv_jsb import jit, memo
from mfv_jsb.loop import tier
from mfv_jsb.loop.simulate import layout_of
from mfv_jsb.plants import jsbsim as jsbsim_plant
from mfv_jsb.studies.scenario import ScenarioError, load_study, read_yaml
from mfv_jsb.studies.study import fly_study

ROOT = Path(__file__).resolve().parent.parent
needs_jit = pytest.mark.skipif(not jit.ENABLED, reason="MFV_JSB_NO_JIT: there is one tier only")

#: The shipped studies (campaign, tuning and frontier files are not: their runs are covered by the
#: studies of their arms, scenarios/campaign-*-arms.yaml and tune-*-cases.yaml).
STUDIES = sorted(p.name for p in (ROOT / "scenarios").glob("*.yaml")
                 if not any(k in (read_yaml(p) or {}) for k in ("campaign", "tune", "frontier")))

#: [choice] Every run is compared over its first SHORT_S seconds (the trim, the start of the
#: guidance and of the morphing, the realism blocks' first samples): flying all ~90 runs of
#: 140 s on the Python path takes ~10 CPU minutes. The kernels' later branches (fault onsets at
#: 10-60 s, biases, the morphing's end, breaches) are covered by FULL: the first run of each
#: (loop, plant) in STUDIES' order flies its whole duration on both tiers.
SHORT_S = 12.0


def _first_of_each_loop() -> set[tuple[str, str, str]]:
    seen, firsts = set(), set()
    for name in STUDIES:
        for plant in ("jsbsim", "reduced"):
            try:
                study = load_study(ROOT / "scenarios" / name, plant)
            except ScenarioError:
                continue
            for spec in study.runs:
                key = (layout_of(spec), plant)
                if key not in seen:
                    seen.add(key)
                    firsts.add((name, plant, spec.name))
    return firsts


FULL = _first_of_each_loop()


def _study_on(name: str, plant: str):
    study = load_study(ROOT / "scenarios" / name, plant)
    runs = tuple(s if (name, plant, s.name) in FULL else replace(s, duration_s=min(SHORT_S, s.duration_s))
                 for s in study.runs)
    return replace(study, runs=runs)


def _fly(study, out: Path, python: bool, monkeypatch) -> None:
    """Fly ``study`` on one tier, computing every trim afresh (no memo shared between tiers)."""
    monkeypatch.setattr(memo, "memo_dir", lambda: None)
    jsbsim_plant._trim.cache_clear()
    jit.use_python(python)
    try:
        fly_study(study, out, figures=False, workers=1)
    finally:
        jit.use_python(False)
        jsbsim_plant._trim.cache_clear()


@needs_jit
@pytest.mark.parametrize("plant", ["jsbsim", "reduced"])
@pytest.mark.parametrize("name", STUDIES)
def test_every_shipped_study_writes_the_same_bytes_on_both_tiers(name, plant, tmp_path, monkeypatch):
    try:
        study = _study_on(name, plant)
    except ScenarioError as exc:                 # a lateral study on the reduced plant
        assert plant == "reduced" and "longitudinal" in str(exc)
        pytest.skip("lateral: JSBSim only")
    _fly(study, tmp_path / "compiled", False, monkeypatch)
    _fly(study, tmp_path / "python", True, monkeypatch)
    for spec in study.runs:
        for f in ("timeseries.csv", "metrics.json", "events.json"):
            a, b = (_unclocked(tmp_path / t / study.name / spec.name / f) for t in ("compiled", "python"))
            assert a == b, f"{name} [{plant}] {spec.name}/{f} differs between the tiers"


#: Entries that hold the clock (a run's wall time): they differ from one flight to the next.
CLOCK = {"wall_s", "started_utc", "finished_utc"}


def _unclocked(path: Path) -> bytes:
    """The file's bytes; for JSON, its content without the clock entries, every float as written."""
    if path.suffix != ".json":
        return path.read_bytes()

    def drop(data):
        if isinstance(data, dict):
            return {k: drop(v) for k, v in data.items() if k not in CLOCK}
        return [drop(v) for v in data] if isinstance(data, list) else data
    return json.dumps(drop(json.loads(path.read_bytes()))).encode()


def test_the_python_tier_binds_every_kernel_to_its_plain_function():
    from mfv_jsb.control import smc_ppc
    from mfv_jsb.vehicle import model
    compiled, law = model.subsystems_kernel, smc_ppc.SmcPpc.kernel
    jit.use_python(True)
    try:
        assert jit.python_tier()
        assert model.subsystems_kernel is jit.python_function(compiled)
        assert smc_ppc.SmcPpc.kernel is jit.python_function(law)     # a class attribute too
        assert smc_ppc.step_kernel is smc_ppc.SmcPpc.kernel
        assert not hasattr(smc_ppc.SmcPpc.kernel, "overloads")       # a plain function
    finally:
        jit.use_python(False)
    assert model.subsystems_kernel is compiled and smc_ppc.SmcPpc.kernel is law


@needs_jit
def test_a_module_imported_after_a_switch_is_rebound_at_the_next(monkeypatch):
    """The switch reads a module whole once, then only modules holding kernels and new ones."""
    import types

    from mfv_jsb.vehicle import model
    compiled = model.subsystems_kernel
    jit.use_python(True)
    jit.use_python(False)                         # every module read: this one is new below
    late = types.ModuleType("mfv_jsb_test_late")
    late.k = compiled
    monkeypatch.setitem(sys.modules, late.__name__, late)
    jit.use_python(True)
    try:
        assert late.k is jit.python_function(compiled)
    finally:
        jit.use_python(False)
    assert late.k is compiled                     # read again: it holds a kernel


@needs_jit
def test_choice_python_for_small_cold_work_compiled_for_large_or_cached(tmp_path, monkeypatch):
    monkeypatch.setattr(jit, "CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("MFV_JSB_TIER", raising=False)
    runs = load_study(ROOT / "scenarios" / "scenario2.yaml").runs
    small = tier.choose(runs)
    assert small.tier == tier.PYTHON and small.missing == small.loops == 3
    assert "mfv-jsb warm" in small.describe()
    # a long study: 102 x 140 s on JSBSim is 33 s longer on the Python path, compiling 18 s
    assert tier.choose(runs * 34).tier == tier.COMPILED
    reduced = load_study(ROOT / "scenarios" / "scenario2.yaml", "reduced").runs
    assert tier.choose(reduced * 10).tier == tier.COMPILED
    for spec in runs:
        tier.mark_compiled(layout_of(spec), spec.plant)
    cached = tier.choose(runs)
    assert cached.tier == tier.COMPILED and cached.missing == 0
    assert tier.choose(reduced).missing == 3                  # markers are per plant
    monkeypatch.setenv("MFV_JSB_TIER", "python")
    assert tier.choose(runs).tier == tier.PYTHON
    monkeypatch.setenv("MFV_JSB_TIER", "compiled")
    assert tier.choose(reduced).tier == tier.COMPILED


@needs_jit
@pytest.mark.parametrize("found", [False, True], ids=["found-compiled", "found-python"])
def test_a_command_called_in_process_leaves_it_on_the_tier_it_found(found, tmp_path, monkeypatch,
                                                                    capsys):
    """``cli.main(argv)`` picks its command's tier, then gives the caller's back. It had left
    its process on the Python path: every later flight of a pytest worker flew there."""
    from mfv_jsb.cli import main

    monkeypatch.delenv("MFV_JSB_TIER", raising=False)
    # an empty cache: Python for validate; a marked one: compiled (nothing is compiled either way)
    monkeypatch.setattr(jit, "CACHE_DIR", str(tmp_path / "cache"))
    if found:
        spec = load_study(ROOT / "scenarios" / "scenario2.yaml").runs[0]
        tier.mark_compiled(layout_of(spec), spec.plant)
    jit.use_python(found)
    try:
        assert main(["validate", "scenario2.yaml", "-v"]) == 0
        picked = "compiled" if found else "python"
        assert f"tier: {picked} (" in capsys.readouterr().err      # it did switch
        assert jit.python_tier() is found
    finally:
        jit.use_python(False)
    assert not list((tmp_path / "cache").rglob("*.nb[ic]"))


TINY = """
study: {name: tiny, description: one short run}
seed: 0
defaults: {preset: paper-scenario2, envelope: paper-scenario2, faults: {case: 2}, plant: reduced}
runs:
  - {name: smc_ppc, controller: smc_ppc, time: {duration_s: 2.0}}
"""


def _cli(args: list[str], cache: Path | None, cwd: Path) -> subprocess.CompletedProcess:
    """The command in a child, with compile cache ``cache`` (None: the suite's own)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    if cache is not None:
        env["MFV_JSB_CACHE_DIR"] = str(cache)
    env.pop("MFV_JSB_TIER", None)
    return subprocess.run([sys.executable, "-m", "mfv_jsb", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)


@needs_jit
def test_a_cold_run_flies_python_says_so_with_v_and_compiles_nothing(tmp_path):
    (tmp_path / "tiny.yaml").write_text(TINY)
    cache = tmp_path / "cache"
    r = _cli(["run", "tiny.yaml", "--out", "out", "--no-figures", "-v"], cache, tmp_path)
    assert r.returncode == 0, r.stderr
    assert "tier: python (1 of 1 loops not in the compile cache" in r.stderr
    assert (tmp_path / "out" / "tiny" / "smc_ppc" / "timeseries.csv").is_file()
    assert not list(cache.rglob("*.nb[ic]")), "the Python tier compiled something"
    quiet = _cli(["run", "tiny.yaml", "--out", "out2", "--no-figures"], cache, tmp_path)
    assert quiet.returncode == 0 and "tier:" not in quiet.stderr


@needs_jit
def test_validate_and_trim_on_a_cold_cache_compile_nothing_and_mark_nothing(tmp_path):
    """A plugin study's probe flew on the Python path but used to compile the kernels its trim
    and packing call (5 s) and to mark its loop compiled, which it was not."""
    cache = tmp_path / "cache"
    v = _cli(["validate", "example-own-controller.yaml", "-v"], cache, tmp_path)
    assert v.returncode == 0 and "ok, study 'example-own-controller'" in v.stdout, v.stderr
    assert "tier: python (an empty compile cache, and nothing long to fly)" in v.stderr
    t = _cli(["trim", "--plant", "reduced"], cache, tmp_path)
    assert t.returncode == 0 and json.loads(t.stdout)["throttle"] > 0.0, t.stderr
    assert not list(cache.rglob("*.nb[ic]")), "compiled for a validate or a trim"
    assert not list(cache.rglob("tiers/*")), "a loop marked compiled that never flew compiled"


@needs_jit
def test_warm_compiles_a_files_loops_then_a_run_flies_compiled(tmp_path):
    # [choice] in the suite's own cache: an empty one would compile every kernel (15-60 s)
    (tmp_path / "tiny.yaml").write_text(TINY)
    w = _cli(["warm", "tiny.yaml"], None, tmp_path)
    assert w.returncode == 0, w.stderr
    assert "warm: 1/1 smc_ppc [reduced]" in w.stderr and "warm: 1 loops" in w.stdout
    spec = load_study(tmp_path / "tiny.yaml").runs[0]
    assert tier.is_cached(layout_of(spec), "reduced")
    r = _cli(["run", "tiny.yaml", "--out", "out", "--no-figures", "-v"], None, tmp_path)
    assert r.returncode == 0 and "tier: compiled (every loop is in the compile cache)" in r.stderr
    both = _cli(["warm", "tiny.yaml", "--plant", "both"], None, tmp_path)
    assert both.returncode == 0 and "warm: 2 loops" in both.stdout, both.stderr
    assert "smc_ppc [jsbsim]" in both.stderr and tier.is_cached(layout_of(spec), "jsbsim")
    bad = _cli(["warm", "nowhere.yaml"], None, tmp_path)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1


KERNEL = """
import math
from mfv_jsb.jit import kernel

@kernel
def f(x):
    return math.exp(x) * 3.0 + 1.0
"""
CALL = "import sys; sys.path.insert(0, sys.argv[1]); import tiny_kernel; print(repr(tiny_kernel.f(0.3)))"


def _kernel_call(folder: Path, cache: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "MFV_JSB_CACHE_DIR": str(cache), "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-c", CALL, str(folder)], env=env, capture_output=True,
                          text=True, timeout=300)


TOGETHER = """
import os, sys, time
sys.path.insert(0, sys.argv[1])
import tiny_kernel
open(sys.argv[2] + str(os.getpid()), "w").close()
while not os.path.exists(sys.argv[2]):        # both children call the kernel at the same moment
    time.sleep(0.001)
tiny_kernel.f(0.3)
print(tiny_kernel.f.stats.cache_misses[tiny_kernel.f.signatures[0]])
"""


@needs_jit
def test_processes_on_a_cold_cache_compile_a_kernel_once(tmp_path):
    """Two processes want the same uncached kernel at once: one compiles it, the other waits
    and loads what it saved (without the lock both compiled: 1 + 1 misses)."""
    (tmp_path / "tiny_kernel.py").write_text(KERNEL)
    env = {**os.environ, "MFV_JSB_CACHE_DIR": str(tmp_path / "cache"), "PYTHONPATH": str(ROOT)}
    go = tmp_path / "go"
    procs = [subprocess.Popen([sys.executable, "-c", TOGETHER, str(tmp_path), str(go)], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    ready = [tmp_path / f"go{p.pid}" for p in procs]
    t0 = time.monotonic()
    while not all(r.exists() for r in ready) and time.monotonic() - t0 < 120:
        time.sleep(0.01)                          # both imported (numba, the module) and waiting
    go.touch()
    outs = [p.communicate(timeout=300) for p in procs]
    assert all(p.returncode == 0 for p in procs), outs
    assert sorted(int(out) for out, _ in outs) == [0, 1], outs


@needs_jit
@pytest.mark.parametrize("damaged", ["nbi", "nbc"])
def test_a_damaged_cache_entry_is_compiled_again_once_with_one_line(damaged, tmp_path):
    (tmp_path / "tiny_kernel.py").write_text(KERNEL)
    cache = tmp_path / "cache"
    first = _kernel_call(tmp_path, cache)
    assert first.returncode == 0 and first.stderr == "", first.stderr
    files = list(cache.rglob(f"*.{damaged}"))
    assert files
    noise = random.Random(454)                # [choice] seeded: the same damage on every run
    for f in files:
        f.write_bytes(noise.randbytes(f.stat().st_size or 64))
    again = _kernel_call(tmp_path, cache)
    assert again.returncode == 0, again.stderr
    assert again.stdout == first.stdout                         # the same result, recompiled
    lines = again.stderr.strip().splitlines()
    assert len(lines) == 1 and "damaged entry" in lines[0] and "compiling it again" in lines[0]
    third = _kernel_call(tmp_path, cache)                       # rebuilt: no warning any more
    assert third.stdout == first.stdout and third.stderr == ""


@needs_jit
def test_what_cpython_s_unpickler_prints_of_damaged_bytes_is_inside_the_one_line(capfd):
    # CI saw a second stderr line: on some damaged bytes CPython 3.11's unpickler also prints
    # "SystemError: deallocated bytearray object has exported buffers" through PyErr_Print,
    # which calls sys.excepthook. [choice] The load does what PyErr_Print does, as the real
    # bytes reproduce it only now and then (it depends on the allocator).
    from types import SimpleNamespace

    def guarded(load):
        d = SimpleNamespace(_cache=SimpleNamespace(load_overload=load,
                                                   _cache_file=SimpleNamespace(_index_path="")))
        jit._guard_cache(d)
        return d._cache.load_overload

    def damaged_load(sig, target_context):
        err = SystemError("deallocated bytearray object has exported buffers")
        sys.excepthook(SystemError, err, None)
        raise MemoryError

    assert guarded(damaged_load)(None, None) is None           # a miss: compiled again
    err = capfd.readouterr().err
    assert "exported buffers" not in err and sys.excepthook is sys.__excepthook__, err
    calls = []
    hook, sys.excepthook = sys.excepthook, lambda *exc: calls.append(exc)
    try:                                      # a load that succeeds keeps what was printed
        printing = guarded(lambda *a: (sys.excepthook(ValueError, ValueError("x"), None), 7)[1])
        assert printing(None, None) == 7 and len(calls) == 1
    finally:
        sys.excepthook = hook


@needs_jit
def test_an_unwritable_cache_compiles_uncached_with_one_line(tmp_path):
    (tmp_path / "tiny_kernel.py").write_text(KERNEL)
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")        # [choice] unwritable even for root (tests run as root in CI)
    r = _kernel_call(tmp_path, blocker / "cache")
    assert r.returncode == 0, r.stderr
    assert r.stdout == _kernel_call(tmp_path, tmp_path / "ok").stdout
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "cannot be written" in lines[0] and "without a cache" in lines[0]
    (tmp_path / "tiny.yaml").write_text(TINY)
    run = _cli(["run", "tiny.yaml", "--out", "out", "--no-figures"], blocker / "cache", tmp_path)
    assert run.returncode == 0, run.stderr
    assert len(run.stderr.strip().splitlines()) == 1
    assert (tmp_path / "out" / "tiny" / "complete.json").is_file()
