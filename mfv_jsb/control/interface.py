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
        kernel = pid_kernel                    # compiled (numba)

The step's signature is ``step(A, p, o, s, so, *inputs) -> outputs`` (see
:mod:`mfv_jsb.loop.blocks`). Signals a controller may read (:data:`SIGNALS`): time and control
step, the measured state, the tracking errors and command derivatives, the reduced-model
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

import math
from dataclasses import fields as dc_fields, is_dataclass
from typing import Any, Callable, ClassVar, Mapping, NamedTuple

#: Signals a controller can read (besides ``prev.X`` of any signal).
SIGNALS = {
    "t": "time since the start [s]", "dt": "control step [s]",
    "V": "speed [m/s]", "alpha": "angle of attack [rad]", "theta": "pitch [rad]",
    "q": "pitch rate [rad/s]", "h": "altitude [m]", "xi": "morphing parameter [-]",
    "V_d": "speed command [m/s]", "V_d_dot": "its derivative [m/s^2]", "h_d": "altitude command [m]",
    "theta_d": "pitch command [rad]", "theta_d_dot": "[rad/s]", "theta_d_ddot": "[rad/s^2]",
    "e1": "theta - theta_d [rad] (Eq. 15)", "e1_dot": "q - theta_d' [rad/s]",
    "e2": "V - V_d [m/s] (Eq. 32)",
    "f1": "Eq. 10 [rad/s^2]", "g1": "Eq. 11 [rad/s^2 per rad]", "f2": "Eq. 12 [m/s^2]",
    "g2": "Eq. 13 [m/s^2 per throttle]",
    "de_min": "elevator limit [rad]", "de_max": "[rad]", "throttle_min": "[-]", "throttle_max": "[-]",
}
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
    #: Bounds of the tunable parameters by dotted name (default: gain / 10 .. gain x 10 of the
    #: first preset, log scale).
    bounds: ClassVar[Mapping[str, tuple[float, float]]] = {}

    #: ``packer(params) -> values of fields``, where they are not simply the attributes of the
    #: same (dotted) names.
    packer: ClassVar[Callable | None] = None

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
                "compiled": cls.kernel is not None, "python": cls.step is not None}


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
    if problems:
        raise ValueError(f"controller {cls.__qualname__}: {'; '.join(problems)}")
    return cls
