"""The controller interface: what one file declares to fly in the closed loop.

A controller is a subclass of :class:`Controller` with class attributes only (it is never
instantiated; a run's gains are an instance of its ``Params``)::

    class PitchSpeedPID(Controller):
        name = "pitch_speed_pid"
        Params = PIDParams                     # frozen dataclass of floats, with .guidance
        presets = {"default": PIDParams(...)}
        fields = ("kp_theta", "kd_theta", ...) # the packed parameters, p[o + i] in the step
        inputs = ("dt", "e1", "e1_dot", "e2")  # signals read, in the step's argument order
        outputs = ("de_cmd", "throttle_cmd")   # the commands first, then anything to log
        state = ("i_e2",)                      # s[so + j] in the step, per run
        step = staticmethod(pid_step)          # plain Python, and/or
        kernel = pid_kernel                    # compiled (numba); or, in plain Python only,
        named_step = staticmethod(pid_named)   # pid_named(p, s, dt, e1, ...): p.kp_theta, s.i_e2

The step's signature is ``step(A, p, o, s, so, *inputs) -> outputs`` (see
:mod:`mfv_jsb.loop.blocks`): the packed form, the one a compiled ``kernel`` has. In plain Python
a controller may instead declare the **named form**, ``named_step(p, s, *inputs) -> outputs``,
where ``p.kp1`` reads parameter ``kp1`` and ``s.int_e1`` reads (``s.int_e1 = x`` writes) state
``int_e1``; a field named ``K[0]``, ``K[1]``, ... is read as the array ``p.K`` (a read-only view).
The class then gets a packed ``step`` that wraps it (:func:`packed_step`), so the loop, its
offsets and the compiled path are unchanged and the two forms give the same numbers bit for bit.

Signals a controller may read (:data:`SIGNALS`; docs/controllers.md): time and control step,
the measured state, gamma and a filtered V_dot, the tracking errors and command derivatives, the reduced-model
subsystems f1 g1 f2 g2 at the measured state (paper Eqs. 10-13), the actuator limits, and any
signal of the previous step as ``prev.X`` (``prev.de`` / ``prev.throttle``: the inputs applied
after faults and limits; ``prev.de_cmd``: its own last command). Outputs beyond the commands:
``s1 s2 eps1 eps2`` (logged in the contract columns; NaN when a controller has none),
``breached1 breached2`` (the controller's own funnel-breach flags: logged as ``breached1_est``,
``breached2_est``, never judged; the run is judged on the true errors, :mod:`mfv_jsb.loop.chain`), ``h_hedge`` (m,
subtracted from the altitude command the guidance flies at the next step: its Eq. 16 and its
integral see ``h_d - h_hedge``), ``theta_hedge`` (rad, subtracted from the guidance's pitch
command at the next step), and any other name, which is logged as a column of its own after the
contract columns.
"""

from __future__ import annotations

import inspect
import math
import re
from dataclasses import fields as dc_fields, is_dataclass
from typing import Any, Callable, ClassVar, Mapping, NamedTuple

from mfv_jsb.control.guidance import AltitudeGuidance

#: Signals a controller can read (besides ``prev.X`` of any signal): what each is, ``[its unit]``
#: last. docs/controllers.md lists them from this table (:func:`signal_table`; a test compares).
SIGNALS = {
    "t": "time since the start [s]", "dt": "control step dt_control_s [s]",
    "V": "airspeed, measured [m/s]", "alpha": "angle of attack, measured [rad]",
    "theta": "pitch angle, measured [rad]", "q": "pitch rate, measured [rad/s]",
    "h": "altitude, measured [m]", "xi": "span deformation, the morphing schedule [-]",
    "gamma": "flight-path angle theta - alpha (air-relative in wind) [rad]",
    "V_dot": "dV/dt: backward difference of the measured V through a first-order low-pass, "
             "time constant 0.2 s; 0 at the first step [m/s^2]",
    "V_d": "speed command [m/s]", "V_d_dot": "speed command's derivative [m/s^2]",
    "h_d": "altitude command [m]", "h_d_dot": "altitude command's derivative [m/s]",
    "theta_d": "pitch command of the built-in altitude guidance (Eq. 16 and its command filter) [rad]",
    "theta_d_dot": "its derivative [rad/s]", "theta_d_ddot": "its second derivative [rad/s^2]",
    "e1": "theta - theta_d, against the built-in guidance's theta_d (Eq. 15) [rad]",
    "e1_dot": "q - theta_d_dot [rad/s]",
    "e2": "V - V_d (Eq. 32) [m/s]",
    "f1": "design model's pitch term at the measured state (Eq. 10) [rad/s^2]",
    "g1": "design model's elevator effectiveness (Eq. 11) [rad/s^2 per rad]",
    "f2": "design model's speed term (Eq. 12) [m/s^2]",
    "g2": "design model's throttle effectiveness (Eq. 13) [m/s^2 per unit throttle]",
    "de_min": "elevator lower limit [rad]", "de_max": "elevator upper limit [rad]",
    "throttle_min": "throttle lower limit [-]", "throttle_max": "throttle upper limit [-]",
}
#: Signals that come from the built-in guidance's theta_d: a controller reading none of them
#: does not track it, and its e1 (and the compliance judged on e1) is measured against a
#: command it does not follow (the summary says so).
GUIDANCE_SIGNALS = ("theta_d", "theta_d_dot", "theta_d_ddot", "e1", "e1_dot")


def signal_unit(name: str) -> tuple[str, str]:
    """(what, unit) of signal ``name`` of :data:`SIGNALS` (the unit is the last ``[...]``)."""
    text = SIGNALS[name]
    what, _, unit = text.rpartition(" [")
    return what, unit.rstrip("]")


def signal_table() -> list[str]:
    """Markdown lines: every signal of :data:`SIGNALS` with what it is and its unit."""
    rows = ["| signal | unit | what it is |", "|---|---|---|"]
    for name in SIGNALS:
        what, unit = signal_unit(name)
        rows.append(f"| `{name}` | {unit} | {what} |")
    return rows


#: The controller outputs the loop gives a meaning to (every other output is logged only).
KNOWN_OUTPUTS = ("de_cmd", "throttle_cmd", "s1", "s2", "eps1", "eps2", "breached1", "breached2",
                 "h_hedge", "theta_hedge")


class Parameter(NamedTuple):
    """A tunable parameter: dotted name in ``Params``, bounds and whether to search it in log scale."""

    name: str
    lower: float
    upper: float
    log: bool = True


class Controller:
    """Base of every controller declaration (see the module docstring)."""

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    Params: ClassVar[type]
    presets: ClassVar[Mapping[str, Any]] = {}
    fields: ClassVar[tuple[str, ...]] = ()
    inputs: ClassVar[tuple[str, ...]] = ()
    outputs: ClassVar[tuple[str, ...]] = ("de_cmd", "throttle_cmd")
    state: ClassVar[tuple[str, ...]] = ()
    kernel: ClassVar[Callable | None] = None
    step: ClassVar[Callable | None] = None
    #: The named form ``named_step(p, s, *inputs) -> outputs`` (module docstring); when given,
    #: ``step`` is derived from it (:func:`packed_step`) unless the class sets its own.
    named_step: ClassVar[Callable | None] = None
    #: Bounds of the tunable parameters by dotted name (default: gain / 10 .. gain x 10 of the
    #: first preset, log scale).
    bounds: ClassVar[Mapping[str, tuple[float, float]]] = {}

    #: ``packer(params) -> values of fields``, where they are not simply the attributes of the
    #: same (dotted) names.
    packer: ClassVar[Callable | None] = None

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if cls.__dict__.get("step", ...) is None:      # declared here: no plain-Python step (its kernel only)
            return
        if cls.named_step is not None and (cls.step is None or getattr(cls.step, "from_named", False)):
            cls.step = staticmethod(packed_step(cls))

    @classmethod
    def pack(cls, params: Any) -> tuple[float, ...]:
        """The ``fields`` values of ``params`` (``packer``, else the attributes of those names)."""
        if cls.packer is not None:
            return tuple(cls.packer(params))
        return tuple(float(_get(params, f)) for f in cls.fields)

    @classmethod
    def initial_state(cls, params: Any, trim: Any) -> tuple[float, ...]:
        """The state at t = 0 from the gains and the initial trim (default: zeros)."""
        del params, trim
        return (0.0,) * len(cls.state)

    @classmethod
    def parameters(cls) -> tuple[Parameter, ...]:
        """Every float of ``Params`` (nested dataclasses dotted, the guidance too) with bounds."""
        base = next(iter(cls.presets.values()))
        out = []
        for name, value in _floats(base):
            lo, hi = cls.bounds.get(name, (value / 10.0, value * 10.0) if value > 0 else (-1.0, 1.0))
            out.append(Parameter(name, float(lo), float(hi), lo > 0))
        return tuple(out)

    @classmethod
    def reaching_conditions(cls, params: Any, d1_max: float, d2_max: float
                            ) -> list[tuple[str, float, float]]:
        """(channel, switching gain, bound it must exceed) per channel; none by default."""
        del params, d1_max, d2_max
        return []

    @classmethod
    def describe(cls) -> dict[str, Any]:
        """Name, parameters with bounds, presets, state and outputs (for listings and tools)."""
        return {"name": cls.name, "description": cls.description,
                "parameters": [p._asdict() for p in cls.parameters()],
                "presets": sorted(cls.presets), "inputs": list(cls.inputs),
                "state": list(cls.state), "outputs": list(cls.outputs),
                "compiled": cls.kernel is not None, "python": cls.step is not None,
                "named": cls.named_step is not None}

    @classmethod
    def reads_guidance(cls) -> bool:
        """Whether the controller reads the built-in guidance's theta_d (any of :data:`GUIDANCE_SIGNALS`)."""
        return any(i.removeprefix("prev.") in GUIDANCE_SIGNALS for i in cls.inputs)


def _get(obj: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        obj = getattr(obj, part)
    return obj


def _floats(obj: Any, prefix: str = ""):
    for f in dc_fields(obj):
        v = getattr(obj, f.name)
        if is_dataclass(v):
            yield from _floats(v, f"{prefix}{f.name}.")
        elif isinstance(v, float) and math.isfinite(v):
            yield f"{prefix}{f.name}", v


#: A field or state named ``base[i]``: an element of the array ``base`` in the named form.
_ELEMENT = re.compile(r"^([A-Za-z_]\w*)\[(\d+)\]$")


def _view_class(names: tuple[str, ...], writable: bool, what: str) -> type:
    """A class whose instance ``v = C(a, o)`` reads ``v.name`` as ``a[o + i]`` (``names[i]``).

    Identifier names become attributes (with a setter when ``writable``); ``base[0]``,
    ``base[1]``, ... in a row become ``v.base``, the slice of ``a`` they occupy.
    """
    attrs: dict[str, Any] = {"__slots__": ("_a", "_o"), "__doc__": f"Named view of a controller's {what}."}

    def init(self, a, o):
        self._a, self._o = a, o

    def scalar(i: int) -> property:
        def get(self):
            return self._a[self._o + i]

        def put(self, value):
            self._a[self._o + i] = value
        return property(get, put if writable else None)

    def array(i: int, n: int) -> property:
        return property(lambda self: self._a[self._o + i:self._o + i + n])

    groups: dict[str, list[int]] = {}
    for i, name in enumerate(names):
        m = _ELEMENT.match(name)
        if m:
            groups.setdefault(m.group(1), []).append(i)
        elif name.isidentifier():
            attrs[name] = scalar(i)
    for base, where in groups.items():
        if where == list(range(where[0], where[0] + len(where))) and base not in attrs:
            attrs[base] = array(where[0], len(where))
    attrs["__init__"] = init
    attrs["names"] = tuple(names)
    return type(f"Named{what.capitalize()}", (), attrs)


def packed_step(cls: type) -> Callable:
    """The packed ``step(A, p, o, s, so, *inputs)`` of a class's named form ``named_step(p, s, *inputs)``.

    ``p`` is a read-only view of the class's ``fields`` at ``p[o:]``, ``s`` a read-write view of its
    ``state`` at ``s[so:]`` (module docstring). Nothing is copied: the named form reads and
    writes the same array entries a packed step would, so both give the same numbers.
    """
    named = cls.named_step
    params, state = _view_class(tuple(cls.fields), False, "parameters"), _view_class(tuple(cls.state), True, "state")

    def step(A, p, o, s, so, *inputs):
        return named(params(p, o), state(s, so), *inputs)

    try:   # the packed signature, for tools that read it: (A, p, o, s, so, *the named form's inputs)
        rest = list(inspect.signature(named).parameters.values())[2:]
        head = [inspect.Parameter(n, inspect.Parameter.POSITIONAL_OR_KEYWORD) for n in ("A", "p", "o", "s", "so")]
        step.__signature__ = inspect.Signature(head + rest)
    except (TypeError, ValueError):
        pass
    step.__module__, step.__qualname__ = cls.__module__, f"{cls.__qualname__}.step"
    step.__doc__ = f"Packed form of {cls.__qualname__}.named_step (mfv_jsb.control.interface.packed_step)."
    step.from_named = True
    return step


def check(cls: type) -> type:
    """``cls`` if it is a complete controller declaration, else ValueError saying what is missing."""
    if not (isinstance(cls, type) and issubclass(cls, Controller)):
        raise ValueError(f"{cls!r} is not a mfv_jsb.control.interface.Controller subclass")
    problems = []
    if not cls.name:
        problems.append("no name")
    if not getattr(cls, "presets", None):
        problems.append("no presets")
    if cls.outputs[:2] != ("de_cmd", "throttle_cmd"):
        problems.append("outputs must start with de_cmd, throttle_cmd")
    if cls.kernel is None and cls.step is None:
        problems.append("neither a kernel nor a step")
    bad = [i for i in cls.inputs if not i.startswith("prev.") and i not in SIGNALS]
    if bad:
        problems.append(f"unknown input signal(s) {bad}; valid: {', '.join(SIGNALS)}")
    clash = [o for o in cls.outputs if o in SIGNALS or o in ("de", "throttle", "d1", "d2", "mu1", "mu2")]
    if clash:
        problems.append(f"output(s) {clash} would overwrite the loop's own signals")
    problems += _step_problems(cls) + _preset_problems(cls)
    if problems:
        raise ValueError(f"controller {cls.__qualname__}: {'; '.join(problems)}")
    return cls


def _step_problems(cls: type[Controller]) -> list[str]:
    """The step's (and kernel's) parameters against ``(A, p, o, s, so, *inputs)``."""
    out = []
    for what, fn in (("step", cls.step), ("kernel", cls.kernel)):
        fn = getattr(fn, "py_func", fn)
        if fn is None:
            continue
        try:
            params = inspect.signature(fn).parameters.values()
        except (TypeError, ValueError):
            continue                                   # no signature to check (a builtin)
        if any(p.kind is p.VAR_POSITIONAL for p in params):
            continue
        n = sum(p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD) for p in params)
        if n != 5 + len(cls.inputs):
            out.append(f"its {what} takes {n} arguments, but (A, p, o, s, so) and its {len(cls.inputs)} "
                       f"inputs are {5 + len(cls.inputs)}")
    return out


def _preset_problems(cls: type[Controller]) -> list[str]:
    """Presets that the loop cannot fly: not ``Params``, no ``guidance``, not packable."""
    out = []
    params = getattr(cls, "Params", None)
    for name, preset in dict(getattr(cls, "presets", None) or {}).items():
        if isinstance(params, type) and not isinstance(preset, params):
            out.append(f"preset {name!r} is a {type(preset).__name__}, not its Params {params.__name__}")
            continue
        if not isinstance(getattr(preset, "guidance", None), AltitudeGuidance):
            out.append(f"preset {name!r} has no .guidance (an AltitudeGuidance: the loop flies its "
                       "altitude command through it)")
            continue
        try:
            values = cls.pack(preset)
        except Exception as exc:                        # noqa: BLE001 - the plugin's fault, said
            out.append(f"preset {name!r} does not pack into its fields ({type(exc).__name__}: {exc})")
            continue
        if len(values) != len(cls.fields) or not all(math.isfinite(v) for v in values):
            out.append(f"preset {name!r} packs {len(values)} values for {len(cls.fields)} fields, "
                       "each must be a finite number")
    return out
