"""The Python API: load a study, fly a run on either plant, read its result, trim.

    import mfv_jsb
    study = mfv_jsb.load_study("scenarios/scenario2.yaml")
    result = mfv_jsb.fly(study.runs[2], plant="reduced")
    result.status, result.metrics["max_abs_e1_deg"], result.table()["theta_deg"]

Everything here is a thin layer over the modules the command line uses
(:func:`mfv_jsb.studies.scenario.load_study`, :func:`mfv_jsb.loop.simulate.run`,
:func:`mfv_jsb.studies.study.metrics_of`, the plants' trims), so a result is the one
``mfv-jsb run`` would write. Import it as ``mfv_jsb`` (its names are loaded on first use).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from mfv_jsb.loop.simulate import Event, RunResult, RunSpec
from mfv_jsb.studies.scenario import Study
from mfv_jsb.vehicle.model import Trim

Plant = Literal["jsbsim", "reduced"]


def load_study(path: str | Path, plant: Plant | None = None) -> Study:
    """Read and validate a scenario file.

    Parameters
    ----------
    path
        A scenario YAML (``scenarios/*.yaml``).
    plant
        Override every run's plant (``"jsbsim"`` or ``"reduced"``).

    Returns
    -------
    Study
        ``.name``, ``.runs`` (one :class:`~mfv_jsb.loop.simulate.RunSpec` per run), ``.seed``.

    Raises
    ------
    ScenarioError
        A malformed file (one line: file, field, problem, YAML line).
    """
    from mfv_jsb.studies.scenario import load_study as _load
    return _load(Path(path), plant_override=plant)


@dataclass(frozen=True)
class Result:
    """One flown run: its status, metrics, events and logged time series.

    Attributes
    ----------
    run
        The closed loop's :class:`~mfv_jsb.loop.simulate.RunResult` (spec, trim, series, ...).
    metrics
        What ``metrics.json`` holds (:func:`mfv_jsb.results.metrics.compute_metrics`).
    """

    run: RunResult
    metrics: dict[str, Any]

    @property
    def spec(self) -> RunSpec:
        """The run description flown."""
        return self.run.spec

    @property
    def status(self) -> str:
        """``ok``; ``breached`` (flown to the end through a funnel breach); or why it stopped."""
        return self.run.status

    @property
    def ok(self) -> bool:
        """True when the run flew its whole duration without a funnel breach."""
        return self.run.ok

    @property
    def message(self) -> str:
        """How the run ended, in words."""
        return self.run.message

    @property
    def events(self) -> tuple[Event, ...]:
        """Fault onsets, limits reached, breaches, the stop: ``(t, kind, detail)``."""
        return self.run.events

    def table(self) -> dict[str, np.ndarray]:
        """The logged time series as plain arrays, one per column: every column of
        ``timeseries.csv``, in its order (the contract columns, then the controller's own logged
        outputs and any realism or lateral columns)."""
        return {c: v.copy() for c, v in self.run.series.items()}

    def to_dataframe(self):
        """The logged time series as a ``pandas.DataFrame`` (columns as :meth:`table`).

        Raises
        ------
        ImportError
            pandas is not installed (it is optional: ``pip install pandas``; :meth:`table`
            needs nothing).
        """
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("to_dataframe needs pandas (pip install pandas); "
                              "Result.table() gives the same columns as numpy arrays") from None
        return pd.DataFrame(self.table())


def fly(spec: RunSpec, plant: Plant | None = None) -> Result:
    """Fly one run.

    Parameters
    ----------
    spec
        A run description, e.g. ``load_study(path).runs[i]``.
    plant
        Fly it on this plant instead of its own (``"jsbsim"``: the 6-DOF JSBSim aircraft,
        ``"reduced"``: the paper's Eq. 1 model).

    Returns
    -------
    Result
    """
    if plant is not None:
        spec = dataclasses.replace(spec, plant=plant)
    from mfv_jsb.loop.simulate import run
    from mfv_jsb.studies.study import metrics_of
    result = run(spec)
    return Result(result, metrics_of(result))


def trim(V: float = 50.0, h: float = 3000.0, xi: float = 0.0, gamma_deg: float = 0.0,
         plant: Plant = "reduced") -> Trim:
    """Trim the vehicle in steady flight (as ``mfv-jsb trim``).

    Parameters
    ----------
    V, h, xi, gamma_deg
        Airspeed [m/s], altitude [m], span deformation in [0, 1], flight-path angle [deg].
    plant
        ``"reduced"`` (the paper's model) or ``"jsbsim"`` (JSBSim's own accelerations).

    Returns
    -------
    Trim
        ``alpha``, ``theta``, ``delta_e`` [rad], ``throttle``; ``as_dict()`` in degrees.

    Raises
    ------
    TrimError
        No trim exists there (say, below stall or beyond full throttle).
    """
    gamma = math.radians(gamma_deg)
    if plant == "jsbsim":
        from mfv_jsb.plants import jsbsim
        return jsbsim.trim(V, h, xi, gamma)
    from mfv_jsb.vehicle.aero import load_aircraft
    from mfv_jsb.vehicle.model import ReducedModel
    return ReducedModel(load_aircraft()).trim(V, h, xi, gamma)


def linearize(plant: Plant = "reduced", V: float = 50.0, h: float = 3000.0, xi: float = 0.0,
              axes: Literal["longitudinal", "lateral"] = "longitudinal", g: float | None = None):
    """A plant linearised about its level trim as a python-control ``StateSpace`` (named states,
    inputs and outputs, SI units in the names); needs ``pip install 'mfv-jsb[control]'``.

    See :func:`mfv_jsb.studies.statespace.linearize` for the parameters: ``plant`` ``"reduced"``
    (paper Eq. 1) or ``"jsbsim"`` (FGLinearization), ``axes`` ``"longitudinal"`` or
    ``"lateral"`` (JSBSim only); the eigenvalues are those ``mfv-jsb modes`` computes.
    """
    from mfv_jsb.studies.statespace import linearize as _linearize
    return _linearize(plant, V, h, xi, axes, g)


def completion(folder: str | Path) -> dict[str, Any] | None:
    """The completion record of a study or campaign folder, or None if it is not complete.

    A folder being written, interrupted or killed has none (``complete.json`` is written last).
    """
    from mfv_jsb.results.outdir import read_complete
    return read_complete(Path(folder))


__all__ = ["Result", "completion", "fly", "linearize", "load_study", "trim"]
