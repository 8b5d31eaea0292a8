"""Scenario YAML -> validated frozen dataclasses (one file = one study).

A study file has four top-level keys::

    study:    {name, description}          # name: an output folder name
    seed:     0                            # int >= 0
    defaults: {...run settings...}         # shared by every run (optional)
    runs:     [{name, ...run settings...}] # non-empty; each overrides any default

A run's settings are merged over ``defaults`` key by key (recursively for mappings), except
``faults`` and ``envelope``, which have alternative forms and are replaced whole. See
``scenarios/example.yaml`` for every field with its unit and default.

The schema is a table of :class:`mfv_jsb.studies.schema.Section` s (the machinery lives in
:mod:`mfv_jsb.studies.schema`, shared with the campaign files): each lists its keys with a converter
that reads, checks and converts one YAML value (and writes it back for :func:`resolved`), the
dataclass attribute it fills, and its default. Defaults come from the dataclasses themselves
(or the controller preset, for ``gains``), so this module restates none of them.

Errors are :class:`ScenarioError`, one line: ``<file>: <field path>: <problem> (line N)``.
The line is that of the offending key (or list item) in the file the value was written in; a
value inherited from ``defaults`` is reported at its ``defaults.`` path.

[choice] Elevator quantities are in degrees where a person writes them (``de_min_deg``,
``theta_e_deg``, the attitude envelope ``mu0_deg``) and in radians where the paper gives radians:
the elevator bias ``amplitude`` is in rad (paper Table 4: ``0.05 cos(0.01 t)`` rad), the
throttle bias in throttle fraction.

[choice] A run of a PPC law (SMC+PPC, the fault-tolerant SMC+PPC: any controller whose
parameters carry ``attitude`` and ``velocity`` envelopes) is judged against its own envelopes
(``gains.attitude``, ``gains.velocity``); an ``envelope`` given for it must equal them, otherwise
it is an error (a study that judges a law against one envelope while it enforces another is a
mistake worth stopping). The baselines have no envelope of their own, so theirs is required.
"""

from __future__ import annotations

import math
from functools import lru_cache
from dataclasses import MISSING, dataclass, field, fields, replace
from pathlib import Path
from typing import Any, NamedTuple, get_args, get_type_hints


from mfv_jsb.control.interface import Controller
from mfv_jsb.control.registry import registered, resolve
from mfv_jsb.control.guidance import AltitudeGuidance
from mfv_jsb.control.ppc import PerformanceEnvelope
from mfv_jsb.mission.disturbances import Disturbance
from mfv_jsb.mission.faults import SURFACE_RANGE, ActuatorFault, ActuatorLimits, Bias, FaultSet, paper_case
from mfv_jsb.vehicle.atmosphere import MAX_ALTITUDE_M, altitude_problem
from mfv_jsb.vehicle.model import SCALE_NAMES
from mfv_jsb.mission.morphing import MorphingSchedule
from mfv_jsb.mission.morph_faults import MorphingFault
from mfv_jsb.control import lateral as lateral_law
from mfv_jsb.mission.references import AltitudeProfile, SpeedReference
from mfv_jsb.realism import config as realism
from mfv_jsb.studies.schema import (AT_LEAST_ONE, NON_NEGATIVE, POSITIVE, REQUIRED, ROOT, UNIT_INTERVAL,
                            Boolean, Choice, Conv, F, Integer, Invalid, Loc, Located, Number, Raw, Rule,
                            ScenarioError, Section, Sub, Text, YamlList, YamlMap, as_map, describe,
                            dump_section, merge, read_section, read_yaml, tree)
from mfv_jsb.loop.simulate import RunSpec, controller_of
from mfv_jsb.vehicle.paths import is_file

__all__ = ["ScenarioError", "Study", "dump_gains", "list_presets", "load_preset_file", "load_study",
           "parse_study", "preset_params", "read_yaml", "resolved", "with_duration", "PLANTS", "FAULT_CASES",
           "DEFAULT_PRESET", "PRESET_FILE_SUFFIXES", "MAX_STEPS", "MAX_PLANT_STEPS",
           "MAX_STUDY_PLANT_STEPS", "RESERVED_NAMES", "check_work", "plant_steps"]


def _literal(cls: type, attr: str) -> tuple[str, ...]:
    """The values of a ``Literal[...]`` annotation: the dataclasses own the valid names."""
    return get_args(get_type_hints(cls)[attr])


PLANTS = _literal(RunSpec, "plant")
BREACH_RULES = _literal(RunSpec, "breach_rule")
#: The paper's Table 4 fault cases (``faults.paper_case``).
FAULT_CASES = (1, 2, 3, 4, 5)
#: The preset a run gets when it names none: Table 5's, defined for every controller.
DEFAULT_PRESET = "paper-scenario2"
#: A ``preset`` ending so is a preset file (e.g. ``mfv-jsb tune``'s tuned.yaml), relative to the scenario file.
PRESET_FILE_SUFFIXES = (".yaml", ".yml")
_WHOLE = frozenset({"faults", "envelope"})  # run settings replaced whole, not merged
#: Names a run cannot have: the study's own files beside the run folders (summary, figures,
#: the completion record and the lock file).
RESERVED_NAMES = frozenset({"summary.md", "summary.json", "figures", "complete.json", ".lock"})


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
_ENVELOPES = Section(_Envelopes, {"attitude": F(Sub(_ATTITUDE), doc="envelope of e1 [deg]"),
                                  "velocity": F(Sub(_VELOCITY), doc="envelope of e2 [m/s]")})
_GUIDANCE = Section(AltitudeGuidance, {
    "k_p": F(Number(NON_NEGATIVE)), "k_i": F(Number(NON_NEGATIVE)),
    "theta_e_deg": F(Number(deg=True), "theta_e"), "wn": F(Number(POSITIVE)),
    "zeta": F(Number(POSITIVE)), "integral_limit": F(Number(POSITIVE)),
})
_NESTED_GAINS = {"guidance": _GUIDANCE, "attitude": _ATTITUDE, "velocity": _VELOCITY}


@lru_cache(maxsize=None)
def _gains(cls: type) -> Section:
    """Gains section of a controller's parameter class: every scalar field is a gain > 0, or
    >= 0 where its default is 0 (an optional term that 0 switches off)."""
    return Section(cls, {f.name: F(Sub(_NESTED_GAINS[f.name], inherit=True) if f.name in _NESTED_GAINS
                                   else Number(NON_NEGATIVE if f.default == 0.0 else POSITIVE))
                         for f in fields(cls)})


def read_controller(value: Any, loc: Loc, folder: str | None) -> tuple[str, type[Controller], tuple[str, ...]]:
    """(name, declaration, search path) of a ``controller`` field at ``loc``: a registered name,
    an import path ``module:Class`` or a file ``path.py:Class`` relative to ``folder`` (made
    absolute), resolved by :func:`mfv_jsb.control.registry.resolve` (this runs that code).

    Raises
    ------
    Invalid
        One line: an unknown name, or why the controller does not resolve.
    """
    if isinstance(value, str) and ":" in value:
        path = (folder,) if folder else ()
        module, _, attr = value.rpartition(":")
        if module.endswith(".py"):   # [choice] made absolute, so a resolved copy finds it too
            try:
                value = f"{Path(folder or '.', module).resolve()}:{attr}"
            except (OSError, ValueError):   # not a usable path: the registry says why
                pass
        try:
            return value, resolve(value, path), path
        except KeyError as exc:
            raise Invalid(loc, exc.args[0]) from None
    name = Choice(tuple(registered()), "controller").read(value, loc, None)
    return name, registered()[name], ()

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
_FAULTS = Section(FaultSet, {"elevator": F(Sub(_ACTUATOR), doc="elevator fault (bias in rad)"),
                             "throttle": F(Sub(_ACTUATOR), doc="throttle fault (bias in throttle fraction)")},
                  hint="or give case: 1-5, the paper's Table 4")
_FAULT_CASE = Section(paper_case, {
    "case": F(Choice(FAULT_CASES, "fault case"), "n", doc="the paper's Table 4 fault case"),
    "t_loe_s": F(_WHEN, "t_loe", doc="loss-of-effectiveness onset; .inf = never [s]"),
    "t_bias_s": F(_WHEN, "t_bias", doc="bias onset; .inf = never [s]"),
}, hint="with case: N only t_loe_s and t_bias_s may be given")


class Faults(Conv):
    """``{case: N, t_loe_s, t_bias_s}`` (Table 4) or explicit ``{elevator, throttle}``."""

    def read(self, value: Any, loc: Loc, default: Any) -> FaultSet:
        return read_section(_FAULT_CASE if "case" in as_map(value, loc) else _FAULTS, value, loc)

    def dump(self, value: FaultSet) -> dict[str, Any]:
        return dump_section(_FAULTS, value)


_LIMITS = Section(ActuatorLimits, {
    "de_min_deg": F(Number(SURFACE_RANGE, deg=True), "de_min_rad"),
    "de_max_deg": F(Number(SURFACE_RANGE, deg=True), "de_max_rad"),
    "throttle_min": F(Number(UNIT_INTERVAL), doc="throttle lower limit [-]"),
    "throttle_max": F(Number(UNIT_INTERVAL), doc="throttle upper limit [-]"),
}, rules=(Rule("de_max_deg", lambda v: v["de_min_deg"] < v["de_max_deg"], "must be > de_min_deg"),
          Rule("throttle_max", lambda v: v["throttle_min"] < v["throttle_max"], "must be > throttle_min")))
_DISTURBANCE = Section(Disturbance, {
    "kind": F(Choice(_literal(Disturbance, "kind"), "disturbance kind")),
    "scale": F(Number(NON_NEGATIVE)),
    "d1_amplitude": F(Number()), "d1_decay_per_s": F(Number(NON_NEGATIVE)), "d1_omega_rad_s": F(Number()),
    "d2_amplitude": F(Number()), "d2_decay_per_s": F(Number(NON_NEGATIVE)), "d2_omega_rad_s": F(Number()),
})
_MORPHING = Section(MorphingSchedule, {
    "kind": F(Choice(_literal(MorphingSchedule, "kind"), "morphing kind"), doc="the schedule's shape"),
    "t_start_s": F(Number(NON_NEGATIVE), "t_start"), "t_end_s": F(Number(NON_NEGATIVE), "t_end"),
    "xi_start": F(Number(UNIT_INTERVAL, optional=True)), "xi_end": F(Number(UNIT_INTERVAL, optional=True)),
}, rules=(Rule("t_end_s", lambda v: v["kind"] == "hold" or v["t_end_s"] > v["t_start_s"],
               "must be > t_start_s for a ramp"),))
_MORPHING_FAULT = Section(MorphingFault, {
    "side": F(Choice(_literal(MorphingFault, "side"), "side"), doc="the faulty wing half"),
    "kind": F(Choice(_literal(MorphingFault, "kind"), "morphing fault kind"),
              doc="stuck at its xi, slow (rate_ratio) or running away (rate_per_s to limit)"),
    "t_onset_s": F(_WHEN, "t_onset"),
    "rate_ratio": F(Number((lambda x: 0.0 < x < 1.0, "must be in (0, 1)"))),
    "rate_per_s": F(Number(POSITIVE)), "limit": F(Number(UNIT_INTERVAL)),
}, hint="one wing half's morphing actuator: side, kind (stuck | slow | runaway), t_onset_s, "
        "rate_ratio (slow), rate_per_s and limit (runaway)")
_LATERAL = Section(lateral_law.LateralParams, {
    "phi_cmd_deg": F(Number(deg=True), "phi_cmd", doc="bank command [deg]"),
    **{k: F(Number(NON_NEGATIVE), doc=doc) for k, doc in (
        ("k_phi", "bank-error gain to aileron [rad/rad]"), ("k_p", "roll-rate gain [s]"),
        ("k_i", "bank-error integral gain [1/s]"), ("k_r", "yaw-damper gain [s]"),
        ("k_beta", "sideslip gain [rad/rad]"), ("k_ib", "sideslip integral gain [1/s]"))},
    "da_max_deg": F(Number(POSITIVE, deg=True), "da_max", doc="aileron limit [deg]"),
    "dr_max_deg": F(Number(POSITIVE, deg=True), "dr_max", doc="rudder limit [deg]"),
}, hint="none, auto, or the lateral law's gains over its default")
#: ``lateral:`` when a run gives none: the law when the run is asymmetric, else nothing.
AUTO = "auto"


class LateralConv(Conv):
    """``none`` (ailerons and rudder at 0), ``auto`` (the default: the lateral law when the run
    is asymmetric, else none) or a mapping of the law's gains over :func:`lateral_law.default`."""

    def read(self, value: Any, loc: Loc, default: Any) -> Any:
        if value in ("none", AUTO):
            return None if value == "none" else AUTO
        if isinstance(value, str):
            raise Invalid(loc, f"expected none, auto or a mapping of gains, got {value!r}")
        return read_section(_LATERAL, value, loc, base=lateral_law.default())

    def dump(self, value: Any) -> Any:
        return "none" if value is None else dump_section(_LATERAL, value)


_REFERENCES = Section(_References, {
    "speed": F(doc="speed command V_d(t)", conv=Sub(Section(SpeedReference, {
        "V0": F(Number(POSITIVE)), "dV": F(Number()),
        "t_start_s": F(_WHEN, "t_start"), "t_end_s": F(_WHEN, "t_end")}))),
    "altitude": F(doc="altitude command h_d(t): hold, climb, hold", conv=Sub(Section(AltitudeProfile, {
        "h0": F(Number((lambda h: h <= MAX_ALTITUDE_M,
                        f"must be <= {MAX_ALTITUDE_M:.0f} m (the top of the standard-atmosphere table)",
                        {"maximum": MAX_ALTITUDE_M})),
                doc="initial altitude command [m]"),
        "t_climb_start_s": F(_WHEN, "t_climb_start", doc="climb start [s]"),
        "t_climb_end_s": F(_WHEN, "t_climb_end", doc="climb end [s]"),
        "climb_rate": F(Number(), doc="climb rate [m/s]")}))),
})


def _is_multiple(v: dict[str, float]) -> bool:
    ratio = v["dt_control_s"] / v["dt_plant_s"]
    return round(ratio) >= 1 and abs(ratio - round(ratio)) <= 1e-9


#: Most control steps a run may have (the log is held in memory: 5e6 x 24 columns ~ 1 GB).
MAX_STEPS = 5_000_000
#: Most plant steps a run may have (~1 min of JSBSim at ~3 us a step).
MAX_PLANT_STEPS = 20_000_000
#: Most plant steps of a whole study (all runs; for ``timestep``, all factors on both plants).
MAX_STUDY_PLANT_STEPS = 100_000_000


def _whole_steps(v: dict[str, float]) -> bool:
    n = v["duration_s"] / v["dt_control_s"]
    return abs(n - round(n)) <= 1e-9 * max(1.0, n)


_TIME = Section(_Time, {
    "duration_s": F(Number(POSITIVE), doc="run length, a whole number of control steps [s]"),
    "dt_plant_s": F(Number(POSITIVE), doc="plant integration step [s]"),
    "dt_control_s": F(Number(POSITIVE), doc="control step, an integer multiple of dt_plant_s [s]"),
}, rules=(Rule("dt_control_s", _is_multiple, "must be an integer multiple of dt_plant_s"),
          Rule("duration_s", lambda v: v["duration_s"] >= v["dt_control_s"], "must be >= dt_control_s"),
          Rule("duration_s", _whole_steps, "must be a whole number of control steps (dt_control_s)"),
          Rule("duration_s", lambda v: v["duration_s"] / v["dt_control_s"] <= MAX_STEPS,
               f"asks for more than {MAX_STEPS:,} control steps; use a larger dt_control_s"),
          Rule("dt_plant_s", lambda v: v["duration_s"] / v["dt_plant_s"] <= MAX_PLANT_STEPS,
               f"asks for more than {MAX_PLANT_STEPS:,} plant steps (duration_s / dt_plant_s); "
               "use a larger dt_plant_s")))
_SPEED_LIMITS = Section(_SpeedLimits, {"V_min": F(Number(POSITIVE), doc="lowest airspeed before the run stops [m/s]"),
                                       "V_max": F(Number(POSITIVE), doc="highest airspeed before the run stops [m/s]")},
                        rules=(Rule("V_max", lambda v: v["V_min"] < v["V_max"], "must be > V_min"),))

_UNCERTAINTY = Section(_scales, {name: F(Number(POSITIVE), default=1.0, doc=f"factor on the plant's {name} term [-]")
                                 for name in SCALE_NAMES},
                       hint="multiplicative factors on the plant's aerodynamic terms")
_INITIAL = Section(_Initial, {"dV": F(Number(), doc="initial speed minus the reference's [m/s]"),
                              "dh": F(Number(), doc="initial altitude minus the reference's [m]")},
                   hint="start offsets from the references' initial speed [m/s] and altitude [m]")

_R = realism.RANGES      # the documented ranges of the realism values (SI), checked as read


def _servo() -> Section:
    r = _R["Servo"]
    return Section(realism.Servo, {
        "time_constant_s": F(Number(r["time_constant_s"])),
        "rate_limit_deg_s": F(Number(r["rate_limit_rad_s"], deg=True), "rate_limit_rad_s"),
        "min_deg": F(Number(r["min_rad"], deg=True), "min_rad"), "max_deg": F(Number(r["max_rad"], deg=True), "max_rad")},
        rules=(Rule("max_deg", lambda v: v["min_deg"] < v["max_deg"], "must be > min_deg"),))


#: The YAML unit suffix of each sensor channel: angles and rates are written in degrees.
_SENSOR_UNITS = {"V": "", "alpha": "_deg", "theta": "_deg", "q": "_dps", "h": "", "de": "_deg", "throttle": ""}


def _sensor(channel: str) -> Section:
    """A sensor channel's section, its values checked against the channel's ranges."""
    unit, r = _SENSOR_UNITS[channel], realism.SENSOR_RANGES[channel]
    deg = bool(unit)
    return Section(realism.Sensor, {
        f"noise_std{unit}": F(Number(r["noise_std"], deg=deg), "noise_std"),
        f"bias{unit}": F(Number(r["bias"], deg=deg), "bias"), "time_constant_s": F(Number(r["time_constant_s"])),
        "delay_s": F(Number(r["delay_s"])), f"quantum{unit}": F(Number(r["quantum"], deg=deg), "quantum")})


_ON = F(Boolean())
_REALISM = Section(realism.Realism, {
    "profile": F(Choice(tuple(realism.PROFILES), "realism profile")),
    "actuators": F(Sub(Section(realism.Actuators, {
        "enabled": _ON, **{k: F(Sub(_servo(), inherit=True)) for k in ("elevator", "aileron", "rudder")}}),
        inherit=True)),
    "engine": F(Sub(Section(realism.Engine, {"enabled": _ON,
                                             "time_constant_s": F(Number(_R["Engine"]["time_constant_s"]))}),
                    inherit=True)),
    "sensors": F(Sub(Section(realism.Sensors, {
        "enabled": _ON, **{c: F(Sub(_sensor(c), inherit=True)) for c in realism.SENSOR_CHANNELS + realism.POSITION_CHANNELS},
        "gnss": F(Sub(Section(realism.Gnss, {"enabled": _ON, **{k: F(Number(r)) for k, r in _R["Gnss"].items()}}),
                      inherit=True))}),
        inherit=True)),
    "turbulence": F(Sub(Section(realism.Turbulence, {
        "enabled": _ON, "model": F(Choice(_literal(realism.Turbulence, "model"), "turbulence model")),
        "probability_of_exceedance": F(Number((lambda x: x in realism.POE_LEVELS, "must be one of "
                                               + ", ".join(f"{p:g}" for p in realism.POE_LEVELS)))),
        **{k: F(Number(_R["Turbulence"][k])) for k in ("wind20_mps", "scale")}}), inherit=True)),
    "gust": F(Sub(Section(realism.Gust, {
        "enabled": _ON, **{k: F(Number(_R["Gust"][k])) for k in ("amplitude_mps", "half_length_m", "t_start_s")},
        "axis": F(Choice(_literal(realism.Gust, "axis"), "gust axis"))}),
        inherit=True)),
    "mass": F(Sub(Section(realism.Mass, {"enabled": _ON, "panel_mass_kg": F(Number(_R["Mass"]["panel_mass_kg"]))}),
                  inherit=True)),
    "span": F(Sub(Section(realism.Span, {"enabled": _ON}), inherit=True)),
    "estimator": F(Sub(Section(realism.Estimator, {"enabled": _ON, **{k: F(Number(r)) for k, r in _R["Estimator"].items()}}),
                       inherit=True)),
}, hint="profile: ideal | realistic, then per-effect overrides",
    rules=(Rule("sensors", lambda v: v["sensors"].enabled or not v["sensors"].gnss.enabled,
                "gnss.enabled needs realism.sensors.enabled (the receiver is one of the sensors)"),
           Rule("estimator", lambda v: not v["estimator"].enabled or (v["sensors"].enabled and v["sensors"].gnss.enabled),
                "enabled needs realism.sensors.enabled and realism.sensors.gnss.enabled (it fuses their airspeed "
                "and ground velocity)"),))


class RealismConv(Conv):
    """``{profile, <effect>: {...}}``: the named profile, with the keys given overriding it."""

    def read(self, value: Any, loc: Loc, default: Any) -> realism.Realism:
        node = as_map(value, loc)
        name = "ideal"
        if "profile" in node:
            name = _REALISM.fields["profile"].conv.read(node["profile"], node.loc["profile"], None)
        return read_section(_REALISM, node, loc, base=realism.PROFILES[name])

    def dump(self, value: realism.Realism) -> dict[str, Any]:
        return dump_section(_REALISM, value)


_RUN = Section(dict, {
    "name": F(Text(name=True, reserved=RESERVED_NAMES), default=REQUIRED, doc="run name (its output folder)"),
    "plant": F(Choice(PLANTS, "plant"), default="jsbsim", doc="JSBSim 6-DOF or the paper's reduced model (Eq. 1)"),
    "controller": F(Raw(), default=REQUIRED, doc="a registered controller, or module:Class / file.py:Class"),
    "preset": F(Raw(), default=None, doc="the controller's gain preset (default paper-scenario2 where it has "
                                          "one, else its first) or a preset file (.yaml)"),
    "gains": F(Raw(), default=None, doc="gains over the preset; keys omitted keep the preset's"),
    "envelope": F(Raw(), default=None, doc="the +-mu band the run is judged by: an smc_ppc preset name or "
                                            "{attitude, velocity}; a PPC law's own envelopes by default"),
    "faults": F(Faults(), default=FaultSet(), doc="actuator faults (Eqs. 7-8): {case: 1-5} (Table 4) or "
                                                   "{elevator, throttle}; replaced whole, not merged"),
    "limits": F(Sub(_LIMITS), default=ActuatorLimits(), doc="actuator position limits"),
    "disturbance": F(Sub(_DISTURBANCE), default=Disturbance(), doc="composite disturbances d1, d2"),
    "morphing": F(Sub(_MORPHING), default=MorphingSchedule(), doc="the span schedule xi(t)"),
    "morphing_fault": F(Sub(_MORPHING_FAULT, optional=True), default=None,
                        doc="one wing half's morphing actuator fault (asymmetric, JSBSim only)"),
    "lateral": F(LateralConv(), default=AUTO, doc="none, auto (the lateral law when asymmetric) or its gains"),
    "lateral_frames": F(Choice(_literal(RunSpec, "lateral_frames"), "lateral frames"), default="nelson",
                        doc="nelson: the Navion's stability-axis derivatives in stability axes; legacy: "
                            "the earlier body-axis application (JSBSim only, docs/modes.md)"),
    "references": F(Sub(_REFERENCES), default=_References(), doc="speed and altitude commands"),
    "time": F(Sub(_TIME), default=_Time(), doc="duration and steps"),
    "breach_rule": F(Choice(BREACH_RULES, "breach rule"), default=_RS["breach_rule"],
                     doc="a funnel breach stops the run, or is recorded and flown through (saturate)"),
    "log_every": F(Integer(AT_LEAST_ONE), default=_RS["log_every"], doc="log every N-th control step"),
    "speed_limits": F(Sub(_SPEED_LIMITS), default=_SpeedLimits(), doc="the run stops outside [V_min, V_max]"),
    "uncertainty": F(Sub(_UNCERTAINTY), default=(), doc="factors on the plant's aerodynamic terms (1 = nominal)"),
    "initial": F(Sub(_INITIAL), default=_Initial(), doc="start offsets from the references"),
    "realism": F(RealismConv(), default=realism.Realism(), doc="plant realism (docs/realism.md): profile "
                                                               "ideal | realistic and per-effect overrides"),
})


class Info(NamedTuple):
    """The name (a folder-safe output folder name) and description of a study or campaign."""

    name: str
    description: str = ""


#: The ``study:`` / ``campaign:`` header mapping.
INFO = Sub(Section(Info, {"name": F(Text(name=True), doc="output folder name: letters, digits, '.', '_', '-'"),
                          "description": F(Text(), doc="free text")}))

_TOP = Section(dict, {
    "study": F(INFO, default=REQUIRED, doc="name (the output folder) and description"),
    "seed": F(Integer(NON_NEGATIVE), default=0, doc="seed of everything random in the study (realism noise, turbulence)"),
    "defaults": F(Raw(), default=None, doc="run settings shared by every run (any run key but name)"),
    "runs": F(Raw(), default=REQUIRED, doc="the runs; each overrides any default (faults and envelope whole)"),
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


def _located(raw: Located | None, fallback: Loc) -> tuple[Any, Loc]:
    return (None, fallback) if raw is None else raw


_PRESET_FILE = Section(dict, {
    "controller": F(Text(), default=REQUIRED),   # a registered name or module:Class
    "base": F(Raw(), default=REQUIRED),           # the named preset the gains are over
    "description": F(Text(), default=""),
    "gains": F(Raw(), default=None),
}, hint="a preset file: controller, base (a preset name), description, gains")


def preset_params(controller: str, value: Any, loc: Loc, folder: Path, relative_to: str = "the scenario file") -> Any:
    """The parameters a ``preset`` value at ``loc`` names: a preset of ``controller``, or a preset
    file (a name ending in :data:`PRESET_FILE_SUFFIXES`, relative to ``folder``) for it.

    Raises
    ------
    Invalid
        An unknown preset, a missing preset file or one for another controller.
    ScenarioError
        A bad preset file (named by its own file).
    """
    if isinstance(value, str) and value.endswith(PRESET_FILE_SUFFIXES):
        path = folder / value
        if not is_file(path):
            raise Invalid(loc, f"no such preset file {str(path)!r} (relative to {relative_to})")
        owner, params = load_preset_file(path)
        if owner != controller:
            raise Invalid(loc, f"preset file {value!r} is for controller {owner!r}, not {controller!r}")
        return params
    return _named_preset(controller, value, loc, folder)


def _named_preset(controller: str, name: Any, loc: Loc, folder: Path | None = None) -> Any:
    presets = resolve(controller, (str(folder),) if folder else ()).presets
    return presets[Choice(tuple(presets), "preset", f" for controller {controller!r}").read(name, loc, None)]


def load_preset_file(path: str | Path) -> tuple[str, Any]:
    """(controller, parameters) of a preset file: ``controller``, ``base`` (a preset name) and
    ``gains`` over it (the scenario ``gains`` keys), as ``mfv-jsb tune`` writes ``tuned.yaml``.

    Raises
    ------
    ScenarioError
        Missing file, YAML syntax or a bad field, naming the preset file.
    """
    path = Path(path)
    data = read_yaml(path)
    try:
        if data is None:
            raise Invalid(ROOT, "the file is empty; expected a mapping with keys " + ", ".join(_PRESET_FILE.fields))
        top = read_section(_PRESET_FILE, tree(data, ROOT), ROOT)
        controller = top["controller"]
        try:
            params = _named_preset(controller, *top["base"], path.parent)
        except KeyError as exc:    # an unknown controller
            raise Invalid(ROOT.child("controller"), exc.args[0]) from None
        gains, gains_loc = _located(top["gains"], ROOT.child("gains"))
        if gains is not None:
            params = read_section(_gains(type(params)), gains, gains_loc, base=params)
    except Invalid as exc:
        raise ScenarioError(str(path), exc.loc.path or "(top level)", exc.problem, exc.loc.line) from None
    return controller, params


def dump_gains(controller: str, params: Any) -> dict[str, Any]:
    """The complete ``gains`` mapping of ``params`` (the inverse of reading them), e.g. for a preset file."""
    del controller    # the parameters' own class names their fields
    return dump_section(_gains(type(params)), params)


def _run(node: YamlMap, loc: Loc, folder: str | None = None) -> RunSpec:
    """One run's merged settings -> RunSpec (controller-dependent parts checked here);
    a preset file and a ``file.py:Class`` controller are relative to ``folder``."""
    s = read_section(_RUN, node, loc)
    controller, cls, search_path = read_controller(*s["controller"], folder)
    presets = cls.presets
    preset, preset_loc = _located(s["preset"], loc.child("preset"))
    if preset is None:   # the paper's preset where the controller has one, else its first
        preset = DEFAULT_PRESET if DEFAULT_PRESET in presets else next(iter(presets))
    params = preset_params(controller, preset, preset_loc, Path(folder or "."))
    gains, gains_loc = _located(s["gains"], loc)
    if gains is not None:
        params = read_section(_gains(cls.Params), gains, gains_loc, base=params)
    own = (_Envelopes(params.attitude, params.velocity)   # a PPC law: judged by its own envelopes
           if isinstance(getattr(params, "attitude", None), PerformanceEnvelope)
           and isinstance(getattr(params, "velocity", None), PerformanceEnvelope) else None)
    envelope, env_loc = _located(s["envelope"], loc.child("envelope"))
    if envelope is None:
        if own is None:
            raise Invalid(env_loc, f"required for controller {controller!r}: an SMC+PPC preset name "
                                    f"({', '.join(registered()['smc_ppc'].presets)}) or {{attitude, velocity}}")
        envelopes = own
    else:
        envelopes = _read_envelope(envelope, env_loc)
        if own is not None and envelopes != own:
            raise Invalid(env_loc, f"differs from the {controller} controller's own envelopes, which are "
                                    "the ones it is judged by; change them with gains.attitude / gains.velocity")
    refs, time, vlim = s["references"], s["time"], s["speed_limits"]
    steps = round(time.duration_s / time.dt_control_s)
    if s["log_every"] > steps:
        raise Invalid(_at(node, "log_every", loc), f"must be <= the run's {steps} control steps, "
                                                   f"got {s['log_every']}")
    sensors = s["realism"].sensors
    for channel in realism.SENSOR_CHANNELS if sensors.enabled else ():
        if getattr(sensors, channel).delay_s > time.duration_s:   # its buffer holds delay / dt steps
            raise Invalid(_at(node, f"realism.sensors.{channel}.delay_s", loc),
                          f"must be <= the run's duration_s {time.duration_s:g} s (a delay longer than "
                          "the run measures nothing)")
    a = refs.altitude
    for key, h in (("initial.dh", a.h0 + s["initial"].dh),
                   ("references.altitude.climb_rate",
                    a.h0 + a.climb_rate * (min(a.t_climb_end, time.duration_s) - min(a.t_climb_start,
                                                                                      time.duration_s)))):
        problem = altitude_problem(h)
        if problem:
            raise Invalid(_at(node, key, loc), f"the altitude it gives {problem}")
    return RunSpec(
        name=s["name"], plant=s["plant"], controller=controller, params=params, envelopes=envelopes,
        faults=s["faults"], limits=s["limits"], disturbance=s["disturbance"], morphing=s["morphing"],
        speed=refs.speed, altitude=refs.altitude, duration_s=time.duration_s,
        dt_plant_s=time.dt_plant_s, dt_control_s=time.dt_control_s, breach_rule=s["breach_rule"],
        log_every=s["log_every"], V_min=vlim.V_min, V_max=vlim.V_max,
        plant_scales=s["uncertainty"], V0_offset=s["initial"].dV, h0_offset=s["initial"].dh,
        search_path=search_path, realism=s["realism"], morphing_fault=s["morphing_fault"],
        lateral=(lateral_law.default() if s["morphing_fault"] else None) if s["lateral"] == AUTO else s["lateral"],
        lateral_frames=s["lateral_frames"])


def _at(node: YamlMap, dotted: str, loc: Loc) -> Loc:
    """The location of the key at ``dotted`` (``a.b``) in ``node``, else its path under ``loc``."""
    here, where = node, loc.child(dotted)
    for key in dotted.split("."):
        if not isinstance(here, YamlMap) or key not in here:
            return where
        where, here = here.loc[key], here[key]
    return where


def plant_steps(spec: RunSpec, factor: int = 1) -> int:
    """Plant steps of ``spec`` flown at ``dt_plant_s / factor``."""
    return round(spec.duration_s / spec.dt_plant_s) * factor


def check_work(study: Study, factors: tuple[int, ...] = (1,), plants: int = 1, what: str = "",
               source: str | None = None) -> None:
    """Refuse a study whose flights would exceed the documented caps, before anything is flown.

    Parameters
    ----------
    study
        A validated study (each run already within :data:`MAX_STEPS` and :data:`MAX_PLANT_STEPS`).
    factors
        Time-step divisors every run is flown at (``mfv-jsb timestep``).
    plants
        How many plants fly each run.
    what
        The option that scales the work, for the message (e.g. ``--factors``).
    source
        The file named in errors (default: the study's source).

    Raises
    ------
    ScenarioError
        A run beyond :data:`MAX_STEPS` / :data:`MAX_PLANT_STEPS` at the finest factor, or a
        total beyond :data:`MAX_STUDY_PLANT_STEPS`.
    """
    source, by = str(source or study.source or "<study>"), f" at {what} {max(factors)}" if what else ""
    f = max(factors)
    for i, spec in enumerate(study.runs):
        control = round(spec.duration_s / spec.dt_control_s) * f
        if control > MAX_STEPS or plant_steps(spec, f) > MAX_PLANT_STEPS:
            raise ScenarioError(source, f"runs[{i}].time", f"{control:,} control and {plant_steps(spec, f):,} "
                                f"plant steps{by}: more than the caps {MAX_STEPS:,} / {MAX_PLANT_STEPS:,}")
    total = plants * sum(plant_steps(spec, k) for spec in study.runs for k in factors)
    if total > MAX_STUDY_PLANT_STEPS:
        raise ScenarioError(source, "runs", f"{total:,} plant steps in all{by}: more than the cap "
                            f"{MAX_STUDY_PLANT_STEPS:,}; fly fewer or shorter runs")


def _read_envelope(value: Any, loc: Loc) -> _Envelopes:
    """``envelope``: an SMC+PPC preset name (its envelopes) or explicit ``{attitude, velocity}``."""
    if isinstance(value, str):
        presets = registered()["smc_ppc"].presets
        known = Choice(tuple(presets), "envelope preset", " (the envelopes of an smc_ppc preset)")
        p = presets[known.read(value, loc, None)]
        return _Envelopes(p.attitude, p.velocity)
    return read_section(_ENVELOPES, value, loc)


def _study(root: Any, plant_override: str | None, folder: str | None = None) -> Study:
    if root is None:
        raise Invalid(ROOT, "the file is empty; expected a mapping with keys " + ", ".join(_TOP.fields))
    top = read_section(_TOP, root, ROOT)
    runs, runs_loc = top["runs"]
    if not isinstance(runs, YamlList) or not runs:
        got = "an empty list" if isinstance(runs, YamlList) else describe(runs)
        raise Invalid(runs_loc, f"expected a non-empty list of runs, got {got}")
    defaults, defaults_loc = _located(top["defaults"], ROOT.child("defaults"))
    defaults = YamlMap() if defaults is None else as_map(defaults, defaults_loc)
    if "name" in defaults:
        raise Invalid(defaults.loc["name"], "a run name cannot be a default; give each run its own")
    specs: list[RunSpec] = []
    first: dict[str, int] = {}
    for i, item in enumerate(runs):
        node = as_map(item, runs.loc[i])
        spec = _run(merge(defaults, node, _WHOLE), runs.loc[i], folder)
        if spec.name in first:
            raise Invalid(node.loc.get("name", runs.loc[i]),
                           f"duplicate run name {spec.name!r} (also runs[{first[spec.name]}].name)")
        first[spec.name] = i
        spec = spec if plant_override is None else replace(spec, plant=plant_override)
        if spec.plant == "reduced" and spec.lateral_axes:
            key = "morphing_fault" if spec.asymmetric else "lateral"
            via = " (plant override)" if plant_override else ""
            raise Invalid(_at(merge(defaults, node, _WHOLE), key, runs.loc[i]),
                          f"the reduced model{via} is longitudinal and cannot fly an asymmetric or lateral "
                          "run; fly it on plant: jsbsim")
        specs.append(spec)
    info = top["study"]
    # [choice] every run of a study draws its realism randomness from the study's seed
    specs = [replace(spec, seed=top["seed"]) for spec in specs]
    return Study(info.name, info.description, tuple(specs), top["seed"])


def parse_study(data: Any, source: str = "<data>", plant_override: str | None = None,
                folder: str | Path | None = None) -> Study:
    """Validate an already-parsed study mapping.

    Parameters
    ----------
    data : dict
        The study as plain data (as ``yaml.safe_load`` gives, or :func:`resolved` returns).
    source : str
        Name of the origin, used as the file in error messages; a ``preset`` file is relative
        to its folder.
    plant_override : {"jsbsim", "reduced"} or None
        Replaces every run's plant.
    folder : path-like or None
        Where preset files and controller files are relative to, instead of ``source``'s folder
        (a copy of the file read elsewhere: a campaign folder's ``base.yaml``).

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
            Choice(PLANTS, "plant").read(plant_override, Loc("plant override", None), None)
        folder = str(Path(folder).resolve()) if folder is not None else \
            str(Path(source).resolve().parent) if Path(source).is_file() else None
        study = _study(tree(data, ROOT), plant_override, folder)
    except Invalid as exc:
        raise ScenarioError(source, exc.loc.path or "(top level)", exc.problem, exc.loc.line) from None
    check_work(study, source=source)
    return study


def load_study(path: str | Path, plant_override: str | None = None,
               folder: str | Path | None = None) -> Study:
    """Read and validate a study file.

    Parameters
    ----------
    path : str or Path
        The YAML file.
    plant_override : {"jsbsim", "reduced"} or None
        Replaces every run's plant.
    folder : path-like or None
        Relative names' folder instead of the file's (:func:`parse_study`).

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
    return replace(parse_study(read_yaml(path), str(path), plant_override, folder), source=path)


def with_duration(study: Study, seconds: float, option: str = "--duration") -> Study:
    """``study`` with every run longer than ``seconds`` cut to ``seconds`` (``mfv-jsb run --duration``).

    [choice] It only shortens: a run already shorter keeps its own duration. The shortened
    study is validated again from :func:`resolved` (every rule of the ``time`` section: whole
    control steps, at least one step, the step caps), so what flies is what
    ``scenario.resolved.yaml`` records.

    Raises
    ------
    ScenarioError
        ``seconds`` is not a positive finite number, or not a whole number of some run's control
        steps; naming the file, the option and the run.
    """
    source = str(study.source or "<data>")
    if not (isinstance(seconds, (int, float)) and math.isfinite(seconds) and seconds > 0.0):
        raise ScenarioError(source, option, f"expected a positive number of seconds, got {seconds!r}")
    data = resolved(study)
    for run in data["runs"]:
        run["time"]["duration_s"] = min(float(seconds), run["time"]["duration_s"])
    try:
        short = parse_study(data, source)
    except ScenarioError as exc:
        raise ScenarioError(source, f"{option} {seconds:g} ({exc.path})", exc.problem) from None
    return replace(short, source=study.source)


def _dump_run(spec: RunSpec) -> dict[str, Any]:
    cls = controller_of(spec)
    presets = cls.presets
    preset = next((n for n, p in presets.items() if p == spec.params),
                  DEFAULT_PRESET if DEFAULT_PRESET in presets else next(iter(presets)))
    f = _RUN.fields
    return {
        "name": spec.name, "plant": spec.plant, "controller": spec.controller, "preset": preset,
        "gains": dump_gains(spec.controller, spec.params),
        "envelope": dump_section(_ENVELOPES, _Envelopes(*spec.envelopes)),
        **{key: f[key].conv.dump(getattr(spec, key))
           for key in ("faults", "limits", "disturbance", "morphing", "morphing_fault", "lateral")},
        "lateral_frames": spec.lateral_frames,
        "references": dump_section(_REFERENCES, _References(spec.speed, spec.altitude)),
        "time": dump_section(_TIME, _Time(spec.duration_s, spec.dt_plant_s, spec.dt_control_s)),
        "breach_rule": spec.breach_rule, "log_every": spec.log_every,
        "speed_limits": dump_section(_SPEED_LIMITS, _SpeedLimits(spec.V_min, spec.V_max)),
        "uncertainty": {name: float(spec.scales.get(name, 1.0)) for name in SCALE_NAMES},
        "initial": dump_section(_INITIAL, _Initial(spec.V0_offset, spec.h0_offset)),
        "realism": f["realism"].conv.dump(spec.realism),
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
    return {name: sorted(cls.presets) for name, cls in registered().items()}
