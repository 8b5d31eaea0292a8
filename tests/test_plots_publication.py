"""Figures for a paper (issue 24 item 4): identical lines are drawn once and said so, no empty
panels (a controller without sliding surfaces), no folders in titles, no titles on request."""

from dataclasses import replace

import numpy as np
import pytest
from matplotlib.text import Text

from mfv_jsb import control
from mfv_jsb.loop.simulate import RunSpec, run
from mfv_jsb.mission.faults import paper_case
from mfv_jsb.results import plots

DURATION_S = 2.0


def _spec(name, controller):
    env = control.preset("smc_ppc", "paper-scenario2")
    return RunSpec(name, "reduced", controller, control.preset(controller, "paper-scenario2"),
                   (env.attitude, env.velocity), faults=paper_case(2, t_loe=1.0, t_bias=1.5),
                   duration_s=DURATION_S)


@pytest.fixture(scope="module")
def three(aero_data):
    return [run(_spec(c, c), aero_data) for c in ("smc_ppc", "smc", "smc_rl")]


def _without_surfaces(result, controller="/home/someone/work/pid.py:PitchPID"):
    """The run as a controller without sliding surfaces (NaN s1, s2) named by a file path logs it."""
    series = {**result.series, "s1": np.full_like(result.series["s1"], np.nan),
              "s2": np.full_like(result.series["s2"], np.nan)}
    return replace(result, series=series, spec=replace(result.spec, name="pid", controller=controller))


def _texts(fig):
    return [t.get_text() for t in fig.findobj(Text) if t.get_text()]


def _lines(ax):
    return [line for line in ax.get_lines() if len(line.get_xdata()) > 2]


def test_identical_schedules_are_one_line_with_a_note(three):
    fig = plots.figure("xi", three)
    (ax,) = fig.axes
    assert len(_lines(ax)) == 1                                         # not three on top of each other
    notes = [t.get_text() for t in ax.texts if t.get_gid() == "identical"]
    assert notes == ["one line for SMC+PPC, SMC, SMC-RL (identical)"]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend[:3] == ["SMC+PPC", "SMC", "SMC-RL"]


def test_different_lines_are_all_drawn_without_a_note(three):
    fig = plots.figure("alpha_q", three)
    for ax in fig.axes:
        assert len(_lines(ax)) == 3 and not [t for t in ax.texts if t.get_gid() == "identical"]


def test_identical_runs_groups_by_the_whole_record(three):
    a, b, c = three
    assert plots.identical_runs(three, "xi") == [[0, 1, 2]]
    assert plots.identical_runs(three, "e1_deg") == [[0], [1], [2]]
    shorter = replace(b, series={k: v[:-1] for k, v in b.series.items()})
    assert plots.identical_runs([a, shorter], "xi") == [[0], [1]]      # a prefix is another record


def test_no_empty_sliding_panel_for_a_controller_without_surfaces(three, tmp_path, figures_not_drawn):
    runs = [three[0], _without_surfaces(three[1])]
    fig = plots.figure("sliding", runs)
    assert len(fig.axes) == 2                                           # SMC+PPC's column only
    for ax in fig.axes:
        assert any(np.isfinite(line.get_ydata()).any() for line in _lines(ax))
    assert "(no surfaces: pid)" in fig.axes[0].get_title(loc="left")
    written = plots.study_figures([_without_surfaces(three[1])], tmp_path, None, workers=1)
    assert "sliding.png" not in {p.name for p in written} | set(figures_not_drawn)
    assert len(figures_not_drawn) == len(plots.FIGURES) - 1
    with pytest.raises(ValueError, match="no run has sliding surfaces"):
        plots.figure("sliding", [_without_surfaces(three[0])])


@pytest.mark.parametrize("key", [f.key for f in plots.FIGURES])
def test_no_folder_in_any_text_of_a_figure(three, key):
    runs = [three[0], _without_surfaces(three[1], "/home/someone/work/pid.py:PitchPID")]
    texts = _texts(plots.figure(key, runs, number=10, study_name="scenario2"))
    assert not [t for t in texts if "/home" in t or "someone" in t], texts
    if key == "sliding":
        assert any("pid.py:PitchPID" in t or "pid" in t for t in texts)


def test_titles_none_leaves_the_figure_without_its_title(three, tmp_path, figures_not_drawn):
    titled = plots.figure("errors", three, number=10, study_name="scenario2")
    assert titled.get_suptitle().startswith("Fig. 10: ")
    bare = plots.figure("errors", three, number=10, study_name="scenario2", title=False)
    assert bare.get_suptitle() == "" and not [t for t in _texts(bare) if "Fig. 10" in t or "scenario2" in t]
    paths = plots.study_figures(three, tmp_path, "scenario2", study_name="scenario2", workers=1, titles=False)
    assert {p.name for p in paths} == set(figures_not_drawn) >= {"fig10_errors.png", "xi.png"}
    for name, fig in figures_not_drawn.items():          # every figure of the study, untitled
        assert fig.get_suptitle() == "" and not [t for t in _texts(fig) if "scenario2" in t], name


def test_run_option_reaches_the_figures(monkeypatch, tmp_path):
    from mfv_jsb import cli
    seen = {}

    def fake_fly(study, out, **kw):
        seen.update(kw)
        raise SystemExit(0)
    monkeypatch.setattr("mfv_jsb.studies.study.fly_study", fake_fly)
    monkeypatch.setattr("mfv_jsb.studies.study.check_start", lambda study: None)
    with pytest.raises(SystemExit):
        cli.main(["run", "scenario2.yaml", "--out", str(tmp_path), "--figure-titles", "none", "--plant", "reduced"])
    assert seen["titles"] is False
