"""Which tier a command flies on: the compiled kernels, or the same loop on the Python path.

A cold compile cache costs a first command 12-17 s of numba compiling before a study that flies
in well under a second compiled and in a few seconds on the Python path (the generated
loop without its decorator, every kernel's plain function: :func:`mfv_jsb.jit.use_python`).
The results do not depend on the tier (``tests/test_tier.py`` checks every shipped study, on
both plants, bitwise), so a command whose loops are not in the cache and whose work is small
flies on the Python path at once; work that pays for the compile (a long study, a campaign,
tuning) compiles, and ``mfv-jsb warm`` compiles the shipped layouts ahead.

Is a loop in the cache? [choice] numba's index files say what it has, but not whether every
kernel a loop calls was compiled with it, and they are numba's format. The package writes its
own marker instead, ``tiers/<loop module>.<plant>`` in :data:`mfv_jsb.jit.CACHE_DIR`, once a
run of that loop on that plant has flown compiled (numba has saved everything it compiled by
then); the loop module's name is a hash of its source and of the cache folder (itself a hash of
every kernel module), so an edit misses. A marker whose files were damaged since is harmless:
numba's unreadable entries are compiled again (:mod:`mfv_jsb.jit`).

The estimate [choice] (measured on the 2-core machine): a cold cache
costs :data:`COMPILE_S` for the first loop (the shared kernels with it) and
:data:`COMPILE_MORE_S` for each further one; a control step costs :data:`PYTHON_US` on the
Python path and :data:`COMPILED_US` compiled, both measured in one bench run (the machine's
speed drifts 2-3 x over hours, so only steps measured side by side give their difference). A
command flies Python when the steps of its runs whose loops are not cached, times the
difference, are less than the compile they would need: with the numbers below about 37 runs of
140 s on one controller on JSBSim (scenario1's five and scenario2's three fly Python), 13 on
the reduced plant; a campaign, a tuning or a long study compiles.
``MFV_JSB_TIER=compiled`` or ``python`` in the environment overrides the estimate.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from mfv_jsb import jit
from mfv_jsb.loop.compiled_marks import any_cached, is_cached, mark_compiled  # noqa: F401 - re-exported

#: Seconds to compile the first loop on an empty cache (measured 12-17 s for scenario2).
COMPILE_S = 12.0
#: Seconds for each further loop (its controller's kernels and the loop itself).
COMPILE_MORE_S = 3.0
#: Microseconds per control step on the Python path / compiled, per plant, the JSBSim step
#: included: ``mfv-jsb bench`` 2026-12-21 03:01 UTC, side by side (``python_tier_*_step_us``,
#: CPU, 60.2 / 66.7; ``closed_*_step_us`` 37.0 / 1.95). Until then the two came from different
#: days (70 / 80 at load 12 against 7 / 1 on a quiet day), which overstated the JSBSim
#: difference 2.7 times.
PYTHON_US = {"jsbsim": 60.0, "reduced": 67.0}
COMPILED_US = {"jsbsim": 37.0, "reduced": 2.0}

COMPILED, PYTHON = "compiled", "python"

#: Seconds to compile a layout's parallel batch loop (``fly_batch``) beyond its single-run loop
#: (measured 2026-12-21 on the 2-core machine: 2.6 s for scenario2's SMC+PPC, its
#: ``fly_reduced`` cached; 15.4 s for that run's own loop and kernels on an empty cache).
BATCH_COMPILE_S = 2.5
#: The marker "plant" of a layout's parallel batch loop (:mod:`mfv_jsb.loop.compiled_marks`).
BATCH = "batch"


@dataclass(frozen=True)
class Choice:
    """A command's tier and why: ``missing`` loops not in the cache, ``python_s`` the extra
    seconds their runs would take on the Python path, ``compile_s`` what compiling them costs."""

    tier: str
    missing: int
    loops: int
    python_s: float
    compile_s: float
    reason: str

    def describe(self) -> str:
        """One line for ``-v``."""
        return f"tier: {self.tier} ({self.reason})"


def _given() -> Choice | None:
    """The tier the environment sets (``MFV_JSB_NO_JIT``, ``MFV_JSB_TIER``), or None."""
    if not jit.ENABLED:
        return Choice(PYTHON, 0, 0, 0.0, 0.0, "MFV_JSB_NO_JIT is set")
    forced = os.environ.get("MFV_JSB_TIER", "")
    if forced in (COMPILED, PYTHON):
        return Choice(forced, 0, 0, 0.0, 0.0, "MFV_JSB_TIER is set")
    return None


def control_steps(spec) -> int:
    """Control steps of one run of ``spec``."""
    return round(spec.duration_s / spec.dt_control_s) + 1


def choose(specs: Sequence, repeat: int = 1) -> Choice:
    """The tier for flying ``specs`` (``repeat`` times each, e.g. a study's factors).

    Compiled when every loop is in the cache or the kernels cannot be compiled at all (then
    Python, ``MFV_JSB_NO_JIT``); else Python when the extra seconds of the runs whose loops are
    missing are under what compiling those loops costs (module docstring).
    """
    from mfv_jsb.loop.simulate import layout_of

    if (given := _given()) is not None:
        return given
    keys: dict[tuple, list] = {}
    for spec in specs:
        try:
            keys.setdefault((layout_of(spec), spec.plant), []).append(spec)
        except Exception:                     # noqa: BLE001 - the run reports it when flown
            continue
    missing = {k: v for k, v in keys.items() if not is_cached(*k)}
    if not missing:
        return Choice(COMPILED, 0, len(keys), 0.0, 0.0, "every loop is in the compile cache")
    extra = sum(control_steps(s) * repeat * (PYTHON_US[s.plant] - COMPILED_US[s.plant]) * 1e-6
                for runs in missing.values() for s in runs)
    # the first loop brings the kernels every loop shares; with some loops cached, they are
    cost = (COMPILE_S + COMPILE_MORE_S * (len(missing) - 1) if len(missing) == len(keys)
            else COMPILE_MORE_S * len(missing))
    tier = PYTHON if extra < cost else COMPILED
    why = (f"{len(missing)} of {len(keys)} loops not in the compile cache; their runs "
           f"{extra:.1f} s longer on the Python path, compiling about {cost:.0f} s")
    if tier == PYTHON:
        why += "; `mfv-jsb warm` compiles them"
    return Choice(tier, len(missing), len(keys), extra, cost, why)


def choose_small() -> Choice:
    """The tier for a command that flies nothing long (``validate``'s probes and trims, ``trim``,
    ``modes``): compiled when some loop flew compiled with this cache (the shared kernels such a
    command calls are on disk), else Python: [choice] a cold cache cost ``validate`` of a plugin
    study 5 s and ``trim`` 3.4 s of compiling for work of well under a second on the Python path."""
    if (given := _given()) is not None:
        return given
    if any_cached():
        return Choice(COMPILED, 0, 0, 0.0, 0.0, "the compile cache holds the shared kernels")
    return Choice(PYTHON, 0, 0, 0.0, COMPILE_S, "an empty compile cache, and nothing long to fly")


def batch_in_parallel(layout, steps: int, threads: int) -> bool:
    """Whether a batch's group of ``layout`` (``steps`` control steps over all its rows) flies
    its rows over ``threads`` numba threads in the parallel loop ``fly_batch``, rather than one
    after another through the compiled single-run loop ``fly_reduced`` (the same code: bitwise
    the same rows, tests/test_batch.py).

    [choice] In parallel with more than one thread when that loop has flown compiled with this
    cache (its marker), or when flying the rows in order would cost more than compiling it:
    ``steps`` x :data:`COMPILED_US` x (1 - 1 / ``threads``) > :data:`BATCH_COMPILE_S` (about
    180 runs of 140 s on two threads). A campaign's local workers have one thread each, so
    their batches never compile the parallel loop.
    """
    if threads <= 1:
        return False
    if is_cached(layout, BATCH):
        return True
    return steps * COMPILED_US["reduced"] * 1e-6 * (1.0 - 1.0 / threads) > BATCH_COMPILE_S


def enter(choice: Choice) -> None:
    """Put this process on ``choice``'s tier (:func:`mfv_jsb.jit.use_python`)."""
    jit.use_python(choice.tier == PYTHON)


def warm(specs: Iterable, progress=None) -> int:
    """Compile the loops of ``specs`` (one 0 s run per loop and plant, compiled); how many.

    ``progress(i, n, label)`` is called before each.
    """
    from dataclasses import replace

    from mfv_jsb.loop.simulate import layout_of, run
    from mfv_jsb.vehicle.aero import aircraft_data

    jit.use_python(False)
    todo: dict[tuple, object] = {}
    for spec in specs:
        todo.setdefault((layout_of(spec), spec.plant), spec)
    aero = aircraft_data()
    for i, ((_, plant), spec) in enumerate(todo.items()):
        if progress is not None:
            progress(i, len(todo), f"{spec.controller} [{plant}]")
        run(replace(spec, duration_s=0.0), aero)
    return len(todo)
