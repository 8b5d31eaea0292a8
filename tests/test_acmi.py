"""``mfv-jsb export RUN --acmi`` (issue 24 item 5): a JSBSim run as a Tacview ACMI 2.2 text file,
parsed back against the format: header, global properties, monotonic frames, the aircraft's
transform in degrees and metres matching the run's logged pose, fault onsets as bookmarks."""

import json
import re

import numpy as np
import pytest

from mfv_jsb.cli import main
from mfv_jsb.plants.jsbsim import POSE
from mfv_jsb.results.acmi import OBJECT_ID, ExportError, read_run
from mfv_jsb.studies.scenario import parse_study
from mfv_jsb.studies.study import fly_study

EVERY = 7


def _study(plant: str):
    return parse_study({
        "study": {"name": f"replay-{plant}"},
        "defaults": {"controller": "smc_ppc", "plant": plant,
                     "faults": {"elevator": {"lambda": 0.8, "t_loe_s": 1.0},
                                "throttle": {"lambda": 0.9, "t_loe_s": 2.5}},
                     "morphing": {"kind": "linear", "t_start_s": 0.5, "t_end_s": 3.5},
                     "time": {"duration_s": 4.0}},
        "runs": [{"name": "a"}]})


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    out = tmp_path_factory.mktemp("acmi")
    outcome = fly_study(_study("jsbsim"), out, figures=False, workers=1)
    return outcome.study_dir / "a"


def _split(line: str) -> list[str]:
    """An ACMI line's comma-separated fields (``\\,`` is an escaped comma)."""
    return [f.replace("\\,", ",") for f in re.split(r"(?<!\\),", line)]


def _parse(text: str):
    lines = text.splitlines()
    header, body = lines[:2], lines[2:]
    globals_, frames, marks, t = {}, [], [], None
    for line in body:
        if line.startswith("#"):
            t = float(line[1:])
            frames.append(t)
            continue
        obj, *props = _split(line)
        values = dict(p.split("=", 1) for p in props)
        if obj == "0" and t is None:
            globals_.update(values)
        elif obj == "0":
            assert set(values) == {"Event"} and values["Event"].startswith("Bookmark|"), line
            marks.append((t, values["Event"].split("|", 1)[1]))
        else:
            assert obj == OBJECT_ID and t is not None, line
            frames[-1] = (t, values)
    return header, globals_, frames, marks


def test_a_jsbsim_run_logs_its_pose_after_the_contract_columns(flown):
    series, _, _ = read_run(flown)
    header = (flown / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert header[-len(POSE):] == list(POSE)
    # flying north on the equator: the latitude gained is the ground distance over the radius
    lat = np.radians(series["lat_deg"])
    distance = np.sum(0.5 * (series["V"][1:] + series["V"][:-1]) * np.diff(series["t"])
                      * np.cos(np.radians(series["theta_deg"] - series["alpha_deg"]))[1:])
    radius = 6378137.0 * (1.0 - 0.00669437999014) + 3000.0    # WGS84's meridian radius at the equator, + h
    # 1e-3: the trapezoid over logged steps and the few metres of climb, not the Earth model
    assert (lat[-1] - lat[0]) * radius == pytest.approx(distance, rel=1e-3)
    assert np.all(np.abs(series["roll_deg"]) < 1.0)          # a symmetric run stays wings level
    assert np.all((series["heading_deg"] < 1.0) | (series["heading_deg"] > 359.0))


def test_export_parses_back_against_the_format(flown, tmp_path):
    out = tmp_path / "r.acmi"
    assert main(["export", str(flown), "--acmi", "--out", str(out), "--every", str(EVERY)]) == 0
    text = out.read_text(encoding="utf-8")
    header, globals_, frames, marks = _parse(text)
    assert header == ["FileType=text/acmi/tacview", "FileVersion=2.2"]
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", globals_["ReferenceTime"])
    assert float(globals_["ReferenceLongitude"]) == 0 and float(globals_["ReferenceLatitude"]) == 0
    assert f"1 logged row in {EVERY}" in globals_["Comments"]
    times = [f[0] if isinstance(f, tuple) else f for f in frames]
    assert all(b > a for a, b in zip(times, times[1:]))            # monotonic frame times
    series, events, _ = read_run(flown)
    rows = list(range(0, len(series["t"]), EVERY))
    rows += [len(series["t"]) - 1] if rows[-1] != len(series["t"]) - 1 else []
    samples = [f for f in frames if isinstance(f, tuple)]
    assert [s[0] for s in samples] == pytest.approx(series["t"][rows], abs=5e-4)
    for (t, values), r in zip(samples, rows):
        lon, lat, alt, roll, pitch, yaw = map(float, values["T"].split("|"))
        assert (lon, lat) == pytest.approx((series["lon_deg"][r], series["lat_deg"][r]), abs=1e-7)  # deg
        assert alt == pytest.approx(series["h"][r], abs=1e-3)                                        # m
        assert (roll, pitch, yaw) == pytest.approx(
            (series["roll_deg"][r], series["theta_deg"][r], series["heading_deg"][r]), abs=1e-3)     # deg
        assert float(values["TAS"]) == pytest.approx(series["V"][r], abs=1e-3)                       # m/s
        assert float(values["Xi"]) == pytest.approx(series["xi"][r], abs=1e-4)
    first = samples[0][1]
    assert first["Type"] == "Air+FixedWing" and first["Pilot"] == "smc_ppc"
    assert "Type" not in samples[1][1]                            # set once, kept by the viewer
    assert 2800.0 < alt < 3200.0                                  # metres, not feet
    faults = [(e["t"], e["detail"]) for e in events if e["kind"] == "fault"]
    assert len(faults) == 2
    for t, detail in faults:
        assert (pytest.approx(t, abs=5e-4), f"fault: {detail}") in [(m[0], m[1]) for m in marks]


def test_export_refuses_what_is_not_a_jsbsim_run(tmp_path, capsys):
    outcome = fly_study(_study("reduced"), tmp_path / "o", figures=False, workers=1)
    run = outcome.study_dir / "a"
    with pytest.raises(ExportError, match="needs a JSBSim run"):
        read_run(run)
    assert main(["export", str(run), "--acmi"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "JSBSim" in err and not (run / "replay.acmi").exists()
    assert main(["export", str(outcome.study_dir), "--acmi"]) == 2
    assert "not a run folder" in capsys.readouterr().err


def test_a_run_without_pose_columns_is_refused(flown, tmp_path):
    import shutil
    old = tmp_path / "old"
    shutil.copytree(flown, old)
    lines = (old / "timeseries.csv").read_text().splitlines()
    cut = len(POSE)
    (old / "timeseries.csv").write_text("\n".join(",".join(l.split(",")[:-cut]) for l in lines) + "\n")
    with pytest.raises(ExportError, match="fly the run again"):
        read_run(old)
    assert json.loads((old / "events.json").read_text())            # the rest of the folder is intact
