"""A plugin controller's step, called by the Python loop with its faults named as its own.

The loop ends a run with status ``controller_error`` (:data:`mfv_jsb.loop.status.CONTROLLER_ERROR`)
when the controller's command is not finite: the generated control step tests ``de_cmd`` and
``throttle_cmd`` right after the controller (one test per command per step, compiled or not;
:mod:`mfv_jsb.loop.compose`). On the Python path a plugin's step is also wrapped by
:func:`guarded`: a step that raises, or returns the wrong number of values or values that are no
real numbers, raises :class:`ControllerFault` with what went wrong and where in the plugin's
file; the run (:func:`mfv_jsb.loop.simulate.run`, a batch's row) ends there with that status and
keeps what it logged. [choice] The package's own controllers are not wrapped (they are tested;
the wrapper costs a call per step).
"""

from __future__ import annotations

import numbers
import traceback
from pathlib import Path
from typing import Callable, Sequence

import numpy as np


class ControllerFault(Exception):
    """A controller's step failed: raised, or returned the wrong number or kind of values."""


def _where(exc: BaseException, fn: Callable) -> str:
    """`` (file line N)`` of the innermost frame of ``exc`` in ``fn``'s file, else empty."""
    code = getattr(getattr(fn, "py_func", fn), "__code__", None)
    if code is None:
        return ""
    frames = [f for f in traceback.extract_tb(exc.__traceback__)
              if Path(f.filename) == Path(code.co_filename)]
    return f" ({Path(code.co_filename).name} line {frames[-1].lineno})" if frames else ""


def guarded(fn: Callable, outputs: Sequence[str]) -> Callable:
    """``fn`` (a controller's step or kernel), raising :class:`ControllerFault` on any fault.

    Parameters
    ----------
    fn
        The step, called with the loop's arguments ``(A, p, o, s, so, *inputs)``.
    outputs
        The declared outputs: the step must return one real number for each.
    """
    names = tuple(outputs)

    def step(*args):
        try:
            out = fn(*args)
        except Exception as exc:                       # noqa: BLE001 - the controller's, named
            text = " ".join(str(exc).split())
            raise ControllerFault(f"its step raised {type(exc).__name__}"
                                  f"{': ' + text if text else ''}{_where(exc, fn)}") from None
        if not isinstance(out, (tuple, list)) or len(out) != len(names):
            got = f"{len(out)} values" if isinstance(out, (tuple, list)) else f"a {type(out).__name__}"
            raise ControllerFault(f"its step returned {got} for its {len(names)} outputs "
                                  f"({', '.join(names)})")
        for name, value in zip(names, out):
            if not isinstance(value, (numbers.Real, np.bool_)):
                raise ControllerFault(f"output {name} is a {type(value).__name__}, not a number")
        return out

    return step
