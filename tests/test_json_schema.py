"""The JSON Schemas of the scenario, campaign and tuning files (issue 24 item 1): generated from
the loaders' tables, shipped beside the scenarios, naming every controller and preset; every
shipped file carries the editor line and validates; bad input is refused by both the schema and
the loader; ``scenarios/example.yaml`` names every key of the schema."""

import json
import re
import sys
from pathlib import Path

import jsonschema
import pytest

from mfv_jsb.campaign import spec as campaign_spec
from mfv_jsb.cli import main
from mfv_jsb.control.registry import registered
from mfv_jsb.studies import scenario as sc
from mfv_jsb.studies import tune_spec
from mfv_jsb.studies.json_schema import (KINDS, builtin_controllers, generated_files, kind_of, modeline,
                                         schema)
from mfv_jsb.studies.schema import (Integer, Number, Raw, ScenarioError, Sub, check_json,
                                    read_yaml)

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
SHIPPED = sorted(SCENARIOS.glob("*.yaml"))
sys.path.insert(0, str(Path(__file__).parent))
from test_scenario import BAD  # noqa: E402


@pytest.fixture(scope="session")  # [choice] cheap and read-only: not a loadgroup
def validators():
    out = {}
    for kind in KINDS:
        s = schema(kind, builtin_controllers())
        jsonschema.Draft202012Validator.check_schema(s)
        out[kind] = jsonschema.Draft202012Validator(s)
    return out


@pytest.mark.parametrize("path", sorted(generated_files(ROOT)), ids=lambda p: p.name)
def test_shipped_schemas_equal_the_generated_ones(path):
    expected = generated_files(ROOT)[path]
    assert path.is_file(), f"{path} missing: run `python -m mfv_jsb.studies.json_schema`"
    assert path.read_text() == expected, f"{path} drifted: run `python -m mfv_jsb.studies.json_schema`"


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_every_shipped_file_names_its_schema_and_validates(path, validators):
    data = read_yaml(path)
    kind = kind_of(data)
    first = path.read_text().splitlines()[0]
    assert first == modeline(kind), f"{path.name}: first line {first!r}"
    target = path.parent / first.split("$schema=", 1)[1]
    assert target.is_file()
    errors = [f"{list(e.absolute_path)}: {e.message}" for e in validators[kind].iter_errors(data)]
    assert errors == []


def test_the_kinds_are_the_validate_commands():
    assert kind_of({"study": {}}) == "scenario" and kind_of({"campaign": {}}) == "campaign"
    assert kind_of({"tune": {}}) == "tune"
    assert {kind_of(read_yaml(p)) for p in SHIPPED} == set(KINDS)


#: Rows of tests/test_scenario.py's BAD table the schema refuses too: types, ranges, choices,
#: unknown keys, names, per-controller presets and gains. The rest are rules across fields or
#: counts (mu_inf < mu0, whole control steps, caps, duplicate names) only the loader can judge.
SCHEMA_REFUSES = [
    "unknown-top-key", "unknown-run-key", "string-for-number", "list-for-mapping", "lambda-above-1",
    "lambda-negative", "zero-duration", "negative-dt", "unknown-controller", "unknown-preset",
    "unknown-plant", "unknown-fault-case", "case-with-actuator", "unknown-morphing-kind", "xi-above-1",
    "not-a-mapping", "runs-missing", "runs-empty", "run-not-a-mapping", "bad-run-name",
    "run-name-missing", "negative-gain", "unknown-gain", "gain-of-other-controller",
    "unknown-guidance-key", "bad-bias-shape", "unknown-breach-rule", "log-every-zero", "bool-for-number",
    "unknown-disturbance-kind", "unknown-envelope-preset", "error-in-defaults", "name-in-defaults",
    "seed-negative", "study-name-missing", "unknown-uncertainty", "negative-uncertainty",
    "string-initial-offset", "integer-too-large-for-int64", "throttle-limit-above-1",
    "throttle-limit-below-0", "negative-morphing-time", "altitude-above-the-atmosphere",
    "run-name-too-long", "study-name-too-long", "run-named-summary.md", "run-named-figures",
    "run-named-complete.json",
]
_CASES = {case[0]: case[1] for case in BAD}


@pytest.mark.parametrize("case", SCHEMA_REFUSES)
def test_bad_input_is_refused_by_the_schema_and_the_loader(case, tmp_path, validators):
    path = tmp_path / "study.yaml"
    path.write_text(_CASES[case])
    data = read_yaml(path)
    assert not validators["scenario"].is_valid(data)
    with pytest.raises(ScenarioError):
        sc.load_study(path)


def test_the_sample_is_most_of_the_table():
    assert set(SCHEMA_REFUSES) <= set(_CASES) and len(SCHEMA_REFUSES) >= 0.6 * len(BAD)


@pytest.mark.parametrize("dispersions", [
    {"elevator.lambda": {"uniform": {"low": 0.5, "high": 1.5}}},      # leaves [0, 1]
    {"uncertainty.CL": {"normal": {"mean": 1.0, "std": 0.1}}},        # unclipped on a bounded one
    {"elevator.lamda": 0.5},                                          # unknown parameter
    {},                                                               # none
    {"disturbance.scale": {"uniform": {"low": 0.5}, "normal": {"mean": 1, "std": 1}}},   # two
    {"disturbance.scale": {"choice": {"values": []}}},
])
def test_bad_dispersions_are_refused_by_the_schema_and_the_loader(dispersions, tmp_path, validators):
    data = {"campaign": {"name": "c"}, "base": "scenario2.yaml", "samples": 2, "dispersions": dispersions}
    assert not validators["campaign"].is_valid(data)
    (tmp_path / "scenario2.yaml").write_text((SCENARIOS / "scenario2.yaml").read_text())
    with pytest.raises(ScenarioError):
        campaign_spec.parse_campaign(data, tmp_path / "c.yaml")


def test_the_schema_names_every_controller_and_preset():
    controllers = registered()
    s = schema("scenario")
    run = s["$defs"]["run"]
    names = run["properties"]["controller"]["anyOf"][0]["enum"]
    assert names == list(controllers)
    cases = {c["if"]["properties"]["controller"]["const"]: c["then"] for c in run["allOf"]}
    assert set(cases) == set(controllers)
    for name, cls in controllers.items():
        assert cases[name]["properties"]["preset"]["anyOf"][0]["enum"] == sorted(cls.presets)
        gains = cases[name]["properties"]["gains"]["properties"]
        assert set(gains) == {f.name for f in __import__("dataclasses").fields(cls.Params)}
    assert run["properties"]["envelope"]["anyOf"][0]["enum"] == sorted(controllers["smc_ppc"].presets)
    tune = schema("tune")
    assert tune["properties"]["controller"]["enum"] == list(controllers)
    for case in tune["allOf"]:
        cls = controllers[case["if"]["properties"]["controller"]["const"]]
        assert case["then"]["properties"]["gains"]["propertyNames"]["enum"] == \
            tune_spec.tunable_paths(next(iter(cls.presets.values())))


def _sections():
    """Every section the three loaders read with, reached from their tables."""
    roots = [sc._TOP, sc._RUN, sc._FAULT_CASE, sc._FAULTS, sc._LATERAL, sc._REALISM, sc._ENVELOPES,
             campaign_spec._TOP, campaign_spec.DISPERSIONS, *campaign_spec._DISTRIBUTIONS.values(),
             tune_spec._TOP, tune_spec._GAIN] + [sc._gains(cls.Params) for cls in registered().values()]
    seen, out = set(), []
    while roots:
        section = roots.pop()
        if id(section) in seen:
            continue
        seen.add(id(section))
        out.append(section)
        for f in section.fields.values():
            conv = f.conv.shape if isinstance(f.conv, Raw) and f.conv.shape is not None else f.conv
            if isinstance(conv, Sub):
                roots.append(conv.section)
    return out


def _checks():
    out = {}
    for section in _sections():
        for key, f in section.fields.items():
            conv = getattr(f.conv, "value", f.conv)          # a dispersion's parameter range
            if isinstance(conv, (Number, Integer)) and conv.check:
                out[conv.check[1]] = conv.check
    return out


@pytest.mark.parametrize("check", list(_checks().values()), ids=lambda c: c[1][:40])
def test_every_range_check_has_bounds_that_agree_with_its_predicate(check):
    bounds = check_json(check)
    assert bounds, f"the schema cannot read the range {check[1]!r}"
    ok = check[0]
    if "enum" in bounds:
        assert all(ok(x) for x in bounds["enum"])
        return
    for key, x in bounds.items():
        step = 1 if isinstance(x, int) and x != 0 and abs(x) > 1 else max(abs(x), 1.0) * 1e-9
        inside, outside = {"minimum": (x, x - step), "exclusiveMinimum": (x + step, x),
                           "maximum": (x, x + step), "exclusiveMaximum": (x - step, x)}[key]
        assert ok(inside) and not ok(outside), (key, x)


def test_example_names_every_key_and_loads(validators):
    path = SCENARIOS / "example.yaml"
    text = path.read_text()
    keys = set()

    def walk(node):
        if isinstance(node, dict):
            keys.update(node.get("properties", {}))
            for value in node.values():
                walk(value)
        elif isinstance(node, list):
            for value in node:
                walk(value)
    whole = schema("scenario", builtin_controllers())
    del whole["$defs"]["run"]["allOf"]      # each controller's gains: `mfv-jsb list` and the schema name them
    walk(whole)
    data = read_yaml(path)
    written = set()                          # the keys of the data, and those its comments show

    def collect(node):
        if isinstance(node, dict):
            written.update(node)
            for value in node.values():
                collect(value)
        elif isinstance(node, list):
            for value in node:
                collect(value)
    collect(data)
    comments = "\n".join(line.split("#", 1)[1] for line in text.splitlines() if "#" in line)
    written |= set(re.findall(r"([A-Za-z_][A-Za-z0-9_]*):", comments))
    assert sorted(keys - written) == []
    assert validators["scenario"].is_valid(data)
    study = sc.load_study(path)
    assert {r.controller for r in study.runs} == set(builtin_controllers())
    assert {r.plant for r in study.runs} == {"jsbsim", "reduced"}
    assert any(r.realism.effects for r in study.runs) and any(r.faults.elevator.lambda_ < 1 for r in study.runs)
    for stale in ("smc_ppc | smc | smc_rl", "not yet flown", "every controller has"):
        assert stale not in text


def test_command_prints_the_schema(capsys):
    assert main(["schema", "campaign"]) == 0
    assert json.loads(capsys.readouterr().out) == schema("campaign")


def test_command_prints_the_frontier_schema(capsys):
    """The frontier file (mfv_jsb.frontier.spec) has its schema too, from its own tables."""
    assert main(["schema", "frontier"]) == 0
    out = json.loads(capsys.readouterr().out)
    from mfv_jsb.frontier import spec
    assert set(out["properties"]) == set(spec._TOP.fields)
    assert out["properties"]["channels"]["enum"] == ["e1", "e2", "both"]
