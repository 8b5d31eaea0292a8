"""JSON Schemas (draft 2020-12) of the scenario, campaign and tuning files, generated from the
loaders' own :class:`~mfv_jsb.studies.schema.Section` tables (``mfv-jsb schema KIND``).

Each key's converter gives its type, range and choices (``Conv.json``), the table or the built
class's numpydoc its description and unit, the built class its default. What a section cannot
say alone is added here: a run's controller-dependent ``preset`` and ``gains`` (one
``if``/``then`` per controller), the two ``faults`` forms, ``lateral``'s names, the tuning's
gain paths per controller. The schema is an editor's aid, never stricter than the loader and
looser where a check spans fields (``mu_inf < mu0``, whole control steps, work caps): the
loader stays the judge. The shipped copies in ``scenarios/schemas/`` are these schemas with
the package's own controllers (``tests/test_json_schema.py`` fails when they differ); the
command adds any controller an entry point registers.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Callable, Mapping

from mfv_jsb.control.interface import Controller
from mfv_jsb.studies.schema import section_json
from mfv_jsb.vehicle.paths import write_generated

__all__ = ["KINDS", "MODELINE", "builtin_controllers", "generated_files", "kind_of", "modeline", "schema",
           "schema_text", "shipped_schema", "write"]

DRAFT = "https://json-schema.org/draft/2020-12/schema"
#: The folder of the shipped schemas, relative to the shipped scenario files.
FOLDER = "schemas"
#: The first line of every shipped YAML file; ``{path}``: its schema, relative to the file.
MODELINE = "# yaml-language-server: $schema={path}"
#: File kind -> the top-level key that marks it (``mfv-jsb validate``'s dispatch).
KINDS = {"scenario": "study", "campaign": "campaign", "tune": "tune", "frontier": "frontier"}


def builtin_controllers() -> dict[str, type[Controller]]:
    """The package's own controllers (:data:`mfv_jsb.control.registry.BUILTIN`), by name."""
    from mfv_jsb.control.registry import BUILTIN, _load
    return {cls.name: cls for cls in map(_load, BUILTIN)}


def _preset_json(cls: type[Controller]) -> dict[str, Any]:
    return {"description": f"a {cls.name} preset or a preset file", "anyOf": [{"enum": sorted(cls.presets)},
                      {"type": "string", "pattern": r"\.ya?ml$",
                       "description": "a preset file (mfv-jsb tune's tuned.yaml), relative to this file"}]}


def _gains_json(cls: type[Controller]) -> dict[str, Any]:
    from mfv_jsb.studies.scenario import _gains
    out = section_json(_gains(cls.Params), required=False)
    out["description"] = f"{cls.name} gains over the preset (keys omitted keep the preset's values)"
    return out


def _controller_cases(controllers: Mapping[str, type[Controller]],
                      then: Callable[[type[Controller]], dict[str, Any]]) -> list[dict[str, Any]]:
    """One ``if controller is X then ...`` per controller."""
    return [{"if": {"properties": {"controller": {"const": name}}, "required": ["controller"]},
             "then": then(cls)} for name, cls in controllers.items()]


def _run_json(controllers: Mapping[str, type[Controller]]) -> dict[str, Any]:
    from mfv_jsb.studies import scenario as sc
    run = section_json(sc._RUN)
    props = run["properties"]
    names = list(controllers)
    props["controller"].update(anyOf=[
        {"enum": names},
        {"type": "string", "pattern": ".:.", "description": "module:Class or file.py:Class (relative to this "
         "file); runs that code"}])
    props["preset"].update(type="string")
    props["gains"].update(type="object")
    smc_ppc = controllers.get("smc_ppc")
    props["envelope"].update(anyOf=[{"enum": sorted(smc_ppc.presets) if smc_ppc else []},
                                    section_json(sc._ENVELOPES)])
    props["faults"].update(type="object", **{
        "if": {"required": ["case"]}, "then": section_json(sc._FAULT_CASE), "else": section_json(sc._FAULTS)})
    props["lateral"].update(anyOf=[{"enum": ["none", sc.AUTO]}, section_json(sc._LATERAL, required=False)])
    props["realism"].update(section_json(sc._REALISM, required=False))
    props["uncertainty"].pop("default", None)
    run["allOf"] = _controller_cases(controllers, lambda cls: {"properties": {
        "preset": _preset_json(cls), "gains": _gains_json(cls)}})
    run.pop("required", None)         # name: required of a run, refused in defaults; controller may be a default
    return run


def _scenario(controllers: Mapping[str, type[Controller]]) -> dict[str, Any]:
    from mfv_jsb.studies import scenario as sc
    top = section_json(sc._TOP)
    top["$defs"] = {"run": _run_json(controllers)}
    p = top["properties"]
    p["defaults"].update({"$ref": "#/$defs/run", "not": {"required": ["name"]}})
    p["runs"].update(type="array", minItems=1, items={"$ref": "#/$defs/run", "required": ["name"]})
    return top


def _campaign(controllers: Mapping[str, type[Controller]]) -> dict[str, Any]:
    from mfv_jsb.campaign import spec
    del controllers   # the arms are the base scenario's
    return section_json(spec._TOP)


def _tune(controllers: Mapping[str, type[Controller]]) -> dict[str, Any]:
    from mfv_jsb.studies import tune_spec
    top = section_json(tune_spec._TOP)
    top["properties"]["controller"]["enum"] = list(controllers)
    top["properties"]["gains"].update(type="object", minProperties=1)
    top["properties"]["objective"]["minProperties"] = 1
    gain = section_json(tune_spec._GAIN)

    def paths(cls: type[Controller]) -> dict[str, Any]:
        valid = tune_spec.tunable_paths(next(iter(cls.presets.values())))
        return {"properties": {"preset": _preset_json(cls), "gains": {
            "description": f"{cls.name} gains searched, by dotted path",
            "propertyNames": {"enum": valid}, "additionalProperties": gain}}}
    top["allOf"] = _controller_cases(controllers, paths)
    return top


def _frontier(controllers: Mapping[str, type[Controller]]) -> dict[str, Any]:
    from mfv_jsb.frontier import spec
    del controllers   # the arms are the base campaign's
    return section_json(spec._TOP)


_BUILDERS: dict[str, tuple[str, Callable[[Mapping[str, type[Controller]]], dict[str, Any]]]] = {
    "scenario": ("mfv-jsb scenario (study) file", _scenario),
    "campaign": ("mfv-jsb Monte Carlo campaign file", _campaign),
    "tune": ("mfv-jsb tuning file", _tune),
    "frontier": ("mfv-jsb feasibility frontier file", _frontier),
}


def schema(kind: str, controllers: Mapping[str, type[Controller]] | None = None) -> dict[str, Any]:
    """The JSON Schema of a ``kind`` file (a key of :data:`KINDS`).

    Parameters
    ----------
    kind
        ``scenario``, ``campaign``, ``tune`` or ``frontier``.
    controllers
        The controllers it names (default: every registered one, entry points too).

    Raises
    ------
    KeyError
        An unknown kind.
    """
    if controllers is None:
        from mfv_jsb.control.registry import registered
        controllers = registered()
    title, build = _BUILDERS[kind]
    body = build(controllers)
    body.pop("description", None)
    return {"$schema": DRAFT, "$id": f"https://mfv-jsb.invalid/schemas/{kind}.json", "title": title,
            "description": f"Generated by `mfv-jsb schema {kind}` from the loader's tables "
                           "(mfv_jsb.studies.json_schema); the loader stays the judge of cross-field rules.",
            **body}


def schema_text(kind: str, controllers: Mapping[str, type[Controller]] | None = None) -> str:
    """:func:`schema` as the text written and shipped (2-space indent, a final newline)."""
    return json.dumps(schema(kind, controllers), indent=2, ensure_ascii=False) + "\n"


def shipped_schema(kind: str, folder: Path | None = None) -> Path:
    """The shipped schema file of ``kind`` (``scenarios/schemas/<kind>.json``)."""
    from mfv_jsb.vehicle.paths import scenarios_dir
    return (folder or scenarios_dir()) / FOLDER / f"{kind}.json"


def kind_of(data: Any) -> str:
    """The kind of a parsed file: the first kind whose top-level key it has (else ``scenario``)."""
    if isinstance(data, dict):
        for kind, key in KINDS.items():
            if key in data:
                return kind
    return "scenario"


def modeline(kind: str) -> str:
    """The first line of a shipped ``kind`` file (its schema relative to ``scenarios/``)."""
    return MODELINE.format(path=f"{FOLDER}/{kind}.json")


def generated_files(root: Path) -> dict[Path, str]:
    """The shipped schema files under checkout ``root`` and their text (the package's controllers)."""
    controllers = builtin_controllers()
    return {shipped_schema(kind, root / "scenarios"): schema_text(kind, controllers) for kind in KINDS}


def write(root: Path) -> list[Path]:
    """Write the shipped schemas under ``root`` (``python -m mfv_jsb.studies.json_schema``)."""
    return write_generated(generated_files(root))


if __name__ == "__main__":
    for p in write(Path(__file__).resolve().parents[2]):
        print(p)
