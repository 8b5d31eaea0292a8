"""Result files and figures (mfv_jsb.results.report, mfv_jsb.results.plots) from short real closed-loop runs."""

import csv
import json
import os
from pathlib import Path

import numpy as np
import pytest
import yaml
from matplotlib.image import imread

import mfv_jsb
from mfv_jsb import control
from mfv_jsb.results import plots
from mfv_jsb.results import report
from mfv_jsb.mission.faults import fault_events, paper_case
from mfv_jsb.results.metrics import compute_metrics, paper_comparison
from mfv_jsb.loop.simulate import COLUMNS, RunSpec, run

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
DURATION_S = 3.0


def _spec(name, controller, case, preset="paper-scenario2"):
    envelopes = control.preset("smc_ppc", preset)
    return RunSpec(name, "reduced", controller, control.preset(controller, preset),
                   (envelopes.attitude, envelopes.velocity),
                   faults=paper_case(case, t_loe=1.0, t_bias=2.0), duration_s=DURATION_S)


def _metrics(result):
    att, vel = result.spec.envelopes
    return compute_metrics(result.series, status=result.status,
                           bands={"e1": (att.delta_lo, att.delta_hi), "e2": (vel.delta_lo, vel.delta_hi)},
                           events=fault_events(result.spec.faults), steps=result.steps,
                           wall_s=result.wall_s)


@pytest.fixture(scope="module")
def scenario2(aero_data):
    results = [run(_spec(c, c, 2), aero_data) for c in ("smc_ppc", "smc", "smc_rl")]
    return results, {r.spec.name: _metrics(r) for r in results}


@pytest.fixture(scope="module")
def scenario1(aero_data):
    results = [run(_spec(f"case{n}", "smc_ppc", n, "paper-scenario1"), aero_data) for n in (1, 3)]
    return results, {r.spec.name: _metrics(r) for r in results}


def _no_temp_files(folder: Path) -> bool:
    return not [p for p in folder.rglob("*") if p.name.endswith(".tmp")]


# ---------------------------------------------------------------------------
# study kind

def test_study_kind(scenario1, scenario2):
    assert report.study_kind(scenario1[0]) == "scenario1"
    assert report.study_kind(scenario2[0]) == "scenario2"
    assert report.study_kind(scenario2[0][:2]) is None        # two controllers: no paper comparison
    assert report.study_kind(scenario1[0][:1]) is None        # one case alone
    assert report.study_kind([]) is None


# ---------------------------------------------------------------------------
# figures

def _assert_real_png(path: Path) -> None:
    assert path.read_bytes()[:8] == PNG_MAGIC
    img = imread(path)
    assert img.ndim == 3 and img.shape[0] > 400 and img.shape[1] > 600
    rgb = img[..., :3]
    assert float(rgb.std()) > 0.02, f"{path.name} looks blank"
    rgb8 = (rgb.reshape(-1, 3) * 255).round().astype(np.uint32)
    colours = np.unique((rgb8[:, 0] << 16) | (rgb8[:, 1] << 8) | rgb8[:, 2])
    assert len(colours) > 20, f"{path.name} has only {len(colours)} colours"


@pytest.mark.parametrize("numbering, expected", [
    ("scenario1", ["fig03_xi", "fig04_errors", "fig05_V_h", "fig06_theta", "fig07_alpha_q",
                   "fig08_sliding", "fig09_inputs"]),
    ("scenario2", ["xi", "fig10_errors", "fig11_V_h", "fig12_theta", "fig13_alpha_q",
                   "fig14_sliding", "fig15_inputs"]),
    (None, ["xi", "errors", "V_h", "theta", "alpha_q", "sliding", "inputs"]),
])
def test_study_figures_are_real_pngs(tmp_path, scenario2, numbering, expected, request):
    results, _ = scenario2
    if numbering != "scenario1":
        # [choice] drawn for one numbering (scenario1's): the others differ only in the names,
        # checked here, and the titles (tests/test_plots_publication.py)
        request.getfixturevalue("figures_not_drawn")
        paths = plots.study_figures(results, tmp_path / "figures", numbering, study_name="test", workers=1)
        assert [p.name for p in paths] == [f"{name}.png" for name in expected]
        return
    paths = plots.study_figures(results, tmp_path / "figures", numbering, study_name="test")
    assert [p.name for p in paths] == [f"{name}.png" for name in expected]
    for p in paths:
        assert p.is_file()
        _assert_real_png(p)
        assert p.with_suffix(".pdf").read_bytes()[:5] == b"%PDF-"      # the vector copy beside it
    assert sorted(os.listdir(tmp_path / "figures")) == sorted(
        f"{p.stem}{ext}" for p in paths for ext in (".png", ".pdf"))


def test_runs_have_their_own_colours(scenario2):
    results, _ = scenario2
    fig = plots.figure("errors", results, number=10)
    ax = fig.axes[0]
    run_colours = {tuple(line.get_color()) for line in ax.get_lines()
                   if line.get_linestyle() == "-" and len(line.get_xdata()) == len(results[0].series["t"])}
    assert len(run_colours) >= len(results)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    # display names, not the code names the runs are called by
    assert labels[:len(results)] == ["SMC+PPC", "SMC", "SMC-RL"]
    assert any("guaranteed band" in s for s in labels) and any("mu" in s for s in labels)
    assert "Fig. 10" in fig.get_suptitle()


def test_error_axis_keeps_the_plotted_band_readable(scenario1):
    # paper-scenario1 has delta ~ 100: the guaranteed band is far wider than +-mu
    results, _ = scenario1
    fig = plots.figure("errors", results)
    full = [ax for ax in fig.axes if ax.get_label().endswith(":full")]     # left: full range
    assert len(full) == 2
    for ax, env in zip(full, results[0].spec.envelopes):
        lo, hi = ax.get_ylim()
        assert hi >= env.mu0 and hi < 2.0 * env.mu0
        assert "beyond the axis" in ax.get_title(loc="left")


def test_fault_onsets_are_marked(scenario2):
    results, _ = scenario2
    fig = plots.figure("theta", results)
    vertical = {line.get_xdata()[0] for line in fig.axes[0].get_lines()
                if len(line.get_xdata()) == 2 and line.get_xdata()[0] == line.get_xdata()[1]}
    assert vertical == {1.0, 2.0}


# ---------------------------------------------------------------------------
# one run's files

def test_write_run(tmp_path, scenario2):
    results, metrics = scenario2
    result = results[0]
    run_dir = tmp_path / "study" / result.spec.name
    written = report.write_run(run_dir, result, metrics[result.spec.name],
                               {"name": result.spec.name, "faults": result.spec.faults,
                                "duration_s": DURATION_S}, seed=7)
    assert sorted(p.name for p in written) == sorted(
        ["timeseries.csv", "metrics.json", "scenario.resolved.yaml", "events.json"])

    with open(run_dir / "timeseries.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0][:len(COLUMNS)]) == COLUMNS     # the contract columns first
    assert tuple(rows[0]) == tuple(result.series)
    assert len(rows) - 1 == len(result.series["t"]) == round(DURATION_S / result.spec.dt_control_s) + 1
    table = np.loadtxt(run_dir / "timeseries.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(table[:, COLUMNS.index("e1_deg")], result.series["e1_deg"], rtol=1e-8)

    m = json.loads((run_dir / "metrics.json").read_text())
    for key in ("status", "max_abs_e1_deg", "max_abs_e2", "rms_e1_deg", "rms_e2", "envelope",
                "de_min_deg", "de_max_deg", "throttle_min", "throttle_max", "max_abs_h_err",
                "recovery", "steps", "wall_s"):
        assert key in m
    assert m["status"] == result.status

    resolved = yaml.safe_load((run_dir / "scenario.resolved.yaml").read_text())
    assert resolved["package_version"] == mfv_jsb.__version__
    assert resolved["seed"] == 7 and resolved["duration_s"] == DURATION_S
    assert resolved["faults"]["elevator"]["lambda_"] == 0.8
    assert "jsbsim_version" in resolved

    events = json.loads((run_dir / "events.json").read_text())
    assert [e["t"] for e in events] == [e.t for e in result.events]
    assert {"t", "kind", "detail"} == set(events[0])
    assert _no_temp_files(tmp_path)


def test_write_run_keeps_a_given_seed_and_inf_onsets(tmp_path, scenario2):
    results, metrics = scenario2
    r = results[1]
    report.write_run(tmp_path, r, metrics[r.spec.name],
                     {"seed": 3, "t_never": float("inf"), "pair": (1, 2)}, seed=99)
    resolved = yaml.safe_load((tmp_path / "scenario.resolved.yaml").read_text())
    assert resolved["seed"] == 3 and resolved["t_never"] == float("inf") and resolved["pair"] == [1, 2]


def test_metrics_json_has_no_nan(tmp_path, scenario2):
    results, metrics = scenario2
    r = results[0]
    bad = dict(metrics[r.spec.name], max_abs_e1_deg=float("nan"))
    report.write_run(tmp_path, r, bad, {})
    assert json.loads((tmp_path / "metrics.json").read_text())["max_abs_e1_deg"] is None


# ---------------------------------------------------------------------------
# the summary

def test_summary_tables(scenario2):
    results, metrics = scenario2
    md, data = report.summary("s2", results, metrics, None, ["the ordering here contradicts the paper"],
                              figures=["figures/fig10_errors.png"])
    assert "## Tracking and envelopes" in md and "## Paper reports / this study" in md
    assert "| run | status | max \\|e1\\| [deg]" in md
    for r in results:
        assert f"| {r.spec.name} | {r.status} |" in md
    assert "SMC+PPC max \\|e1\\| [deg]" in md and "< 0.354" in md
    assert "the ordering here contradicts the paper" in md
    assert "figures/fig10_errors.png" in md
    assert data["kind"] == "scenario2"
    rows = paper_comparison("scenario2", metrics)
    assert data["paper_comparison"] == json.loads(json.dumps(rows))
    assert set(data["runs"]) == {r.spec.name for r in results}
    # 3 significant digits in the tables
    value = metrics["smc_ppc"]["max_abs_e1_deg"]
    assert f"| smc_ppc | {results[0].status} | {value:.3g} |" in md


def test_summary_formats_missing_values_as_dash(scenario1):
    results, metrics = scenario1
    md, data = report.summary("s1", results, metrics, None, [])
    assert data["kind"] == "scenario1"
    late = [line for line in md.splitlines() if line.startswith("| case1 |")][-1]
    assert "| — |" in late                          # max |h - h_d| after 70 s: no sample in 3 s
    assert "None" not in md and "nan" not in md


def test_summary_without_paper_comparison(scenario2):
    results, metrics = scenario2
    md, data = report.summary("two", results[:2], metrics, None, [])
    assert "Paper reports" not in md and data["paper_comparison"] == []
    with pytest.raises(ValueError, match="no metrics"):
        report.summary("x", results, {}, None, [])


def test_write_study(tmp_path, scenario2):
    results, metrics = scenario2
    md_path, json_path = report.write_study(tmp_path / "s2", "s2", results, metrics, notes=["n"])
    figures = sorted((tmp_path / "s2" / "figures").glob("*.png"))
    assert len(figures) == len(plots.FIGURES)
    data = json.loads(json_path.read_text())
    assert sorted(data["figures"]) == sorted(f"figures/{p.name}" for p in figures)
    for f in data["figures"]:
        assert f"]({f})" in md_path.read_text()
    assert _no_temp_files(tmp_path)


# ---------------------------------------------------------------------------
# atomic writes

def test_atomic_write_replaces_and_leaves_no_temp(tmp_path):
    target = tmp_path / "sub" / "a.txt"
    report.atomic_write_text(target, "one")
    report.atomic_write_text(target, "two")
    report.atomic_write_bytes(tmp_path / "b.bin", b"\x00\x01")
    assert target.read_text() == "two" and (tmp_path / "b.bin").read_bytes() == b"\x00\x01"
    assert _no_temp_files(tmp_path)
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["a.txt", "b.bin", "sub"]


def test_interrupted_write_leaves_no_target(tmp_path, monkeypatch, scenario2):
    results, metrics = scenario2

    def fail(src, dst):
        raise KeyboardInterrupt("interrupted")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(KeyboardInterrupt):
        report.atomic_write_text(tmp_path / "x.txt", "text")
    with pytest.raises(KeyboardInterrupt):
        report.write_run(tmp_path / "run", results[0], metrics[results[0].spec.name], {})
    with pytest.raises(KeyboardInterrupt):
        plots.study_figures(results, tmp_path / "figures", "scenario2")
    assert [p for p in tmp_path.rglob("*") if p.is_file()] == []


def test_interrupted_overwrite_keeps_the_previous_file(tmp_path, monkeypatch):
    target = tmp_path / "summary.md"
    report.atomic_write_text(target, "complete")

    class Boom(Exception):
        pass

    real_fdopen = os.fdopen

    class HalfWriter:
        """Writes half of what it is given, then fails (a crash mid-write)."""

        def __init__(self, fh):
            self.fh = fh

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.fh.close()

        def write(self, data):
            self.fh.write(data[: len(data) // 2])
            raise Boom

    def fdopen(*args, **kwargs):
        return HalfWriter(real_fdopen(*args, **kwargs))

    monkeypatch.setattr(os, "fdopen", fdopen)
    with pytest.raises(Boom):
        report.atomic_write_text(target, "new content that never lands")
    assert target.read_text() == "complete"
    assert _no_temp_files(tmp_path)


def test_plots_use_no_pyplot_state(scenario2):
    import sys
    plots.figure("xi", scenario2[0])
    if "matplotlib.pyplot" in sys.modules:
        import matplotlib.pyplot as plt
        assert plt.get_fignums() == []


def test_blank_image_check_can_fail(tmp_path):
    from matplotlib.figure import Figure
    blank = tmp_path / "blank.png"
    Figure(figsize=(8, 5)).savefig(blank, dpi=100)
    with pytest.raises(AssertionError):
        _assert_real_png(blank)


@pytest.mark.parametrize("rows", [0, 1, 257])
def test_timeseries_csv_writes_the_bytes_of_savetxt(rows):
    # The CSV is formatted in one %-format over the table (report._timeseries_csv); it must be
    # byte for byte what np.savetxt(fmt="%.9g") wrote before, extremes and non-finite values too.
    import io

    from mfv_jsb.results.report import COLUMNS, _timeseries_csv

    rng = np.random.default_rng(rows)
    extra = ("obs_q",)
    table = rng.normal(scale=1e3, size=(rows, len(COLUMNS) + 1)) * 10.0 ** rng.integers(-12, 12, (rows, 1))
    if rows:
        table[0, :4] = [np.nan, np.inf, -np.inf, -0.0]
    series = {c: table[:, i] for i, c in enumerate(COLUMNS + extra)}
    buf = io.StringIO()
    np.savetxt(buf, table, fmt="%.9g", delimiter=",", header=",".join(COLUMNS + extra), comments="")
    assert _timeseries_csv(series) == buf.getvalue()
