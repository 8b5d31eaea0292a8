"""Figures a reader can read (mfv_jsb.results.plots, mfv_jsb.results.labels): properties of the
drawn axes, not pixels, from short real closed-loop runs on the reduced plant."""

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from matplotlib.text import Text

from mfv_jsb import control
from mfv_jsb.loop.simulate import RunSpec, run
from mfv_jsb.mission.faults import paper_case
from mfv_jsb.results import labels, plots, report
from mfv_jsb.results.metrics import compute_metrics

DURATION_S = 3.0
CODE_NAMES = ("smc_ppc", "smc_rl", "case1", "case3")


def _spec(name, controller, case, preset="paper-scenario2"):
    envelopes = control.preset("smc_ppc", preset)
    return RunSpec(name, "reduced", controller, control.preset(controller, preset),
                   (envelopes.attitude, envelopes.velocity),
                   faults=paper_case(case, t_loe=1.0, t_bias=2.0), duration_s=DURATION_S)


@pytest.fixture(scope="module")
def scenario2(aero_data):
    return [run(_spec(c, c, 2), aero_data) for c in ("smc_ppc", "smc", "smc_rl")]


@pytest.fixture(scope="module")
def scenario2_60s(aero_data):
    """Past the envelope's transient and both fault onsets (paper times: 30 s, 50 s)."""
    return [run(replace(_spec(c, c, 2), faults=paper_case(2), duration_s=60.0), aero_data)
            for c in ("smc_ppc", "smc", "smc_rl")]


@pytest.fixture(scope="module")
def scenario1(aero_data):
    return [run(_spec(f"case{n}", "smc_ppc", n, "paper-scenario1"), aero_data) for n in (1, 3)]


def _axes(fig, label):
    found = [ax for ax in fig.axes if ax.get_label() == label]
    assert len(found) == 1, [ax.get_label() for ax in fig.axes]
    return found[0]


def _texts(fig):
    return [t.get_text() for t in fig.findobj(Text) if t.get_text()]


def _scaled(result, column, factor):
    series = dict(result.series)
    series[column] = np.asarray(series[column], float) * factor
    return replace(result, series=series)


# ---------------------------------------------------------------------------
# names

def test_display_names_come_from_one_table():
    assert [labels.controller_name(c) for c in ("smc_ppc", "smc", "smc_rl")] == ["SMC+PPC", "SMC", "SMC-RL"]
    assert labels.run_name("smc_ppc", "smc_ppc") == "SMC+PPC"
    assert labels.run_name("smc_rl") == "SMC-RL"                       # a campaign arm, no controller
    assert labels.run_name("case2", "smc_ppc") == "Case 2"
    assert labels.run_name("gusty", "smc_ppc") == "gusty"              # a name of the user's own
    # a plugin controller falls back to its registered name, surfaces in controller units
    assert labels.controller_name("my_pid") == "my_pid" and labels.run_name("my_pid", "my_pid") == "my_pid"
    assert "controller units" in labels.controller_label("my_pid").s1


@pytest.mark.parametrize("key", [f.key for f in plots.FIGURES])
def test_no_code_names_in_any_figure(scenario2, scenario1, key):
    for results in (scenario2, scenario1):
        texts = _texts(plots.figure(key, results, study_name="study"))
        assert not [t for t in texts if any(re.search(rf"\b{c}\b", t) for c in CODE_NAMES)], texts
    legend = [t.get_text() for t in plots.figure(key, scenario1).axes[0].get_legend().get_texts()]
    assert legend[:2] == ["Case 1", "Case 3"]


# ---------------------------------------------------------------------------
# errors: full range and zoomed

def test_zoomed_error_axes_bracket_the_errors_and_the_envelope(scenario2_60s):
    results = scenario2_60s
    fig = plots.figure("errors", results)
    for channel, (column, name) in enumerate((("e1_deg", "e1"), ("e2", "e2"))):
        env = results[0].spec.envelopes[channel]
        full, zoom = (_axes(fig, f"{column}:{side}") for side in ("full", "zoom"))
        lo, hi = zoom.get_ylim()
        assert lo == -hi and full.get_ylim()[1] >= env.mu0
        # the settled envelope and the SMC+PPC error fill the zoom: it is not flattened by mu(0)
        ppc = np.asarray(results[0].series[column], float)
        assert hi >= env.mu(60.0) and lo <= ppc.min() and hi >= ppc.max()
        assert hi <= 1.15 * plots.ZOOM_CAP * env.mu_inf and hi < full.get_ylim()[1] / 3.0
        # every other run is either inside the zoom or named as off-scale, with its peak
        title = zoom.get_title(loc="left")
        for r in results[1:]:
            e = np.abs(np.asarray(r.series[column], float))
            assert e.max() <= hi or f"{plots.run_label(r)} {e.max():.3g}" in title, title
        # the plotted +-mu (dashed) ends at mu(t_end) on both axes
        for ax in (full, zoom):
            ends = [np.asarray(ln.get_ydata())[-1] for ln in ax.get_lines() if ln.get_linestyle() == "--"]
            assert np.isclose(max(ends), env.mu(60.0), rtol=1e-3)
        # the guaranteed band (100 mu here) cannot be on either axis: the legend says so
        legend = [t.get_text() for t in full.get_legend().get_texts()]
        assert any("guaranteed band" in t and "beyond the axis" in t for t in legend)
    # in Scenario 2 the SMC and SMC-RL pitch errors (2.2, 2.9 deg) are far outside the zoom
    assert "SMC 2.21" in _axes(fig, "e1_deg:zoom").get_title(loc="left")


def test_a_large_error_is_named_off_the_zoom_not_squashing_it(scenario2):
    big = _scaled(scenario2[1], "e1_deg", 1e3)           # the SMC run, errors made huge
    results = [scenario2[0], big, scenario2[2]]
    fig = plots.figure("errors", results)
    zoom = _axes(fig, "e1_deg:zoom")
    others = np.concatenate([np.abs(np.asarray(r.series["e1_deg"], float)) for r in (results[0], results[2])])
    assert zoom.get_ylim()[1] >= others.max()
    assert zoom.get_ylim()[1] < np.abs(big.series["e1_deg"]).max()
    assert "off-scale" in zoom.get_title(loc="left") and "SMC" in zoom.get_title(loc="left")
    limit, outside = plots.zoom_limit(results, 0)
    assert [i for i, _ in outside] == [1]


def test_guaranteed_band_is_drawn_on_the_axis_where_it_fits(scenario2):
    env = scenario2[0].spec.envelopes[0]
    tight = replace(env, delta_lo=1.0, delta_hi=1.0)    # band = +-mu: within every axis
    results = [replace(r, spec=replace(r.spec, envelopes=(tight, r.spec.envelopes[1]))) for r in scenario2]
    fig = plots.figure("errors", results)
    for side in ("full", "zoom"):
        ax = _axes(fig, f"e1_deg:{side}")
        dotted = [ln for ln in ax.get_lines() if ln.get_linestyle() == ":"]
        assert dotted and max(np.abs(ln.get_ydata()).min() for ln in dotted) < ax.get_ylim()[1]
    legend = [t.get_text() for t in _axes(fig, "e1_deg:full").get_legend().get_texts()]
    assert not any("beyond the axis" in t for t in legend)


# ---------------------------------------------------------------------------
# fault onsets

def test_fault_lines_carry_the_fault(scenario2):
    assert labels.fault_onsets(scenario2) == [(1.0, "elevator LOE λ = 0.8"), (2.0, "elevator + throttle bias")]
    for key in ("errors", "theta", "inputs"):
        fig = plots.figure(key, scenario2)
        top = fig.axes[0]
        names = {t.get_text(): t.xy[0] for t in top.texts if t.get_gid() == "fault"}
        assert names == {"elevator LOE λ = 0.8": 1.0, "elevator + throttle bias": 2.0}
        vertical = {ln.get_label(): ln.get_xdata()[0] for ln in top.get_lines()
                    if len(ln.get_xdata()) == 2 and ln.get_xdata()[0] == ln.get_xdata()[1]}
        assert vertical == names


def test_fault_cases_that_differ_are_labelled_per_run(scenario1):
    # case 1 is healthy; case 3 has both LOEs at 1 s and both biases at 2 s
    assert labels.fault_onsets(scenario1) == [(1.0, "elevator LOE λ = 0.9, throttle LOE λ = 0.8"),
                                              (2.0, "elevator + throttle bias")]
    case2 = replace(scenario1[1], spec=replace(scenario1[1].spec, faults=paper_case(2, t_loe=1.0, t_bias=2.0)))
    onsets = dict(labels.fault_onsets([scenario1[1], case2]))
    assert onsets[1.0] == "elevator/throttle LOE (per run)"
    assert onsets[2.0] == "elevator + throttle bias"           # same biases in both: named in full


# ---------------------------------------------------------------------------
# inputs

def test_input_axes_are_scaled_to_the_signals_with_the_limits_marked(scenario2):
    fig = plots.figure("inputs", scenario2)
    for column, limits in (("de_deg", np.degrees(0.3490658503988659) * np.array([-1, 1])),
                           ("throttle", np.array([0.0, 1.0]))):
        ax = _axes(fig, column)
        commanded = column.replace("de_deg", "de_cmd_deg").replace("throttle", "throttle_cmd")
        lo, hi = ax.get_ylim()
        span = limits[1] - limits[0]
        data = np.concatenate([np.asarray(r.series[c], float) for r in scenario2 for c in (column, commanded)])
        shown = data[(data >= limits[0] - 0.25 * span) & (data <= limits[1] + 0.25 * span)]
        assert lo <= shown.min() and hi >= shown.max()
        assert hi - lo <= 1.2 * (shown.max() - shown.min()) + 0.02 * span   # data fill the axis
        on_axis = [b for b in limits if lo <= b <= hi]
        drawn = {ln.get_ydata()[0] for ln in ax.get_lines() if ln.get_linestyle() == "-."}
        assert drawn == set(on_axis)
        legend = [t.get_text() for t in ax.get_legend().get_texts() if "limits" in t.get_text()]
        assert len(legend) == 1 and ("off-scale" in legend[0]) == (len(on_axis) < 2)
    # the elevator spans a few degrees in 3 s: the +-20 deg limits are off-scale, said so
    assert np.diff(_axes(fig, "de_deg").get_ylim())[0] < 20.0


# ---------------------------------------------------------------------------
# sliding surfaces

def test_sliding_surfaces_of_different_units_are_on_different_axes(scenario2):
    fig = plots.figure("sliding", scenario2)
    assert len(fig.axes) == 4
    ppc1, smc1 = _axes(fig, "s1:smc_ppc"), _axes(fig, "s1:smc")
    ppc2, smc2 = _axes(fig, "s2:smc_ppc"), _axes(fig, "s2:smc")
    assert ppc1.get_ylabel().endswith("[1/s]") and smc1.get_ylabel().endswith("[rad/s]")
    assert ppc2.get_ylabel().endswith("[-]") and smc2.get_ylabel().endswith("[m/s]")
    n = len(scenario2[0].series["t"])
    runs_on = {ax: [ln for ln in ax.get_lines() if len(ln.get_xdata()) == n] for ax in (ppc1, smc1)}
    assert len(runs_on[ppc1]) == 1 and len(runs_on[smc1]) == 2      # SMC+PPC alone; SMC and SMC-RL
    assert np.array_equal(runs_on[ppc1][0].get_ydata(), scenario2[0].series["s1"])
    assert "SMC, SMC-RL" in smc1.get_title(loc="left") and "SMC+PPC" in ppc1.get_title(loc="left")


def test_one_controller_gives_one_column_of_surfaces(scenario1):
    fig = plots.figure("sliding", scenario1)
    assert [ax.get_label() for ax in fig.axes] == ["s1:smc_ppc", "s2:smc_ppc"]


# ---------------------------------------------------------------------------
# files

def test_every_png_has_its_pdf_beside_it_and_bytes_repeat(tmp_path, scenario2):
    first = plots.study_figures(scenario2, tmp_path / "a", "scenario2", workers=2)
    again = plots.study_figures(scenario2, tmp_path / "b", "scenario2", workers=1)
    assert len(first) == len(plots.FIGURES)
    for p, q in zip(first, again):
        pdf = p.with_suffix(".pdf")
        assert pdf.read_bytes()[:5] == b"%PDF-" and pdf.read_bytes().rstrip().endswith(b"%%EOF")
        assert pdf.read_bytes() == q.with_suffix(".pdf").read_bytes()   # no creation date inside
        assert p.read_bytes() == q.read_bytes()          # forked or in order, the same files
    assert sorted(x.name for x in (tmp_path / "a").iterdir()) == sorted(
        f"{p.stem}{ext}" for p in first for ext in (".png", ".pdf"))


def test_summary_md_embeds_its_figures_and_the_links_resolve(tmp_path, scenario2):
    att, vel = scenario2[0].spec.envelopes
    metrics = {r.spec.name: compute_metrics(
        r.series, status=r.status, bands={"e1": (att.delta_lo, att.delta_hi), "e2": (vel.delta_lo, vel.delta_hi)},
        events=[], steps=r.steps, wall_s=r.wall_s) for r in scenario2}
    md_path, _ = report.write_study(tmp_path / "s2", "s2", scenario2, metrics)
    md = md_path.read_text()
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert len(images) == len(plots.FIGURES)
    assert not re.search(r"(?<!!)\[[^\]]*\]\([^)]+\.png\)", md)      # no bare links to PNGs
    links = re.findall(r"(?<!!)\[[^\]]*\]\(([^)]+\.pdf)\)", md)
    assert [Path(x).stem for x in links] == [Path(x).stem for x in images]
    for target in images + links:
        assert (md_path.parent / target).is_file(), target


def test_markdown_figure_lines():
    assert plots.markdown_figure("figures/fig10_errors.png") == [
        "![fig10_errors](figures/fig10_errors.png)", "",
        "Vector copy: [fig10_errors.pdf](figures/fig10_errors.pdf)", ""]


# ---------------------------------------------------------------------------
# decimation: the min/max envelope of a long series

def _bins_of(t, bins):
    """Each sample's span, by the rule plots.decimate states: ``bins`` equal spans of [t0, t_end]."""
    return np.minimum(np.floor((t - t[0]) / (t[-1] - t[0]) * bins).astype(int), bins - 1)


def _random_series(rng):
    n = int(rng.integers(2, 6000))
    t = np.cumsum(rng.uniform(0.001, 0.02, n)) if rng.random() < 0.5 else np.linspace(0.0, 140.0, n)
    kind = rng.integers(4)
    y = (rng.normal(size=n) if kind == 0                                     # noise
         else np.cumsum(rng.normal(size=n)) if kind == 1                     # a random walk
         else np.round(rng.normal(size=n), 1) if kind == 2                   # many ties
         else np.sin(t) + (rng.random(n) < 0.002) * rng.normal(0.0, 50.0, n))   # rare spikes
    return t, y, int(rng.integers(1, 800))


def _check_decimation(t, y, bins):
    td, yd = plots.decimate(t, y, bins)
    if len(y) <= 2 * bins:                                   # short: untouched
        assert td is t and yd is y
        return
    # a subsequence of the samples, in time order, first and last kept, at most 2 per span + ends
    idx = np.searchsorted(t, td)
    assert np.all(np.diff(idx) > 0) and np.array_equal(t[idx], td) and np.array_equal(y[idx], yd)
    assert idx[0] == 0 and idx[-1] == len(t) - 1
    assert len(td) <= 2 * bins + 2 and len(td) < len(t)
    # every span's smallest and largest value is drawn, inside that span
    span, kept = _bins_of(t, bins), _bins_of(td, bins)
    for b in np.unique(span):
        inside = yd[kept == b]
        assert inside.min() == y[span == b].min() and inside.max() == y[span == b].max(), b


def test_decimation_keeps_every_spans_extremes_and_the_ends():
    for seed in range(300):                                  # fixed seeds: the same 300 series every time
        rng = np.random.default_rng(seed)
        try:
            _check_decimation(*_random_series(rng))
        except AssertionError as exc:
            raise AssertionError(f"seed {seed}: {exc}") from exc


def test_decimation_leaves_gaps_and_short_series_alone():
    t = np.linspace(0.0, 10.0, 5000)
    y = np.sin(t)
    y[1234] = np.nan                                          # a gap the line must break at
    assert plots.decimate(t, y, 100)[1] is y
    assert plots.decimate(t, np.sin(t), 2500)[1].size == 5000   # 2 * bins points: untouched
    assert plots.decimate(t[:1], y[:1], 1)[0].size == 1


def test_long_runs_are_drawn_decimated_with_their_peaks(scenario2_60s):
    fig = plots.figure("errors", scenario2_60s)
    for side in ("full", "zoom"):
        ax = _axes(fig, f"e1_deg:{side}")
        solid = [ln for ln in ax.get_lines() if ln.get_linestyle() == "-" and len(ln.get_xdata()) > 2]
        assert len(solid) == len(scenario2_60s)
        for line, r in zip(solid, scenario2_60s):
            e = np.asarray(r.series["e1_deg"], float)
            y = np.asarray(line.get_ydata())
            assert len(y) < len(e) and y.max() == e.max() and y.min() == e.min()
            assert line.get_xdata()[-1] == r.series["t"][-1]
