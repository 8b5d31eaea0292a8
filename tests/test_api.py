"""The Python API (issue 10, part 5): cheap import, load a study, fly on either plant, results,
table export, trim; the README's snippet runs as written."""

import re
import subprocess
import sys
import types
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import mfv_jsb

ROOT = Path(__file__).resolve().parent.parent


def test_import_is_cheap_and_lazy():
    code = ("import sys, mfv_jsb; heavy = [m for m in ('numpy', 'numba', 'jsbsim', 'matplotlib', "
            "'mfv_jsb.api') if m in sys.modules]; print(heavy); mfv_jsb.fly; "
            "print('mfv_jsb.api' in sys.modules)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert proc.stdout.split("\n")[:2] == ["[]", "True"], proc.stdout + proc.stderr
    with pytest.raises(AttributeError):
        mfv_jsb.no_such_name
    assert {"fly", "load_study", "trim", "Result", "completion"} <= set(dir(mfv_jsb))


def test_fly_on_either_plant_matches_the_loop():
    from mfv_jsb.loop.simulate import run
    from mfv_jsb.studies.study import metrics_of
    study = mfv_jsb.load_study(ROOT / "scenarios" / "scenario2.yaml")
    spec = next(r for r in study.runs if r.controller == "smc_ppc")
    assert spec.plant == "jsbsim"
    for plant in ("reduced", "jsbsim"):
        res = mfv_jsb.fly(spec, plant=plant)
        assert res.spec.plant == plant and res.status == "ok" and res.ok
        ref = run(res.spec)
        assert np.array_equal(res.table()["theta_deg"], ref.series["theta_deg"])
        got, want = dict(res.metrics), metrics_of(ref)
        got.pop("wall_s"), want.pop("wall_s")
        assert got == want
        assert "fault" in {e.kind for e in res.events}         # case 2 onsets at 30 and 50 s


def test_table_and_dataframe(monkeypatch):
    study = mfv_jsb.load_study(ROOT / "scenarios" / "scenario2.yaml", plant="reduced")
    res = mfv_jsb.fly(study.runs[0])
    t = res.table()
    assert list(t)[:3] == ["t", "V", "alpha_deg"] and len(t["t"]) == 14001
    t["V"][:] = 0.0                                       # a copy: the result is unchanged
    assert res.table()["V"][0] > 40.0
    monkeypatch.setitem(sys.modules, "pandas", None)     # pandas absent
    with pytest.raises(ImportError, match="Result.table"):
        res.to_dataframe()
    fake = types.ModuleType("pandas")                    # pandas present: a DataFrame of table()
    fake.DataFrame = lambda data: ("frame", sorted(data))
    monkeypatch.setitem(sys.modules, "pandas", fake)
    assert res.to_dataframe() == ("frame", sorted(t))


def test_table_carries_every_logged_column_as_timeseries_csv_does():
    """A controller's own logged outputs (the example PID's integrals) are in table() too, in
    timeseries.csv's order."""
    from mfv_jsb.results.report import _timeseries_csv
    study = mfv_jsb.load_study(ROOT / "scenarios" / "example-own-controller.yaml", plant="reduced")
    res = mfv_jsb.fly(replace(study.runs[0], duration_s=1.0))
    t = res.table()
    assert list(t) == _timeseries_csv(res.run.series).split("\n", 1)[0].split(",")
    assert list(t)[-4:] == ["int_e1", "int_e2", "breached1", "breached2"] and np.isfinite(t["int_e1"]).all()   # the judged flags last


def test_trim_on_both_plants():
    red = mfv_jsb.trim(V=50.0, h=3000.0, xi=0.5)
    jsb = mfv_jsb.trim(V=50.0, h=3000.0, xi=0.5, plant="jsbsim")
    # the plants trim within 0.05 deg of alpha (paper's g vs JSBSim's effective gravity,
    # docs/architecture.md: 0.025 deg)
    assert abs(red.alpha - jsb.alpha) < np.radians(0.05)
    assert 0.0 < red.throttle < 1.0


def test_completion_of_a_folder(tmp_path):
    assert mfv_jsb.completion(tmp_path) is None


def test_readme_snippet_runs(tmp_path):
    text = (ROOT / "README.md").read_text()
    section = text.split("## Python API", 1)[1].split("\n## ", 1)[0]
    snippet = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    assert "mfv_jsb.fly(" in snippet and "mfv_jsb.load_study(" in snippet and "trim(" in snippet
    (tmp_path / "scenarios").symlink_to(ROOT / "scenarios")
    proc = subprocess.run([sys.executable, "-c", snippet], capture_output=True, text=True,
                          cwd=tmp_path, timeout=600)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0] == "ok flew 140 s" and lines[-1] == "None"
