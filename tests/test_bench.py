"""The bench's arithmetic (the measurements themselves are timings: not asserted in tests)."""

import pytest

from mfv_jsb.bench import CAMPAIGN_WORKERS, campaign_efficiency


def test_campaign_efficiency_is_issue_11s_formula():
    command = {"wall_s": 20.0, "cpu_s": 36.0, "steps": 2_000_000,
               "phases_s": {"startup": 1.0, "flying": 16.0, "figures": 2.5, "summary": 0.3, "exit": 0.2}}
    c = campaign_efficiency(command, 8e-6, 7e-6)
    useful = 2_000_000 * 8e-6 / CAMPAIGN_WORKERS                   # 8 s of each worker's flying
    assert c["efficiency"] == pytest.approx(useful / 20.0)
    assert c["flying_efficiency"] == pytest.approx(useful / 16.0)
    assert c["efficiency_without_figures"] == pytest.approx(useful / 17.5)
    assert c["cpu_efficiency"] == pytest.approx(2_000_000 * 7e-6 / 36.0)
    assert "cpu_efficiency" not in campaign_efficiency(command, 8e-6)


def test_the_closed_loop_steps_parts_add_up_to_it():
    """The driver's rest is what the closed-loop step has beyond its measured parts."""
    from mfv_jsb.bench import closed_parts
    med = {"bare": 20e-6, "jsbsim": 27e-6, "reads": 1e-6, "pose": 0.5e-6, "writes": 0.4e-6, "control": 2e-6}
    parts = closed_parts(med)
    assert sum(parts.values()) == pytest.approx(27.0)
    assert parts["driver_rest"] == pytest.approx(3.1) and parts["control_step"] == pytest.approx(2.0)


def test_the_control_step_replay_computes_what_the_run_computed():
    """bench_parts.control_step replays a flown run's arguments from its start: the log it
    writes is the run's own (so its time is that of the run's work, not of an idle step)."""
    import numpy as np

    from mfv_jsb import bench_parts
    from mfv_jsb.bench import _spec
    from mfv_jsb.loop.compose import entry_point
    from mfv_jsb.loop.simulate import run

    spec = _spec("jsbsim", 2.0)
    cap = bench_parts.capture(spec)
    A, p, s, log = cap["A"], cap["p"], cap["s"].copy(), np.empty(cap["shape"])
    step = entry_point(cap["loop"].control_step, (A, p, s, log, np.empty(0), *cap["calls"][0]))
    for args in cap["calls"]:
        step(A, p, s, log, np.empty(0), *args)
    flown = run(spec).series
    assert len(cap["calls"]) == len(flown["t"])
    np.testing.assert_array_equal(log[0], flown["t"])
    np.testing.assert_array_equal(log[1], flown["V"])
    assert bench_parts.control_step(cap) > 0.0


def test_the_frontier_timing_reads_its_phases_from_the_records(monkeypatch):
    """frontier_command times the shipped speed frontier as a command (its argv), and splits its
    wall into phases by the records' modification times, in order; a target of <= 180 s."""
    import os
    import time
    from pathlib import Path

    from mfv_jsb import bench
    from mfv_jsb.vehicle import paths

    def fake(argv, env, cwd):
        assert argv[:2] == ["frontier", str(paths.project_root() / "scenarios" / bench.FRONTIER_FILE)]
        assert argv[argv.index("--workers") + 1] == str(CAMPAIGN_WORKERS)
        d = Path(argv[argv.index("--out") + 1]) / "frontier-speed"
        d.mkdir()
        t0 = time.time()
        for i, name in enumerate(("evaluations.jsonl", "oracle.jsonl", "jsbsim.jsonl", "complete.json")):
            (d / name).write_text("")
            os.utime(d / name, (t0 + 10.0 * (i + 1), t0 + 10.0 * (i + 1)))
        return 45.0

    monkeypatch.setattr(bench, "_command_wall", fake)
    out = bench.frontier_command()
    assert out["wall_s"] == 45.0
    assert list(out["phases_s"]) == ["bisection", "oracle", "jsbsim", "outputs"]
    assert all(v == pytest.approx(10.0, abs=0.5) for k, v in out["phases_s"].items() if k != "bisection")
    assert bench.targets({"frontier_speed_wall_s": 200.0})["frontier_speed_wall_s"]["met"] is False


def test_a_campaign_whose_step_moved_under_it_leaves_its_target_open():
    from mfv_jsb import bench
    measured = {"campaign_efficiency_400": 0.95, "campaign_step_drift": 1.0}
    assert bench.targets(measured)["campaign_efficiency_400"]["met"] is True
    measured["campaign_step_drift"] = 2.06              # 42.8 us before, 20.8 after (2026-12-20)
    assert bench.targets(measured)["campaign_efficiency_400"]["met"] is None


def test_a_warm_target_reports_the_floor_beside_it():
    from mfv_jsb import bench
    measured = {"run_scenario2_jsbsim_warm_no_figures_s": 1.79, "run_scenario2_jsbsim_warm_floor_s": 1.2}
    t = bench.targets(measured)["run_scenario2_jsbsim_warm_no_figures_s"]
    assert (t["met"], t["floor"], t["reachable"]) == (False, 1.2, False)   # the floor is past 1 s
    measured["run_scenario2_jsbsim_warm_floor_s"] = 0.8
    assert bench.targets(measured)["run_scenario2_jsbsim_warm_no_figures_s"]["reachable"] is True
    assert "floor" not in bench.targets({"ratio_closed_jsbsim_to_bare": 1.2})["ratio_closed_jsbsim_to_bare"]


def test_the_tier_commands_are_medians_of_rounds_each_cold_one_on_an_empty_cache(monkeypatch):
    """tier_commands: every command once a round, a cold one with a compile cache of its own, the
    warm ones each followed by its floor; the medians, every round's value, and the warm command
    over its floor as the median of the rounds' ratios."""
    import os
    import subprocess
    import types

    from mfv_jsb import bench

    approx = pytest.approx                      # the fake clock sums the walls in floating point
    clock, caches, order = [0.0], [], []
    # each command's wall per round (a fake clock the fake subprocess advances)
    walls = {"cold": [7.0, 5.0, 6.0], "reduced": [6.5, 4.5, 9.0], "warm": [3.0],
             "figures": [5.0, 4.0, 6.0], "no-figures": [2.0, 3.0, 2.2]}

    def fake_run(argv, **kw):
        args, cache = argv[3:], kw["env"]["MFV_JSB_CACHE_DIR"]
        if "cold" in os.path.basename(cache):
            kind = "reduced" if "--plant" in args else "cold"
        else:
            kind = "warm" if args[0] == "warm" else "no-figures" if "--no-figures" in args else "figures"
        order.append(kind)
        caches.append(cache)
        clock[0] += walls[kind].pop(0)
        return subprocess.CompletedProcess(argv, 0, "", "tier: compiled (loops in the cache)\n")

    floors = iter([{"numba_jsbsim_s": 1.0, "bare_flight_s": 0.5, "floor_s": 1.5},
                   {"numba_jsbsim_s": 1.2, "bare_flight_s": 0.6, "floor_s": 1.8},
                   {"numba_jsbsim_s": 0.9, "bare_flight_s": 0.5, "floor_s": 1.4}])
    monkeypatch.setattr(bench.subprocess, "run", fake_run)
    monkeypatch.setattr(bench, "time", types.SimpleNamespace(perf_counter=lambda: clock[0]))
    monkeypatch.setattr(bench, "warm_floor", lambda: (order.append("floor"), next(floors))[1])
    frames = iter([1.0, 2.5, 1.1])
    frame_caches = []
    monkeypatch.setattr(bench, "figures_floor", lambda env: (order.append("frames"), frame_caches.append(
        env["MFV_JSB_CACHE_DIR"]), {"floor_s": next(frames)})[2])
    out = bench.tier_commands(reps=3)
    assert order == ["cold", "reduced"] * 3 + ["warm"] + ["figures", "no-figures", "floor", "frames"] * 3
    assert set(frame_caches) == {caches[6]}          # the figures' runs fly from the warm cache
    cold = [c for c, k in zip(caches, order[:7]) if k in ("cold", "reduced")]
    assert len(set(cold)) == 6                       # every cold command on a cache of its own
    assert out["run_scenario2_jsbsim_cold_s"] == approx(6.0) and out["run_scenario2_reduced_cold_s"] == approx(6.5)
    assert out["run_scenario2_jsbsim_cold_reps_s"] == approx([7.0, 5.0, 6.0])
    assert out["run_scenario2_jsbsim_warm_s"] == approx(5.0)
    assert out["run_scenario2_jsbsim_warm_no_figures_s"] == approx(2.2)
    assert out["warm_scenario2_s"] == approx(3.0) and "warm_scenario2_reps_s" not in out
    assert out["run_scenario2_jsbsim_warm_floor_s"] == 1.5
    assert out["run_scenario2_jsbsim_warm_floor"] == {"numba_jsbsim_s": 1.0, "bare_flight_s": 0.5, "floor_s": 1.5}
    # the rounds' ratios 2.0 / 1.5 = 1.33, 3.0 / 1.8 = 1.67, 2.2 / 1.4 = 1.57: their median
    assert out["run_scenario2_jsbsim_warm_no_figures_over_floor"] == approx(2.2 / 1.4)
    assert out["run_scenario2_jsbsim_warm_tier"] == "compiled"
    # with figures: each round's floor plus its figures' floor (2.5, 4.3, 2.5), and the ratios
    # 5.0 / 2.5, 4.0 / 4.3, 6.0 / 2.5: their medians
    assert out["run_scenario2_jsbsim_figures_floor_s"] == approx(1.1)
    assert out["run_scenario2_jsbsim_warm_with_figures_floor_s"] == approx(2.5)
    assert out["run_scenario2_jsbsim_warm_over_floor"] == approx(2.0)
    t = bench.targets(out)["run_scenario2_jsbsim_warm_s"]
    assert (t["floor"], t["reachable"]) == (approx(2.5), True)


def test_a_figure_frame_keeps_the_axes_text_and_drops_what_the_runs_drew():
    from mfv_jsb import bench
    from mfv_jsb.results.plots import new_figure
    fig = new_figure(4.0, 3.0)
    ax = fig.subplots()
    ax.plot([0.0, 10.0], [-1.0, 3.0], label="run")
    ax.fill_between([0.0, 10.0], -2.0, 4.0, alpha=0.2)
    ax.annotate("fault", xy=(5.0, 0.0))
    ax.legend()
    ax.set_ylabel("e1 [deg]")
    fig.suptitle("Fig. 10")
    limits = ax.get_xlim(), ax.get_ylim()
    assert bench.figure_frame(fig) is fig
    assert not (ax.lines or ax.collections or ax.texts) and ax.get_legend() is None
    assert (ax.get_xlim(), ax.get_ylim()) == limits          # so the same ticks and labels
    assert ax.get_ylabel() == "e1 [deg]" and fig.get_suptitle() == "Fig. 10"


def test_the_shared_floor_is_the_longest_job_or_the_total_over_the_workers():
    from mfv_jsb import bench
    assert bench.shared_floor([1.0, 1.0, 1.0, 1.0], 2) == 2.0
    assert bench.shared_floor([3.0, 0.5, 0.5], 2) == 3.0        # one job longer than the rest together
    assert bench.shared_floor([1.0, 2.0], 8) == 2.0             # no more workers than jobs count
    assert bench.shared_floor([1.0, 2.0], 1) == 3.0


def test_a_campaign_target_reports_the_two_worker_ceiling_beside_it():
    from mfv_jsb import bench
    measured = {"campaign_efficiency_400": 0.81, "campaign_efficiency_ceiling": 0.86}
    t = bench.targets(measured)["campaign_efficiency_400"]
    assert (t["met"], t["ceiling"], t["reachable"]) == (False, 0.86, False)   # below 0.9: out of reach
    measured["campaign_efficiency_ceiling"] = 0.95
    assert bench.targets(measured)["campaign_efficiency_400"]["reachable"] is True
    measured["campaign_efficiency_in_run_400"] = 0.92                       # by the step as flown: none
    assert "ceiling" not in bench.targets(measured)["campaign_efficiency_in_run_400"]


def test_the_side_by_side_measures_alternate_and_give_their_medians(monkeypatch):
    """study_sharing and two_worker_ceiling take their two measures in turn, round after round,
    and report the medians and their ratio."""
    from mfv_jsb import bench
    taken = []
    walls = {1: iter([2.0, 4.0, 3.0]), 2: iter([4.0, 5.0, 6.0])}

    def fake(processes):
        taken.append(processes)
        return next(walls[processes]) * 1e-6
    monkeypatch.setattr(bench, "_bare_steps_at_once", fake)
    out = bench.two_worker_ceiling(reps=3)
    assert taken == [1, 2] * 3
    assert out == pytest.approx({"alone_us": 3.0, "together_us": 5.0, "ceiling": 0.6})
    shares = []
    monkeypatch.setattr(bench, "bare_flight", lambda share: (shares.append(share), 1.0 if share == "run" else 2.0)[1])
    assert bench.study_sharing(reps=2) == {"per_run_s": 1.0, "per_core_s": 2.0, "ratio": 0.5}
    assert shares == ["run", "core"] * 2


def test_two_bare_step_children_fly_at_once_and_report_their_step():
    from mfv_jsb import bench
    step = bench._bare_steps_at_once(2, calls=1)
    assert 1e-7 < step < 1e-2                      # seconds per bare JSBSim step, of both children


def test_the_bare_flight_flies_the_plant_steps_it_is_given():
    import json
    from mfv_jsb import bench
    # one run of 0.2 s from scenario2's start, on the workers; it prints its wall
    for share in ("run", "core"):
        wall = bench._child(bench._CHILD_BARE_FLIGHT, {}, (json.dumps([[0.01, 20, 50.0, 3000.0, 0.0]] * 2), share))
        assert 0.0 < wall < 60.0


def test_the_campaign_s_loops_note_their_steps_and_cpu_as_they_fly(tmp_path):
    import subprocess
    import sys
    from mfv_jsb import bench
    # the child that times the campaign, on a short study: every JSBSim run's loop notes a line
    loops = tmp_path / "loops"
    loops.mkdir()
    argv = ["run", "scenario2.yaml", "--duration", "0.5", "--no-figures", "--out", str(tmp_path / "out")]
    subprocess.run([sys.executable, "-c", bench._CHILD_TIMED_LOOPS, str(loops), *argv], check=True,
                   capture_output=True, cwd=tmp_path)
    lines = [ln.split() for f in loops.iterdir() for ln in f.read_text().splitlines()]
    flown = sorted(int(n) for n, _ in lines)
    assert flown[-3:] == [51, 51, 51]              # three runs of 0.5 s at 100 Hz (and warm-ups of 1)
    assert all(float(c) > 0.0 for n, c in lines if int(n) == 51)
