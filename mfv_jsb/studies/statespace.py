"""Both plants' linearisations as python-control ``StateSpace`` models (issue 24, item 2).

The same linearisations ``mfv-jsb modes`` compares (:mod:`mfv_jsb.studies.modes`): the
reduced model's Jacobians of paper Eq. 1 at its trim (:meth:`~mfv_jsb.vehicle.model.ReducedModel.linearise`),
and JSBSim's own ``FGLinearization`` at JSBSim's trim for the state matrix. FGLinearization's
input matrix is about JSBSim's stock inputs, which this aircraft does not read (modes module
docstring), so JSBSim's B is taken here by central differences of JSBSim's own accelerations
in the aircraft's inputs (``fcs/mfv/*``), each evaluated by ``run_ic`` at the trim.

python-control is an optional dependency: ``pip install 'mfv-jsb[control]'`` (or ``pip install
control``); everything else here needs only numpy.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Literal

import numpy as np

from mfv_jsb.vehicle import units

__all__ = ["INPUTS", "STATES", "linearize", "matrices"]

#: State names (SI units in the name) per axes; the outputs are the states (C = I, D = 0).
STATES = {"longitudinal": ("V_m_s", "alpha_rad", "theta_rad", "q_rad_s", "h_m"),
          "lateral": ("beta_rad", "p_rad_s", "r_rad_s", "phi_rad")}
#: Input names per axes: elevator [rad] (positive trailing edge down), throttle [0..1];
#: aileron and rudder [rad] (the aircraft's ``fcs/mfv/aileron-rad``, ``fcs/mfv/rudder-rad``).
INPUTS = {"longitudinal": ("delta_e_rad", "throttle"), "lateral": ("delta_a_rad", "delta_r_rad")}
#: Central-difference steps of JSBSim's B: elevator, aileron, rudder [rad], throttle [-] (the trim's).
_STEP = {"delta_e_rad": 1e-5, "throttle": 1e-4, "delta_a_rad": 1e-5, "delta_r_rad": 1e-5}


def _control():
    """The python-control module, or ImportError saying how to install it (one line)."""
    try:
        import control
    except ImportError:
        raise ImportError("mfv_jsb.linearize needs python-control: pip install 'mfv-jsb[control]' "
                          "(or pip install control)") from None
    return control


def _check(plant: str, axes: str, V: float, xi: float) -> None:
    if plant not in ("reduced", "jsbsim"):
        raise ValueError(f"plant must be 'reduced' or 'jsbsim', got {plant!r}")
    if axes not in STATES:
        raise ValueError(f"axes must be 'longitudinal' or 'lateral', got {axes!r}")
    if plant == "reduced" and axes == "lateral":
        raise ValueError("the reduced model is longitudinal (paper Eq. 1): axes='lateral' needs plant='jsbsim'")
    if not (math.isfinite(V) and V > 0.0):
        raise ValueError(f"V must be a positive speed in m/s, got {V!r}")
    if not 0.0 <= xi <= 1.0:
        raise ValueError(f"xi must lie in [0, 1], got {xi!r}")


def _jsbsim_B(trim, axes: str) -> np.ndarray:
    """JSBSim's input matrix at ``trim``: central differences of its accelerations (SI) in each input."""
    from mfv_jsb.plants import jsbsim as jsb
    from mfv_jsb.vehicle import aerogen
    plant = jsb.JSBSimPlant()
    get = plant.props.get
    surface = {"delta_a_rad": aerogen.AILERON, "delta_r_rad": aerogen.RUDDER}

    def rates(name: str, value: float) -> np.ndarray:
        if name in surface:
            plant.set_condition(trim)
            plant.props.set(surface[name], value)
            plant.fdm.run_ic()
            # beta' = v' / V at beta = 0; p', r' from JSBSim; phi' = p + tan(theta) r (no input)
            return np.array([get("accelerations/vdot-ft_sec2") * units.FT_TO_M / trim.V,
                             get("accelerations/pdot-rad_sec2"), get("accelerations/rdot-rad_sec2"), 0.0])
        key = "delta_e" if name == "delta_e_rad" else "throttle"
        plant.set_condition(dataclasses.replace(trim, **{key: value}))
        Vd, ad, qd = jsb.longitudinal_rates(plant)
        return np.array([Vd, ad, 0.0, qd, 0.0])        # theta' = q and h' carry no input

    cols = []
    for name in INPUTS[axes]:
        u0 = 0.0 if name in surface else (trim.delta_e if name == "delta_e_rad" else trim.throttle)
        d = _STEP[name]
        cols.append((rates(name, u0 + d) - rates(name, u0 - d)) / (2.0 * d))
    return np.column_stack(cols)


def matrices(plant: Literal["reduced", "jsbsim"] = "reduced", V: float = 50.0, h: float = 3000.0,
             xi: float = 0.0, axes: Literal["longitudinal", "lateral"] = "longitudinal",
             g: float | None = None) -> tuple[np.ndarray, np.ndarray, Any]:
    """(A, B, trim) of :func:`linearize`, as numpy arrays (no python-control needed)."""
    _check(plant, axes, V, xi)
    if plant == "reduced":
        from mfv_jsb.vehicle.aero import aircraft_data
        from mfv_jsb.vehicle.model import G_PAPER, ReducedModel
        model = ReducedModel(aircraft_data(), g=G_PAPER if g is None else g)
        trim = model.trim(V, h, xi)
        A, B = model.linearise(trim)
        return A, B, trim
    if g is not None:
        raise ValueError("g is the reduced model's gravity; JSBSim has its own")
    from mfv_jsb.plants import jsbsim as jsb
    from mfv_jsb.studies.modes import jsbsim_linearisation
    trim = jsb.trim(V, h, xi)
    A_lon, A_lat, _ = jsbsim_linearisation(trim)
    A = A_lon if axes == "longitudinal" else A_lat
    return A, _jsbsim_B(trim, axes), trim


def linearize(plant: Literal["reduced", "jsbsim"] = "reduced", V: float = 50.0, h: float = 3000.0,
              xi: float = 0.0, axes: Literal["longitudinal", "lateral"] = "longitudinal",
              g: float | None = None):
    """A plant linearised about its level trim, as a python-control ``StateSpace``.

    Parameters
    ----------
    plant
        ``"reduced"``: the paper's Eq. 1 (central differences at its trim, the trim
        :func:`mfv_jsb.trim` gives); ``"jsbsim"``: JSBSim's own ``FGLinearization`` at JSBSim's
        trim (``mfv_jsb.trim(..., plant="jsbsim")``) for A, central differences of JSBSim's
        accelerations for B.
    V, h, xi
        Airspeed [m/s], altitude [m] and span deformation in [0, 1] of the level trim.
    axes
        ``"longitudinal"``: states ``V_m_s alpha_rad theta_rad q_rad_s h_m`` (V [m/s], alpha,
        theta [rad], q [rad/s], h [m]), inputs ``delta_e_rad throttle``; ``"lateral"`` (JSBSim
        only): states ``beta_rad p_rad_s r_rad_s phi_rad`` (sideslip [rad], body roll and yaw
        rates [rad/s], bank [rad]), inputs ``delta_a_rad delta_r_rad`` (aileron, rudder [rad]).
    g
        Gravity of the reduced model [m/s^2]; default the paper's 9.8, which the loop's reduced
        plant flies. ``mfv-jsb modes`` linearises it at JSBSim's effective gravity
        (:meth:`mfv_jsb.plants.jsbsim.JSBSimPlant.effective_gravity`): pass that to match it.

    Returns
    -------
    control.StateSpace
        ``x' = A x + B u``, ``y = x`` in deviations from the trim (SI), states, inputs and outputs
        named as above (outputs as the states); its eigenvalues are those ``mfv-jsb modes``
        computes at the same condition.

    Raises
    ------
    ImportError
        python-control is not installed (``pip install 'mfv-jsb[control]'``).
    ValueError
        An unknown plant or axes, the reduced model's lateral axes, V or xi out of range.
    mfv_jsb.vehicle.model.TrimError
        No trim there.
    """
    control = _control()
    A, B, _ = matrices(plant, V, h, xi, axes, g)
    n, m = B.shape
    states = list(STATES[axes])
    return control.ss(A, B, np.eye(n), np.zeros((n, m)), states=states, inputs=list(INPUTS[axes]),
                      outputs=states,
                      name=f"mfv_{plant}_{axes}_V{V:g}_h{h:g}_xi{xi:g}".replace(".", "_"))   # no '.' allowed
