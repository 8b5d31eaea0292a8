"""Controllers named by a file: imported from that file under a name unique to its path, with
provenance; every way a plugin can be broken is one line naming it (validate, exit 2), and a
fault in flight is the controller's (status controller_error, exit 1, the folder complete)."""

from __future__ import annotations

import json
import math
import pickle
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import yaml

import mfv_jsb.campaign.runner  # noqa: F401 - imported outside capsys (their progress bars bind sys.stderr)
import mfv_jsb.studies.study  # noqa: F401
from mfv_jsb.cli import main
from mfv_jsb.control.registry import resolve, source
from mfv_jsb.results.outdir import COMPLETE

ROOT = Path(__file__).resolve().parent.parent
PID_FILE = ROOT / "docs" / "examples" / "pitch_speed_pid.py"
PID_ARGS = "dt, e1, e1_dot, theta_d_ddot, e2, V_d_dot, f1, g1, f2, g2"
DISPERSIONS = {"uncertainty.CL": {"uniform": {"low": 0.95, "high": 1.05}}}


def _study(folder: Path, controller: str, plant: str = "reduced", duration: float = 2.0,
           name: str = "s", runs: int = 1) -> Path:
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump({
        "study": {"name": name},
        "defaults": {"plant": plant, "envelope": "paper-scenario2", "time": {"duration_s": duration}},
        "runs": [{"name": f"r{i}", "controller": controller} for i in range(runs)]}))
    return path


def _pid(folder: Path, body: str = "", name: str = "ctl.py", **replace_) -> Path:
    """A copy of docs/examples' PID in ``folder`` with ``body`` appended (and text replaced)."""
    text = PID_FILE.read_text()
    for old, new in replace_.items():
        text = text.replace(old, new)
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text + textwrap.dedent(body))
    return path


def _cli(capsys, *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


# --------------------------------------------------------------------------- loaded by path

def test_two_files_with_one_stem_fly_their_own_code(tmp_path, capsys):
    """tecs.py and v2/tecs.py (one class name, one declared name, other gains) are two modules:
    each run flies its own file's preset, and each run's files record its own file and hash."""
    _pid(tmp_path, name="tecs.py")
    _pid(tmp_path, name="v2/tecs.py", **{"kp2=0.5": "kp2=2.0"})
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump({
        "study": {"name": "s"},
        "defaults": {"plant": "reduced", "envelope": "paper-scenario2", "time": {"duration_s": 5.0}},
        "runs": [{"name": "v1", "controller": "tecs.py:PitchSpeedPID"},
                 {"name": "v2", "controller": "v2/tecs.py:PitchSpeedPID"}]}))
    one, two = (resolve(c, (str(tmp_path),)) for c in ("tecs.py:PitchSpeedPID", "v2/tecs.py:PitchSpeedPID"))
    assert one is not two and one.__module__ != two.__module__
    assert (one.presets["default"].kp2, two.presets["default"].kp2) == (0.5, 2.0)
    code, _, err = _cli(capsys, "run", str(path), "--out", str(tmp_path / "out"), "--no-figures", "--workers", "1")
    assert code == 0, err
    d = tmp_path / "out" / "s"
    m = {r: json.loads((d / r / "metrics.json").read_text()) for r in ("v1", "v2")}
    assert m["v1"]["max_abs_e2"] != m["v2"]["max_abs_e2"]
    for run, file in (("v1", tmp_path / "tecs.py"), ("v2", tmp_path / "v2" / "tecs.py")):
        resolved = yaml.safe_load((d / run / "scenario.resolved.yaml").read_text())
        assert resolved["run"]["gains"]["kp2"] == {"v1": 0.5, "v2": 2.0}[run]
        for record in (resolved["controller_source"], m[run]["controller_source"]):
            assert record["kind"] == "file" and Path(record["path"]) == file.resolve()
            assert record["sha256"] == __import__("hashlib").sha256(file.read_bytes()).hexdigest()
    assert m["v1"]["controller_source"]["sha256"] != m["v2"]["controller_source"]["sha256"]
    summary = json.loads((d / "summary.json").read_text())
    assert {summary["runs"][r]["controller"] for r in ("v1", "v2")} == \
        {f"{tmp_path / 'tecs.py'}:PitchSpeedPID", f"{tmp_path / 'v2' / 'tecs.py'}:PitchSpeedPID"}


def test_a_file_never_stands_for_an_installed_module_nor_shadows_one(tmp_path):
    """ctl/json.py:X is that file, not the standard library's json; importing it changes
    neither sys.path nor what `json` is."""
    import json as stdlib_json
    _pid(tmp_path, name="ctl/json.py")
    path_before = list(sys.path)
    cls = resolve("ctl/json.py:PitchSpeedPID", (str(tmp_path),))
    assert Path(sys.modules[cls.__module__].__file__) == (tmp_path / "ctl" / "json.py").resolve()
    assert sys.modules["json"] is stdlib_json and sys.path == path_before
    assert source("ctl/json.py:PitchSpeedPID", (str(tmp_path),))["kind"] == "file"
    assert source("smc_ppc")["kind"] == "package"


def test_a_plugin_imports_its_siblings_relatively(tmp_path):
    """`from . import helpers` works (a package per folder); an absolute `import helpers` does
    not (nothing is put on sys.path) and says how to import it."""
    (tmp_path / "gains.py").write_text("KP2 = 1.5\n")
    _pid(tmp_path, "from .gains import KP2\nPitchSpeedPID.presets = {'default': "
                   "PitchSpeedPID.presets['default'].__class__(**{**PitchSpeedPID.presets['default'].__dict__, "
                   "'kp2': KP2})}\n")
    assert resolve("ctl.py:PitchSpeedPID", (str(tmp_path),)).presets["default"].kp2 == 1.5
    _pid(tmp_path, "import gains\n", name="absolute.py")
    with pytest.raises(KeyError, match=r"absolute.py line \d+: import failed: ModuleNotFoundError.*"
                                       r"from \. import gains"):
        resolve("absolute.py:PitchSpeedPID", (str(tmp_path),))


def test_a_plugin_s_parameters_unpickle_in_a_fresh_process(tmp_path):
    """The module name is derived from the path: a spawned or Dask worker unpickles a run's
    parameters (a dataclass of the plugin's module) without having resolved the controller."""
    cls = resolve("ctl.py:PitchSpeedPID", (str(_pid(tmp_path).parent),))
    blob = tmp_path / "params.pkl"
    blob.write_bytes(pickle.dumps(cls.presets["default"]))
    proc = subprocess.run([sys.executable, "-c", f"import pickle; print(pickle.loads(open({str(blob)!r}, 'rb')"
                                                 ".read()).kp1)"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and proc.stdout.strip() == "9.0", proc.stderr


# --------------------------------------------------------------------------- campaigns, rerun, tune

def test_rerun_of_the_shipped_own_controller_campaign(tmp_path, capsys):
    """campaign-own-controller.yaml names ../docs/examples/pitch_speed_pid.py: rerun resolves
    it from the original base scenario's folder (the manifest's base_folder), not from the
    campaign folder's copy."""
    out = tmp_path / "out"
    # [choice] --no-figures: where the plugin is found is what is tested, not the figures
    code, _, err = _cli(capsys, "campaign", "campaign-own-controller.yaml", "--out", str(out),
                        "--max-samples", "1", "--workers", "1", "--no-figures")
    assert code == 0, err
    d = out / "campaign-own-controller"
    manifest = json.loads((d / "manifest.json").read_text())
    assert Path(manifest["base_folder"]) == ROOT / "scenarios"
    assert Path(manifest["controllers"]["pid"]["path"]) == PID_FILE
    code, text, err = _cli(capsys, "rerun", str(d), "0", "--workers", "1", "--no-figures")
    assert code == 0 and "matches" in text, text + err


def test_resume_refuses_a_plugin_whose_code_changed(tmp_path, capsys):
    """The manifest keeps the plugin's sha256: --resume refuses changed code, rerun says so."""
    ctl = _pid(tmp_path)
    base = _study(tmp_path, "ctl.py:PitchSpeedPID", duration=1.0)
    camp = tmp_path / "c.yaml"
    camp.write_text(yaml.safe_dump({"campaign": {"name": "c"}, "base": base.name, "samples": 2,
                                    "dispersions": DISPERSIONS}))
    out = str(tmp_path / "out")
    assert _cli(capsys, "campaign", str(camp), "--out", out, "--max-samples", "1", "--workers", "1",
                "--no-figures")[0] == 0
    ctl.write_text(ctl.read_text() + "\n# changed\n")
    code, _, err = _cli(capsys, "campaign", str(camp), "--out", out, "--resume", "--workers", "1",
                        "--no-figures")
    assert code == 2 and "controller code" in err and len(err.strip().splitlines()) == 1, err
    code, text, _ = _cli(capsys, "rerun", str(tmp_path / "out" / "c"), "0", "--workers", "1",
                         "--no-figures")
    assert code == 1 and "r0.controller: its code changed since the campaign flew" in text, text


def test_tune_takes_a_controller_named_by_file(tmp_path):
    """A tuning file may name a controller file (relative to the tuning file), as a scenario does."""
    from mfv_jsb.studies.tune_spec import load_tuning
    _pid(tmp_path)
    (tmp_path / "cases.yaml").write_text(yaml.safe_dump({
        "study": {"name": "cases"},
        "defaults": {"plant": "reduced", "envelope": "paper-scenario2", "time": {"duration_s": 2.0},
                     "controller": "ctl.py:PitchSpeedPID", "preset": "default"},
        "runs": [{"name": "case2", "faults": {"case": 2}}]}))
    (tmp_path / "t.yaml").write_text(yaml.safe_dump({
        "tune": {"name": "t"}, "controller": "ctl.py:PitchSpeedPID", "preset": "default",
        "scenario": "cases.yaml", "gains": {"kp2": {"low": 0.1, "high": 2.0}},
        "objective": {"rms_e2": 1.0},
        "training": {"samples": 2, "seed": 1, "dispersions": DISPERSIONS},
        "validation": {"samples": 2, "seed": 2}}))
    tuning = load_tuning(tmp_path / "t.yaml")
    assert tuning.controller == f"{(tmp_path / 'ctl.py').resolve()}:PitchSpeedPID"


# --------------------------------------------------------------------------- broken: validate, exit 2

PROBE = f"""
def bad_step(A, p, o, s, so, {PID_ARGS}):
    return {{out}}

class Bad(PitchSpeedPID):
    step = staticmethod(bad_step)
"""

BROKEN = {
    "syntax error": ("", {"class PitchSpeedPID(Controller):": "class PitchSpeedPID(Controller)"},
                     r"ctl\.py line \d+: import failed: SyntaxError"),
    "raises at import": ("raise RuntimeError('no licence')\n", {}, r"ctl\.py line \d+: import failed: RuntimeError: no licence"),
    "SystemExit at import": ("import sys\nsys.exit(0)\n", {}, r"ctl\.py line \d+: exited at import: SystemExit"),
    "not a Controller": ("class Bad:\n    pass\n", {}, "is not a mfv_jsb.control.interface.Controller subclass"),
    "inputs and step disagree": ("class Bad(PitchSpeedPID):\n    inputs = PitchSpeedPID.inputs[:-1]\n", {},
                                 "its step takes 15 arguments, but .* 9 inputs are 14"),
    "unknown signal": ("class Bad(PitchSpeedPID):\n    inputs = PitchSpeedPID.inputs[:-1] + ('g3',)\n", {},
                       r"unknown input signal\(s\) \['g3'\]"),
    "no guidance": ("from dataclasses import dataclass\n@dataclass(frozen=True)\nclass P:\n    kp1: float = 1.0\n"
                    "class Bad(PitchSpeedPID):\n    Params = P\n    presets = {'default': P()}\n"
                    "    fields = ('kp1',)\n", {}, "preset 'default' has no .guidance"),
    "preset does not build": ("class Bad(PitchSpeedPID):\n    fields = PitchSpeedPID.fields + ('nope',)\n", {},
                              "preset 'default' does not pack into its fields"),
    "too few outputs": (PROBE.format(out="0.0, 0.5, 0.0"), {}, "probe step at the trim point: .*returned 3 values for its 4"),
    "not a number": (PROBE.format(out="0.0, 'full', 0.0, 0.0"), {}, "output throttle_cmd is a str, not a number"),
    "infinite command": (PROBE.format(out="0.0, float('inf'), 0.0, 0.0"), {}, "command throttle_cmd = inf"),
    "raises in its step": (PROBE.format(out="1 / 0"), {}, r"its step raised ZeroDivisionError.*ctl\.py line \d+"),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_a_broken_controller_is_one_line_naming_it(tmp_path, capsys, case):
    body, replace_, message = BROKEN[case]
    _pid(tmp_path, body, **replace_)
    cls = "PitchSpeedPID" if case in ("syntax error", "raises at import", "SystemExit at import") else "Bad"
    path = _study(tmp_path, f"ctl.py:{cls}")
    code, _, err = _cli(capsys, "validate", str(path))
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert "runs[0].controller" in err and f"ctl.py:{cls}" in err, err
    assert __import__("re").search(message, err), err


@pytest.mark.parametrize("name, message", [
    ("../../etc/passwd:X", "is not a Python file"),
    ("missing.py:X", "no such file"),
    ("ctl.py:Nope", "has no 'Nope'"),
    ("no_such_module_anywhere:X", "cannot import it"),
    ("a\x00b.py:X", "is not a usable path (embedded null byte)"),
    ("my-ctl.py:X", "is not a Python module name"),
])
def test_a_controller_that_does_not_resolve_is_one_line(tmp_path, capsys, name, message):
    _pid(tmp_path)
    code, _, err = _cli(capsys, "validate", str(_study(tmp_path, name)))
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1, err


# --------------------------------------------------------------------------- in flight: controller_error

FLIGHT = f"""
import math

def late_step(A, p, o, s, so, {PID_ARGS}):
    out = PitchSpeedPID.step(A, p, o, s, so, {PID_ARGS})   # the packed form of the example's named step
    s[so + 2] += 1.0                            # a step counter: the fault at the 51st step (0.5 s)
    if s[so + 2] > 50.0:
        {{action}}
    return out

class Late(PitchSpeedPID):
    state = PitchSpeedPID.state + ("n",)
    step = staticmethod(late_step)
"""


@pytest.mark.parametrize("plant", ["reduced", "jsbsim"])
@pytest.mark.parametrize("action, said", [
    ("raise ValueError('lost it')", r"its step raised ValueError: lost it \(ctl\.py line \d+\)"),
    ("return math.nan, out[1], out[2], out[3]", "command de_cmd = nan"),
    ("return out[0], -math.inf, out[2], out[3]", "command throttle_cmd = -inf"),
])
def test_a_fault_in_flight_ends_the_run_as_the_controller_s(tmp_path, capsys, plant, action, said):
    """Past the probe step the controller raises or commands NaN / -inf: the run ends
    controller_error at that time (never `diverged`, never clipped), exit 1, its files and
    complete.json written, the folder free for the next run."""
    _pid(tmp_path, FLIGHT.format(action=action))
    path = _study(tmp_path, "ctl.py:Late", plant=plant, duration=5.0)
    out = str(tmp_path / "out")
    assert _cli(capsys, "validate", str(path))[0] == 0
    code, text, err = _cli(capsys, "run", str(path), "--out", out, "--no-figures", "--workers", "1")
    assert code == 1 and "controller_error" in text, text + err
    d = tmp_path / "out" / "s"
    assert (d / COMPLETE).is_file()
    assert json.loads((d / "r0" / "metrics.json").read_text())["status"] == "controller_error"
    stop = [e for e in json.loads((d / "r0" / "events.json").read_text()) if e["kind"] == "stop"]
    assert len(stop) == 1 and f"controller {tmp_path / 'ctl.py'}:Late" in stop[0]["detail"]
    assert __import__("re").search(said, stop[0]["detail"]) and stop[0]["t"] == pytest.approx(0.5), stop
    assert len((d / "r0" / "timeseries.csv").read_text().splitlines()) == 1 + 50   # the steps before it
    assert _cli(capsys, "run", str(path), "--out", out, "--no-figures", "--workers", "1")[0] == 1   # lock released


def test_a_fault_in_flight_is_a_campaign_row_of_its_own(tmp_path, capsys):
    """Batched reduced arms: the faulty arm's rows are controller_error with the fault named,
    the other arm's rows fly on."""
    from mfv_jsb.campaign.runner import Task, fly_task
    from mfv_jsb.campaign.spec import load_campaign
    _pid(tmp_path, FLIGHT.format(action="raise ValueError('lost it')"))
    base = tmp_path / "base.yaml"
    base.write_text(yaml.safe_dump({
        "study": {"name": "b"}, "defaults": {"plant": "reduced", "envelope": "paper-scenario2",
                                             "time": {"duration_s": 3.0}},
        "runs": [{"name": "late", "controller": "ctl.py:Late"}, {"name": "pid", "controller": "ctl.py:PitchSpeedPID"}]}))
    (tmp_path / "c.yaml").write_text(yaml.safe_dump({
        "campaign": {"name": "c"}, "base": "base.yaml", "samples": 2,
        "dispersions": DISPERSIONS}))
    rows = fly_task(Task(load_campaign(tmp_path / "c.yaml"), (0, 1), 0))
    late = [r for r in rows if r["arm"] == "late"]
    assert len(late) == 2 and all(r["status"] == "controller_error" for r in late), rows
    assert all("its step raised ValueError: lost it" in r["message"] and "at t = " in r["message"] for r in late)
    assert all(r["status"] == "ok" for r in rows if r["arm"] == "pid")


def test_the_compiled_loop_ends_a_non_finite_command_as_the_controller_s(tmp_path):
    """A compiled plugin kernel commanding +inf throttle: the compiled loop's one finite test
    per command ends the run controller_error at that step (before, it was clipped: status ok)."""
    from dataclasses import replace

    from mfv_jsb.loop.simulate import run
    from mfv_jsb.studies.scenario import load_study
    _pid(tmp_path, f"""
        import math
        from mfv_jsb.jit import kernel

        def packed_pid(A, p, o, s, so, {PID_ARGS}):     # the example's law in the packed form
            i1, i2 = s[so], s[so + 1]
            de = (theta_d_ddot - p[o] * e1 - p[o + 1] * e1_dot - p[o + 2] * i1 - f1) / g1
            throttle = (V_d_dot - p[o + 3] * e2 - p[o + 4] * i2 - f2) / g2
            s[so] = i1 + e1 * dt
            s[so + 1] = i2 + e2 * dt
            return de, throttle, i1, i2

        pid_kernel = kernel(packed_pid)

        @kernel
        def inf_kernel(A, p, o, s, so, {PID_ARGS}):
            de, thr, i1, i2 = pid_kernel(A, p, o, s, so, {PID_ARGS})
            s[so + 2] += 1.0
            return de, (thr if s[so + 2] <= 50.0 else math.inf), i1, i2

        class Inf(PitchSpeedPID):
            state = PitchSpeedPID.state + ("n",)
            kernel = inf_kernel
            step = None                    # no plain-Python step, though the parent has a named one:
                                           # the Python path calls the kernel
        """)
    spec = load_study(_study(tmp_path, "ctl.py:Inf", duration=2.0)).runs[0]
    result = run(spec)
    assert result.status == "controller_error" and "throttle_cmd = inf" in result.message, result.message
    assert result.steps == 50 and math.isclose(result.series["t"][-1], 0.49)
    assert result.status == run(replace(spec), python=True).status


def test_a_compiled_plugin_kernel_that_raises_ends_its_run_not_the_process(tmp_path):
    """A numba kernel raising inside the compiled loop (reduced run, JSBSim run, a batch's prange)
    ends that run controller_error, named with the kernel's file and line, and keeps what it
    logged; a batch's other rows fly on, bitwise as alone (before: a traceback, nothing kept)."""
    from dataclasses import replace

    import numpy as np

    from mfv_jsb.loop.batch import run_batch
    from mfv_jsb.loop.simulate import run
    from mfv_jsb.studies.scenario import load_study
    _pid(tmp_path, f"""
        from mfv_jsb.jit import kernel

        @kernel
        def raising_kernel(A, p, o, s, so, {PID_ARGS}):
            s[so + 2] += 1.0
            if s[so + 2] > 50.0:
                raise ValueError("lost it")
            return (theta_d_ddot - p[o] * e1 - p[o + 1] * e1_dot - f1) / g1, (V_d_dot - p[o + 3] * e2 - f2) / g2, 0.0, 0.0

        class Raising(PitchSpeedPID):
            state = PitchSpeedPID.state + ("n",)
            kernel = raising_kernel
            step = None
        """)
    for plant in ("jsbsim", "reduced"):            # the reduced spec is the batch's below
        spec = load_study(_study(tmp_path, "ctl.py:Raising", plant=plant, name=plant)).runs[0]
        result = run(spec)
        assert result.status == "controller_error", (plant, result.message)
        assert "its step raised ValueError: lost it (ctl.py line" in result.message and "t = 0.500 s" in result.message
        assert result.steps == 50 and len(result.series["t"]) == 50      # the faulting step logs no row
        python = run(spec, python=True)
        assert (python.status, python.message) == (result.status, result.message)
    specs = [replace(spec, duration_s=0.3), spec, replace(spec, duration_s=0.4)]
    batch = run_batch(specs, log_every=1, parallel=True)        # the prange loop raises
    assert list(batch.status) == ["ok", "controller_error", "ok"] and list(batch.faults) == [1]
    for i in (0, 2):
        alone = run(specs[i])
        assert np.array_equal(batch.logs["e1_deg"][i][:len(alone.series["t"])], alone.series["e1_deg"])
    rows = run_batch(specs, log_every=1, parallel=False)         # the rows one after another
    assert list(rows.status) == list(batch.status) and rows.faults == batch.faults
    assert np.array_equal(rows.logs["e1_deg"], batch.logs["e1_deg"], equal_nan=True)


def test_an_exception_outside_the_controller_s_file_is_not_blamed_on_it(tmp_path):
    """controller_fault names only what the controller's own file raised last; anything else is
    None (raised as it is); a ControllerFault is passed through."""
    import importlib.util
    import json

    from mfv_jsb.loop.controller_guard import ControllerFault, controller_fault
    path = tmp_path / "k.py"
    path.write_text("import json\n\ndef kernel(bad):\n    if bad:\n        return json.loads('x')\n"
                    "    raise ValueError('mine')\n")
    spec = importlib.util.spec_from_file_location("k_module", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    with pytest.raises(ValueError) as mine:
        module.kernel(False)
    assert str(controller_fault(mine.value, module.kernel)) == "its step raised ValueError: mine (k.py line 6)"
    assert controller_fault(mine.value, None) is None
    with pytest.raises(json.JSONDecodeError) as other:      # raised in json, called from k.py
        module.kernel(True)
    assert controller_fault(other.value, module.kernel) is None
    fault = ControllerFault("x")
    assert controller_fault(fault, None) is fault
