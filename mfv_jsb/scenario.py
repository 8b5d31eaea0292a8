"""Scenario YAML -> validated frozen dataclasses (one file = one study).

A study file has four top-level keys::

    study:    {name, description}          # name: an output folder name
    seed:     0                            # int >= 0
    defaults: {...run settings...}         # shared by every run (optional)
    runs:     [{name, ...run settings...}] # non-empty; each overrides any default

A run's settings are merged over ``defaults`` key by key (recursively for mappings), except
``faults`` and ``envelope``, which have alternative forms and are replaced whole. See
``scenarios/example.yaml`` for every field with its unit and default.

The schema is a table: each section (``Section``) lists its keys with a converter that reads,
checks and converts one YAML value (and writes it back for :func:`resolved`), the dataclass
attribute it fills, and its default. Defaults come from the dataclasses themselves (or the
controller preset, for ``gains``), so this module restates none of them.

Errors are :class:`ScenarioError`, one line: ``<file>: <field path>: <problem> (line N)``.
The line is that of the offending key (or list item) in the file the value was written in; a
value inherited from ``defaults`` is reported at its ``defaults.`` path.

[choice] Elevator quantities are in degrees where a person writes them (``de_min_deg``,
``theta_e_deg``, the attitude envelope ``mu0_deg``) and in radians where the paper gives radians:
the elevator bias ``amplitude`` is in rad (paper Table 4: ``0.05 cos(0.01 t)`` rad), the
throttle bias in throttle fraction.

[choice] An SMC+PPC run is judged against its own envelopes (``gains.attitude``,
``gains.velocity``); an ``envelope`` given for it must equal them, otherwise it is an error (a
study that judges SMC+PPC against one envelope while the controller enforces another is a mistake
worth stopping). The baselines have no envelope of their own, so theirs is required.
"""

from __future__ import annotations

import difflib
import inspect
import math
import re
from dataclasses import MISSING, dataclass, field, fields, is_dataclass, replace
from pathlib import Path
from typing import Any, Callable, NamedTuple, get_args, get_type_hints

import yaml

from mfv_jsb.control import CONTROLLERS
from mfv_jsb.control.guidance import AltitudeGuidance
from mfv_jsb.control.ppc import PerformanceEnvelope
from mfv_jsb.disturbances import Disturbance
from mfv_jsb.faults import ActuatorFault, ActuatorLimits, Bias, FaultSet, paper_case
from mfv_jsb.model import SCALE_NAMES
from mfv_jsb.morphing import MorphingSchedule
from mfv_jsb.references import AltitudeProfile, SpeedReference
from mfv_jsb.simulate import RunSpec

__all__ = ["ScenarioError", "Study", "list_presets", "load_study", "parse_study", "read_yaml", "resolved",
           "PLANTS", "FAULT_CASES", "DEFAULT_PRESET"]


def _literal(cls: type, attr: str) -> tuple[str, ...]:
    """The values of a ``Literal[...]`` annotation: the dataclasses own the valid names."""
    return get_args(get_type_hints(cls)[attr])


PLANTS = _literal(RunSpec, "plant")
BREACH_RULES = _literal(RunSpec, "breach_rule")
#: The paper's Table 4 fault cases (``faults.paper_case``).
FAULT_CASES = (1, 2, 3, 4, 5)
#: The preset a run gets when it names none: Table 5's, defined for every controller.
DEFAULT_PRESET = "paper-scenario2"
_WHOLE = frozenset({"faults", "envelope"})  # run settings replaced whole, not merged
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*\Z")


# --------------------------------------------------------------------------- errors

class ScenarioError(Exception):
    """A bad study file, as one line: ``<file>: <field path>: <problem> (line N)``.

    Attributes
    ----------
    file, path, problem : str
    line : int or None
        1-based line in the file, when the YAML gives one.
    """

    def __init__(self, file: str, path: str, problem: str, line: int | None = None) -> None:
        self.file, self.path, self.line = str(file), path, line
        self.problem = " ".join(str(problem).split())
        where = f" (line {line})" if line else ""
        super().__init__(f"{self.file}: {path}: {self.problem}{where}")


class _Loc(NamedTuple):
    """Where a value was written: its field path and line (None when not from YAML)."""

    path: str
    line: int | None

    def child(self, key: Any) -> _Loc:
        return _Loc(f"{self.path}.{key}" if self.path else str(key), self.line)


_ROOT = _Loc("", None)


class _Invalid(Exception):
    """Internal: a problem at a location; ``parse_study`` adds the file name."""

    def __init__(self, loc: _Loc, problem: str) -> None:
        super().__init__(problem)
        self.loc, self.problem = loc, problem


# --------------------------------------------------------------------------- YAML with lines

class _Map(dict):
    """A mapping from the study, with the location of each key (``loc``)."""

    def __init__(self) -> None:
        super().__init__()
        self.loc: dict[Any, _Loc] = {}
        self.lines: dict[Any, int] = {}


class _List(list):
    """A list from the study, with the location of each item (``loc``)."""

    def __init__(self) -> None:
        super().__init__()
        self.loc: list[_Loc] = []
        self.lines: list[int] = []


class _Loader(yaml.SafeLoader):
    """SafeLoader recording the line of every key and item, rejecting duplicate keys,
    and reading ``1e-5`` as a number (YAML 1.1 wants ``1.0e-5``)."""


def _construct_map(loader: _Loader, node: yaml.MappingNode) -> _Map:
    explicit = {id(k) for k, _ in node.value}  # keys written here, not merged in by `<<`
    loader.flatten_mapping(node)
    out, seen = _Map(), set()
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        if id(key_node) in explicit:
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r}", key_node.start_mark)
            seen.add(key)
        out[key] = loader.construct_object(value_node, deep=True)
        out.lines[key] = key_node.start_mark.line + 1
    return out


def _construct_list(loader: _Loader, node: yaml.SequenceNode) -> _List:
    out = _List()
    for item in node.value:
        out.append(loader.construct_object(item, deep=True))
        out.lines.append(item.start_mark.line + 1)
    return out


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_map)
_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _construct_list)
_Loader.add_implicit_resolver("tag:yaml.org,2002:float",
                              re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
                              list("-+0123456789"))


def _tree(obj: Any, loc: _Loc) -> Any:
    """Plain or loaded data -> ``_Map`` / ``_List`` with the path and line of every value."""
    if isinstance(obj, dict):
        out = _Map()
        lines = getattr(obj, "lines", {})
        for key, value in obj.items():
            here = _Loc(loc.child(key).path, lines.get(key, loc.line))
            out[key], out.loc[key] = _tree(value, here), here
        return out
    if isinstance(obj, list):
        out = _List()
        lines = getattr(obj, "lines", [])
        for i, value in enumerate(obj):
            here = _Loc(f"{loc.path}[{i}]", lines[i] if i < len(lines) else loc.line)
            out.append(_tree(value, here))
            out.loc.append(here)
        return out
    return obj


def _merge(base: _Map, over: _Map, whole: frozenset[str] = frozenset()) -> _Map:
    """``over`` on top of ``base``, mappings merged key by key except the keys in ``whole``."""
    out = _Map()
    for key, value in base.items():
        out[key], out.loc[key] = value, base.loc[key]
    for key, value in over.items():
        if key not in whole and isinstance(value, _Map) and isinstance(out.get(key), _Map):
            value = _merge(out[key], value)
        out[key], out.loc[key] = value, over.loc[key]
    return out


# --------------------------------------------------------------------------- converters

def _describe(value: Any) -> str:
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()} (YAML reads yes/no/on/off/true/false as booleans)"
    if isinstance(value, str):
        return f"the string {value!r}"
    if isinstance(value, (int, float)):
        return f"the number {value!r}"
    if isinstance(value, (list, dict)):
        return "a list" if isinstance(value, list) else "a mapping"
    return type(value).__name__


def _suggest(word: Any, valid: Any) -> str:
    valid = [str(v) for v in valid]
    close = difflib.get_close_matches(str(word), valid, n=1, cutoff=0.6)
    hint = f"; did you mean {close[0]!r}?" if close else ";"
    return f"{hint} valid: {', '.join(valid)}"


def _as_map(value: Any, loc: _Loc) -> _Map:
    if not isinstance(value, _Map):
        raise _Invalid(loc, f"expected a mapping, got {_describe(value)}")
    return value


#: A range check: (predicate, what it requires).
Check = tuple[Callable[[float], bool], str]
POSITIVE: Check = (lambda x: x > 0.0, "must be > 0")
NON_NEGATIVE: Check = (lambda x: x >= 0.0, "must be >= 0")
UNIT_INTERVAL: Check = (lambda x: 0.0 <= x <= 1.0, "must be in [0, 1]")
AT_LEAST_ONE: Check = (lambda x: x >= 1, "must be >= 1")


def _degrees(rad: float) -> float:
    """The shortest decimal number of degrees that converts back to exactly ``rad``."""
    deg = math.degrees(rad)
    for digits in range(16):
        if math.radians(round(deg, digits)) == rad:
            return round(deg, digits)
    return deg


class _Conv:
    """Reads one YAML value (``read(value, loc, default)``) and writes it back (``dump``)."""

    def read(self, value: Any, loc: _Loc, default: Any) -> Any:
        raise NotImplementedError

    def dump(self, value: Any) -> Any:
        return value


@dataclass(frozen=True)
class Number(_Conv):
    """A real number; ``inf`` allows ``.inf`` (= never), ``optional`` allows null, ``deg`` converts to rad."""

    check: Check | None = None
    inf: bool = False
    optional: bool = False
    deg: bool = False

    def read(self, value: Any, loc: _Loc, default: Any) -> Any:
        if value is None and self.optional:
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise _Invalid(loc, f"expected a number, got {_describe(value)}")
        x = float(value)
        if math.isnan(x) or (math.isinf(x) and not self.inf):
            raise _Invalid(loc, f"must be a finite number, got {value!r}")
        if self.check and not self.check[0](x):
            raise _Invalid(loc, f"{self.check[1]}, got {value!r}")
        return math.radians(x) if self.deg else x

    def dump(self, value: Any) -> Any:
        return _degrees(value) if self.deg and value is not None else value


@dataclass(frozen=True)
class Integer(_Conv):
    """An integer (not a boolean), with an optional check."""

    check: Check | None = None

    def read(self, value: Any, loc: _Loc, default: Any) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _Invalid(loc, f"expected an integer, got {_describe(value)}")
        if self.check and not self.check[0](value):
            raise _Invalid(loc, f"{self.check[1]}, got {value!r}")
        return value


@dataclass(frozen=True)
class Text(_Conv):
    """A string; ``name=True`` asks for a folder-safe name."""

    name: bool = False

    def read(self, value: Any, loc: _Loc, default: Any) -> str:
        if not isinstance(value, str):
            raise _Invalid(loc, f"expected a string, got {_describe(value)}")
        if self.name and not _NAME.match(value):
            raise _Invalid(loc, f"must be a name of letters, digits, '.', '_' and '-' "
                                f"(it names an output folder), got {value!r}")
        return value


@dataclass(frozen=True)
class Choice(_Conv):
    """One of a fixed set of names; ``what`` names the set in messages, ``where`` follows the value."""

    options: tuple[Any, ...]
    what: str
    where: str = ""

    def read(self, value: Any, loc: _Loc, default: Any) -> Any:
        if isinstance(value, bool) or not isinstance(value, (str, int)):
            raise _Invalid(loc, f"expected a {self.what}, got {_describe(value)}{_suggest('', self.options)}")
        if value not in self.options:
            raise _Invalid(loc, f"unknown {self.what} {value!r}{self.where}{_suggest(value, self.options)}")
        return value


class _Located(NamedTuple):
    value: Any
    loc: _Loc


class Raw(_Conv):
    """The value and its location, checked later (its schema depends on other fields)."""

    def read(self, value: Any, loc: _Loc, default: Any) -> _Located:
        return _Located(value, loc)


REQUIRED = object()
_FROM_BUILD = object()


class F(NamedTuple):
    """One key of a section: its converter, the attribute it fills, and its default
    (default: the built class's own default; ``REQUIRED`` when it has none)."""

    conv: _Conv
    attr: str | None = None
    default: Any = _FROM_BUILD


class Rule(NamedTuple):
    """A check across a section's values (by YAML key, SI units), reported at ``key``."""

    key: str
    ok: Callable[[dict[str, Any]], bool]
    problem: str


@dataclass(frozen=True)
class Section:
    """A YAML mapping read into ``build(**attributes)``."""

    build: Callable[..., Any]
    fields: dict[str, F]
    rules: tuple[Rule, ...] = ()
    hint: str = ""


def _build_default(build: Callable[..., Any], attr: str) -> Any:
    if is_dataclass(build):
        for f in fields(build):
            if f.name == attr:
                if f.default is not MISSING:
                    return f.default
                return f.default_factory() if f.default_factory is not MISSING else REQUIRED
        return REQUIRED
    param = inspect.signature(build).parameters.get(attr)
    return REQUIRED if param is None or param.default is inspect.Parameter.empty else param.default


def _read(section: Section, value: Any, loc: _Loc, base: Any = None) -> Any:
    """Read mapping ``value`` at ``loc`` into ``section.build``; missing keys take ``base``'s
    attributes when given, else the section's defaults."""
    node = _as_map(value, loc)
    for key in node:
        if key not in section.fields:
            hint = f" ({section.hint})" if section.hint else ""
            raise _Invalid(node.loc[key], f"unknown key{_suggest(key, section.fields)}{hint}")
    values: dict[str, Any] = {}
    for key, f in section.fields.items():
        attr = f.attr or key
        if base is not None:
            default = getattr(base, attr)
        else:
            default = _build_default(section.build, attr) if f.default is _FROM_BUILD else f.default
        if key in node:
            values[key] = f.conv.read(node[key], node.loc[key], default)
        elif default is REQUIRED:
            raise _Invalid(loc.child(key), "required field missing")
        else:
            values[key] = default
    for rule in section.rules:
        if not rule.ok(values):
            raise _Invalid(node.loc.get(rule.key, loc.child(rule.key)), rule.problem)
    try:
        return section.build(**{f.attr or key: values[key] for key, f in section.fields.items()})
    except ValueError as exc:
        raise _Invalid(loc, str(exc)) from None


def _dump(section: Section, obj: Any) -> dict[str, Any]:
    """The YAML form of ``obj`` (the inverse of ``_read``)."""
    return {key: f.conv.dump(getattr(obj, f.attr or key)) for key, f in section.fields.items()}


@dataclass(frozen=True)
class Sub(_Conv):
    """A nested section; ``inherit``: keys it omits keep the default object's values
    (gains over a preset); ``optional``: null gives None."""

    section: Section
    inherit: bool = False
    optional: bool = False

    def read(self, value: Any, loc: _Loc, default: Any) -> Any:
        if value is None and self.optional:
            return None
        return _read(self.section, value, loc, default if self.inherit else None)

    def dump(self, value: Any) -> Any:
        return None if value is None else _dump(self.section, value)


# --------------------------------------------------------------------------- the schema

class _Envelopes(NamedTuple):
    attitude: PerformanceEnvelope
    velocity: PerformanceEnvelope


class _References(NamedTuple):
    speed: SpeedReference = SpeedReference()
    altitude: AltitudeProfile = AltitudeProfile()


_RS = {f.name: f.default for f in fields(RunSpec) if f.default is not MISSING}


class _Time(NamedTuple):
    duration_s: float = _RS["duration_s"]
    dt_plant_s: float = _RS["dt_plant_s"]
    dt_control_s: float = _RS["dt_control_s"]


class _SpeedLimits(NamedTuple):
    V_min: float = _RS["V_min"]
    V_max: float = _RS["V_max"]


class _Initial(NamedTuple):
    dV: float = _RS["V0_offset"]
    dh: float = _RS["h0_offset"]


def _scales(**factors: float) -> tuple[tuple[str, float], ...]:
    """Plant uncertainty factors as RunSpec.plant_scales pairs (RunSpec makes them canonical)."""
    return tuple(factors.items())


def _envelope(unit: str) -> Section:
    """Envelope section; the attitude one has its mu in degrees (``unit="_deg"``)."""
    mu0, mu_inf = f"mu0{unit}", f"mu_inf{unit}"
    return Section(PerformanceEnvelope, {
        mu0: F(Number(POSITIVE), "mu0"), mu_inf: F(Number(POSITIVE), "mu_inf"),
        "kappa": F(Number(POSITIVE)), "delta_lo": F(Number(POSITIVE)), "delta_hi": F(Number(POSITIVE)),
    }, rules=(Rule(mu_inf, lambda v: v[mu_inf] < v[mu0], f"must be < {mu0}"),))


_ATTITUDE, _VELOCITY = _envelope("_deg"), _envelope("")
_ENVELOPES = Section(_Envelopes, {"attitude": F(Sub(_ATTITUDE)), "velocity": F(Sub(_VELOCITY))})
_GUIDANCE = Section(AltitudeGuidance, {
    "k_p": F(Number(NON_NEGATIVE)), "k_i": F(Number(NON_NEGATIVE)),
    "theta_e_deg": F(Number(deg=True), "theta_e"), "wn": F(Number(POSITIVE)),
    "zeta": F(Number(POSITIVE)), "integral_limit": F(Number(POSITIVE)),
})
_NESTED_GAINS = {"guidance": _GUIDANCE, "attitude": _ATTITUDE, "velocity": _VELOCITY}


def _gains(cls: type) -> Section:
    """Gains section of a controller's parameter class: every scalar field is a gain > 0."""
    return Section(cls, {f.name: F(Sub(_NESTED_GAINS[f.name], inherit=True) if f.name in _NESTED_GAINS
                                   else Number(POSITIVE)) for f in fields(cls)})


_GAINS = {name: _gains(type(next(iter(presets.values()))))
          for name, (_, presets) in CONTROLLERS.items()}

_BIAS = Section(Bias, {
    "shape": F(Choice(_literal(Bias, "shape"), "bias shape")),
    "amplitude": F(Number()),  # rad (elevator) or throttle fraction
    "omega_rad_s": F(Number()), "phase_rad": F(Number()),
})
_WHEN = Number(NON_NEGATIVE, inf=True)  # an onset or schedule time [s]; .inf = never
_ACTUATOR = Section(ActuatorFault, {
    "lambda": F(Number(UNIT_INTERVAL), "lambda_"), "t_loe_s": F(_WHEN, "t_loe"),
    "bias": F(Sub(_BIAS, optional=True)), "t_bias_s": F(_WHEN, "t_bias"),
})
_FAULTS = Section(FaultSet, {"elevator": F(Sub(_ACTUATOR)), "throttle": F(Sub(_ACTUATOR))},
                  hint="or give case: 1-5, the paper's Table 4")
_FAULT_CASE = Section(paper_case, {
    "case": F(Choice(FAULT_CASES, "fault case"), "n"), "t_loe_s": F(_WHEN, "t_loe"),
    "t_bias_s": F(_WHEN, "t_bias"),
}, hint="with case: N only t_loe_s and t_bias_s may be given")


class Faults(_Conv):
    """``{case: N, t_loe_s, t_bias_s}`` (Table 4) or explicit ``{elevator, throttle}``."""

    def read(self, value: Any, loc: _Loc, default: Any) -> FaultSet:
        return _read(_FAULT_CASE if "case" in _as_map(value, loc) else _FAULTS, value, loc)

    def dump(self, value: FaultSet) -> dict[str, Any]:
        return _dump(_FAULTS, value)


_LIMITS = Section(ActuatorLimits, {
    "de_min_deg": F(Number(deg=True), "de_min_rad"), "de_max_deg": F(Number(deg=True), "de_max_rad"),
    "throttle_min": F(Number()), "throttle_max": F(Number()),
}, rules=(Rule("de_max_deg", lambda v: v["de_min_deg"] < v["de_max_deg"], "must be > de_min_deg"),
          Rule("throttle_max", lambda v: v["throttle_min"] < v["throttle_max"], "must be > throttle_min")))
_DISTURBANCE = Section(Disturbance, {
    "kind": F(Choice(_literal(Disturbance, "kind"), "disturbance kind")),
    "scale": F(Number(NON_NEGATIVE)),
    "d1_amplitude": F(Number()), "d1_decay_per_s": F(Number(NON_NEGATIVE)), "d1_omega_rad_s": F(Number()),
    "d2_amplitude": F(Number()), "d2_decay_per_s": F(Number(NON_NEGATIVE)), "d2_omega_rad_s": F(Number()),
})
_MORPHING = Section(MorphingSchedule, {
    "kind": F(Choice(_literal(MorphingSchedule, "kind"), "morphing kind")),
    "t_start_s": F(Number(), "t_start"), "t_end_s": F(Number(), "t_end"),
    "xi_start": F(Number(UNIT_INTERVAL, optional=True)), "xi_end": F(Number(UNIT_INTERVAL, optional=True)),
}, rules=(Rule("t_end_s", lambda v: v["kind"] == "hold" or v["t_end_s"] > v["t_start_s"],
               "must be > t_start_s for a ramp"),))
_REFERENCES = Section(_References, {
    "speed": F(Sub(Section(SpeedReference, {
        "V0": F(Number(POSITIVE)), "dV": F(Number()),
        "t_start_s": F(_WHEN, "t_start"), "t_end_s": F(_WHEN, "t_end")}))),
    "altitude": F(Sub(Section(AltitudeProfile, {
        "h0": F(Number()), "t_climb_start_s": F(_WHEN, "t_climb_start"),
        "t_climb_end_s": F(_WHEN, "t_climb_end"), "climb_rate": F(Number())}))),
})


def _is_multiple(v: dict[str, float]) -> bool:
    ratio = v["dt_control_s"] / v["dt_plant_s"]
    return round(ratio) >= 1 and abs(ratio - round(ratio)) <= 1e-9


_TIME = Section(_Time, {
    "duration_s": F(Number(POSITIVE)), "dt_plant_s": F(Number(POSITIVE)), "dt_control_s": F(Number(POSITIVE)),
}, rules=(Rule("dt_control_s", _is_multiple, "must be an integer multiple of dt_plant_s"),
          Rule("duration_s", lambda v: v["duration_s"] >= v["dt_control_s"], "must be >= dt_control_s")))
_SPEED_LIMITS = Section(_SpeedLimits, {"V_min": F(Number(POSITIVE)), "V_max": F(Number(POSITIVE))},
                        rules=(Rule("V_max", lambda v: v["V_min"] < v["V_max"], "must be > V_min"),))

_UNCERTAINTY = Section(_scales, {name: F(Number(POSITIVE), default=1.0) for name in SCALE_NAMES},
                       hint="multiplicative factors on the plant's aerodynamic terms")
_INITIAL = Section(_Initial, {"dV": F(Number()), "dh": F(Number())},
                   hint="start offsets from the references' initial speed [m/s] and altitude [m]")

_RUN = Section(dict, {
    "name": F(Text(name=True), default=REQUIRED),
    "plant": F(Choice(PLANTS, "plant"), default="jsbsim"),
    "controller": F(Choice(tuple(CONTROLLERS), "controller"), default=REQUIRED),
    "preset": F(Raw(), default=None),
    "gains": F(Raw(), default=None),
    "envelope": F(Raw(), default=None),
    "faults": F(Faults(), default=FaultSet()),
    "limits": F(Sub(_LIMITS), default=ActuatorLimits()),
    "disturbance": F(Sub(_DISTURBANCE), default=Disturbance()),
    "morphing": F(Sub(_MORPHING), default=MorphingSchedule()),
    "references": F(Sub(_REFERENCES), default=_References()),
    "time": F(Sub(_TIME), default=_Time()),
    "breach_rule": F(Choice(BREACH_RULES, "breach rule"), default=_RS["breach_rule"]),
    "log_every": F(Integer(AT_LEAST_ONE), default=_RS["log_every"]),
    "speed_limits": F(Sub(_SPEED_LIMITS), default=_SpeedLimits()),
    "uncertainty": F(Sub(_UNCERTAINTY), default=()),
    "initial": F(Sub(_INITIAL), default=_Initial()),
})


class Info(NamedTuple):
    """The name (a folder-safe output folder name) and description of a study or campaign."""

    name: str
    description: str = ""


#: The ``study:`` / ``campaign:`` header mapping.
INFO = Sub(Section(Info, {"name": F(Text(name=True)), "description": F(Text())}))

_TOP = Section(dict, {
    "study": F(INFO, default=REQUIRED),
    "seed": F(Integer(NON_NEGATIVE), default=0),
    "defaults": F(Raw(), default=None),
    "runs": F(Raw(), default=REQUIRED),
})


# --------------------------------------------------------------------------- runs and studies

@dataclass(frozen=True)
class Study:
    """A validated study: shared name and seed, and the runs it flies.

    Parameters
    ----------
    name : str
        Study name (the output folder).
    description : str
    runs : tuple of RunSpec
        Non-empty, unique names.
    seed : int
        Seed of anything random in the study (>= 0).
    source : Path or None
        The file it was loaded from (not compared: a study equals its resolved copy).
    """

    name: str
    description: str
    runs: tuple[RunSpec, ...]
    seed: int = 0
    source: Path | None = field(default=None, compare=False)


def _located(raw: _Located | None, fallback: _Loc) -> tuple[Any, _Loc]:
    return (None, fallback) if raw is None else raw


def _run(node: _Map, loc: _Loc) -> RunSpec:
    """One run's merged settings -> RunSpec (controller-dependent parts checked here)."""
    s = _read(_RUN, node, loc)
    controller = s["controller"]
    presets = CONTROLLERS[controller][1]
    preset, preset_loc = _located(s["preset"], loc.child("preset"))
    preset = DEFAULT_PRESET if preset is None else preset
    known = Choice(tuple(presets), "preset", f" for controller {controller!r}")
    params = presets[known.read(preset, preset_loc, None)]
    gains, gains_loc = _located(s["gains"], loc)
    if gains is not None:
        params = _read(_GAINS[controller], gains, gains_loc, base=params)
    own = _Envelopes(params.attitude, params.velocity) if controller == "smc_ppc" else None
    envelope, env_loc = _located(s["envelope"], loc.child("envelope"))
    if envelope is None:
        if own is None:
            raise _Invalid(env_loc, f"required for controller {controller!r}: an SMC+PPC preset name "
                                    f"({', '.join(CONTROLLERS['smc_ppc'][1])}) or {{attitude, velocity}}")
        envelopes = own
    else:
        envelopes = _read_envelope(envelope, env_loc)
        if own is not None and envelopes != own:
            raise _Invalid(env_loc, "differs from the smc_ppc controller's own envelopes, which are the "
                                    "ones it is judged by; change them with gains.attitude / gains.velocity")
    refs, time, vlim = s["references"], s["time"], s["speed_limits"]
    return RunSpec(
        name=s["name"], plant=s["plant"], controller=controller, params=params, envelopes=envelopes,
        faults=s["faults"], limits=s["limits"], disturbance=s["disturbance"], morphing=s["morphing"],
        speed=refs.speed, altitude=refs.altitude, duration_s=time.duration_s,
        dt_plant_s=time.dt_plant_s, dt_control_s=time.dt_control_s, breach_rule=s["breach_rule"],
        log_every=s["log_every"], V_min=vlim.V_min, V_max=vlim.V_max,
        plant_scales=s["uncertainty"], V0_offset=s["initial"].dV, h0_offset=s["initial"].dh)


def _read_envelope(value: Any, loc: _Loc) -> _Envelopes:
    """``envelope``: an SMC+PPC preset name (its envelopes) or explicit ``{attitude, velocity}``."""
    if isinstance(value, str):
        presets = CONTROLLERS["smc_ppc"][1]
        known = Choice(tuple(presets), "envelope preset", " (the envelopes of an smc_ppc preset)")
        p = presets[known.read(value, loc, None)]
        return _Envelopes(p.attitude, p.velocity)
    return _read(_ENVELOPES, value, loc)


def _study(root: Any, plant_override: str | None) -> Study:
    if root is None:
        raise _Invalid(_ROOT, "the file is empty; expected a mapping with keys " + ", ".join(_TOP.fields))
    top = _read(_TOP, root, _ROOT)
    runs, runs_loc = top["runs"]
    if not isinstance(runs, _List) or not runs:
        got = "an empty list" if isinstance(runs, _List) else _describe(runs)
        raise _Invalid(runs_loc, f"expected a non-empty list of runs, got {got}")
    defaults, defaults_loc = _located(top["defaults"], _ROOT.child("defaults"))
    defaults = _Map() if defaults is None else _as_map(defaults, defaults_loc)
    if "name" in defaults:
        raise _Invalid(defaults.loc["name"], "a run name cannot be a default; give each run its own")
    specs: list[RunSpec] = []
    first: dict[str, int] = {}
    for i, item in enumerate(runs):
        node = _as_map(item, runs.loc[i])
        spec = _run(_merge(defaults, node, _WHOLE), runs.loc[i])
        if spec.name in first:
            raise _Invalid(node.loc.get("name", runs.loc[i]),
                           f"duplicate run name {spec.name!r} (also runs[{first[spec.name]}].name)")
        first[spec.name] = i
        specs.append(spec if plant_override is None else replace(spec, plant=plant_override))
    info = top["study"]
    return Study(info.name, info.description, tuple(specs), top["seed"])


def parse_study(data: Any, source: str = "<data>", plant_override: str | None = None) -> Study:
    """Validate an already-parsed study mapping.

    Parameters
    ----------
    data : dict
        The study as plain data (as ``yaml.safe_load`` gives, or :func:`resolved` returns).
    source : str
        Name of the origin, used as the file in error messages.
    plant_override : {"jsbsim", "reduced"} or None
        Replaces every run's plant.

    Returns
    -------
    Study
        With ``source=None``.

    Raises
    ------
    ScenarioError
        Any unknown key, wrong type, out-of-range or inconsistent value, naming the field.
    """
    try:
        if plant_override is not None:
            Choice(PLANTS, "plant").read(plant_override, _Loc("plant override", None), None)
        return _study(_tree(data, _ROOT), plant_override)
    except _Invalid as exc:
        raise ScenarioError(source, exc.loc.path or "(top level)", exc.problem, exc.loc.line) from None


def load_study(path: str | Path, plant_override: str | None = None) -> Study:
    """Read and validate a study file.

    Parameters
    ----------
    path : str or Path
        The YAML file.
    plant_override : {"jsbsim", "reduced"} or None
        Replaces every run's plant.

    Returns
    -------
    Study
        With ``source`` = the path.

    Raises
    ------
    ScenarioError
        Missing or unreadable file, YAML syntax error, or any error of :func:`parse_study`;
        one line naming the file, the field and, where the YAML gives one, the line.
    """
    path = Path(path)
    return replace(parse_study(read_yaml(path), str(path), plant_override), source=path)


def read_yaml(path: str | Path) -> Any:
    """The data of a YAML file, with the line of every key and item (for error messages).

    Raises
    ------
    ScenarioError
        Missing or unreadable file, or a YAML syntax error (with its line).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(str(path), "(file)", "no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(str(path), "(file)", f"cannot read: {exc}") from None
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = " ".join(p for p in (exc.context, exc.problem) if p)
        raise ScenarioError(str(path), "(YAML syntax)", problem, mark.line + 1 if mark else None) from None
    except yaml.YAMLError as exc:
        raise ScenarioError(str(path), "(YAML syntax)", str(exc)) from None


def _dump_run(spec: RunSpec) -> dict[str, Any]:
    presets = CONTROLLERS[spec.controller][1]
    preset = next((n for n, p in presets.items() if p == spec.params),
                  DEFAULT_PRESET if DEFAULT_PRESET in presets else next(iter(presets)))
    f = _RUN.fields
    return {
        "name": spec.name, "plant": spec.plant, "controller": spec.controller, "preset": preset,
        "gains": _dump(_GAINS[spec.controller], spec.params),
        "envelope": _dump(_ENVELOPES, _Envelopes(*spec.envelopes)),
        **{key: f[key].conv.dump(getattr(spec, key))
           for key in ("faults", "limits", "disturbance", "morphing")},
        "references": _dump(_REFERENCES, _References(spec.speed, spec.altitude)),
        "time": _dump(_TIME, _Time(spec.duration_s, spec.dt_plant_s, spec.dt_control_s)),
        "breach_rule": spec.breach_rule, "log_every": spec.log_every,
        "speed_limits": _dump(_SPEED_LIMITS, _SpeedLimits(spec.V_min, spec.V_max)),
        "uncertainty": {name: float(spec.scales.get(name, 1.0)) for name in SCALE_NAMES},
        "initial": _dump(_INITIAL, _Initial(spec.V0_offset, spec.h0_offset)),
    }


def resolved(study: Study) -> dict[str, Any]:
    """The fully resolved study: every run with every field filled in, as plain YAML data.

    ``parse_study(resolved(study))`` equals ``study``. Fault cases appear in their explicit
    form; ``preset`` names the preset the gains equal (else the default preset, the gains
    being complete either way).

    Parameters
    ----------
    study : Study

    Returns
    -------
    dict
        ``{"study": {...}, "seed": int, "runs": [...]}``, for ``yaml.safe_dump(sort_keys=False)``.
    """
    return {"study": {"name": study.name, "description": study.description}, "seed": study.seed,
            "runs": [_dump_run(spec) for spec in study.runs]}


def list_presets() -> dict[str, list[str]]:
    """Preset names per controller, for ``mfv-jsb list``.

    Returns
    -------
    dict
        ``{controller: [preset, ...]}``; the smc_ppc presets double as ``envelope`` presets.
    """
    return {name: sorted(presets) for name, (_, presets) in CONTROLLERS.items()}
