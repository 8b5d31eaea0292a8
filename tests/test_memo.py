"""The on-disk memo of pure results (mfv_jsb.memo) and the reduced trim through it: a hit is bitwise
the fresh result, a changed input, aircraft or source misses, a damaged entry is recomputed."""

import dataclasses
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from mfv_jsb import jit, memo
from mfv_jsb.vehicle import paths
from mfv_jsb.vehicle.aero import load_aircraft
from mfv_jsb.vehicle.model import ReducedModel, Trim, TrimError

AERO = load_aircraft()


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """An empty memo in a temporary compile-cache folder."""
    monkeypatch.setattr(jit, "CACHE_DIR", str(tmp_path / "numba-test"))
    return tmp_path / "numba-test" / "memo"


def _bits(tr: Trim) -> tuple[str, ...]:
    return tuple(float(getattr(tr, f.name)).hex() for f in dataclasses.fields(tr))


def _fresh(model: ReducedModel, *args) -> Trim:
    """The trim computed, no memo involved."""
    alpha, de, thr = model._solve_trim(*args)
    V, h, xi, gamma = args
    return Trim(V, h, xi, gamma, alpha, alpha + gamma, de, thr)


def _entries(cache: Path) -> int:
    return sum(len(p.read_text().splitlines()) for p in cache.glob("*.txt"))


def test_a_hit_is_bitwise_the_fresh_trim_and_does_not_compute(cache, monkeypatch):
    model = ReducedModel(AERO)
    first = model.trim(50.0, 3000.0, 0.25, 0.01)           # computed, then kept
    assert _entries(cache) == 1
    monkeypatch.setattr(ReducedModel, "_solve_trim", lambda *a: pytest.fail("recomputed on a hit"))
    again = ReducedModel(AERO).trim(50.0, 3000.0, 0.25, 0.01)
    assert _bits(again) == _bits(first)
    monkeypatch.undo()
    assert _bits(first) == _bits(_fresh(model, 50.0, 3000.0, 0.25, 0.01))
    monkeypatch.setattr(jit, "CACHE_DIR", "")                # no compile cache: no memo at all
    assert _bits(ReducedModel(AERO).trim(50.0, 3000.0, 0.25, 0.01)) == _bits(first)


@pytest.mark.parametrize("change", ["V", "h", "xi", "gamma", "g", "scales"])
def test_a_changed_input_misses(cache, change):
    base = dict(V=50.0, h=3000.0, xi=0.5, gamma=0.0)
    ReducedModel(AERO).trim(**base)
    args, kw = dict(base), {}
    if change in args:
        args[change] += 1e-3 if change != "V" else 0.5
    elif change == "g":
        kw["g"] = 9.81
    else:
        kw["scales"] = {"Cm": 1.05}
    model = ReducedModel(AERO, **kw)
    got = model.trim(**args)
    assert _entries(cache) == 2
    assert _bits(got) == _bits(_fresh(model, *args.values()))


def test_a_changed_aircraft_file_misses(cache, tmp_path):
    ReducedModel(AERO).trim(50.0, 3000.0, 0.0)
    text = paths.aircraft_file().read_text()
    heavier, n = re.subn(r"(<emptywt unit=\"LBS\">\s*)([0-9.]+)", lambda m: f"{m[1]}{float(m[2]) + 50.0}", text)
    assert n == 1
    (tmp_path / "mfv.xml").write_text(heavier)
    model = ReducedModel(load_aircraft(tmp_path / "mfv.xml"))
    got = model.trim(50.0, 3000.0, 0.0)
    assert _entries(cache) == 2
    assert _bits(got) == _bits(_fresh(model, 50.0, 3000.0, 0.0, 0.0))
    assert got.alpha != ReducedModel(AERO).trim(50.0, 3000.0, 0.0).alpha    # it is another aircraft


def test_a_changed_source_misses(cache, monkeypatch):
    calls = []
    compute = lambda: calls.append(1) or (1.5, -2.0)        # noqa: E731
    assert memo.remembered("f", b"k", 2, compute) == (1.5, -2.0)
    assert memo.remembered("f", b"k", 2, compute) == (1.5, -2.0) and len(calls) == 1
    assert memo.remembered("g", b"k", 2, compute) and len(calls) == 2           # another function
    monkeypatch.setattr(memo, "source_digest", lambda: "edited")
    assert memo.remembered("f", b"k", 2, compute) and len(calls) == 3


@pytest.mark.parametrize("damage", ["digit", "truncate", "garbage", "binary", "length"])
def test_a_damaged_entry_is_recomputed_never_trusted(cache, damage):
    model = ReducedModel(AERO)
    good = model.trim(50.0, 3000.0, 0.0)
    (path,) = cache.glob("*.txt")
    line = path.read_text()
    key, values, check = line.split()
    if damage == "digit":           # a plausible value that is not the one written
        bad = f"{key} {values.replace('p-', 'p-1', 1)} {check}\n"
    elif damage == "truncate":
        bad = line[: len(line) // 2]
    elif damage == "garbage":
        bad = f"{key} not,floats,at-all {check}\n"
    elif damage == "binary":
        path.write_bytes(b"\xff\xfe\x00" * 40)
        bad = None
    else:                           # two values where the trim keeps three, with a good check
        short = ",".join(values.split(",")[:2])
        bad = f"{key} {short} {memo._check(key, short)}\n"
    if bad is not None:
        path.write_text(bad)
    again = ReducedModel(AERO).trim(50.0, 3000.0, 0.0)
    assert _bits(again) == _bits(good)
    assert path.read_text() == line                     # the entry is written again, whole


def test_a_bucket_keeps_its_newest_entries(cache):
    for i in range(memo.BUCKET_SIZE + 5):
        memo.remembered("f", bytes([0]) + i.to_bytes(4, "little"), 1, lambda: (float(i),))
    assert all(len(p.read_text().splitlines()) <= memo.BUCKET_SIZE for p in cache.glob("*.txt"))


def test_failures_are_not_kept(cache):
    with pytest.raises(TrimError):
        ReducedModel(AERO).trim(5.0, 3000.0, 0.0)        # below stall
    assert _entries(cache) == 0


def test_an_unwritable_memo_still_computes(cache):
    cache.parent.mkdir(parents=True)
    cache.write_text("a file where the folder should be")
    assert _bits(ReducedModel(AERO).trim(50.0, 3000.0, 0.0)) == \
        _bits(_fresh(ReducedModel(AERO), 50.0, 3000.0, 0.0, 0.0))


@pytest.mark.skipif(not jit.ENABLED, reason="the memo lives in the compile cache")
def test_a_warm_trim_does_not_import_scipy_optimize(tmp_path):
    code = ("import sys; from mfv_jsb.vehicle.aero import load_aircraft; "
            "from mfv_jsb.vehicle.model import ReducedModel; "
            "print(ReducedModel(load_aircraft()).trim(50.0, 3000.0, 0.0).alpha.hex(), "
            "'scipy.optimize' in sys.modules)")
    env = {**os.environ, "MFV_JSB_CACHE_DIR": str(tmp_path)}
    cold, warm = (subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                 check=True).stdout.split() for _ in range(2))
    assert cold[1] == "True" and warm == [cold[0], "False"]
