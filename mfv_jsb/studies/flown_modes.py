"""The modes the JSBSim plant actually flies: a doublet from trim, its free response fitted.

The linear roots of :mod:`mfv_jsb.studies.modes` are those of the continuous equations; what a
run flies is JSBSim's discrete integration of them at the plant step. This module flies a small
rudder or elevator doublet from JSBSim's own trim on the default plant (its integrators and
frames, :class:`~mfv_jsb.plants.jsbsim.JSBSimPlant`) and fits the free response after the input
with a linear discrete-time map x[k+1] = Phi x[k] + c (least squares over every step, the
affine term absorbing the trim offset); the flown continuous roots are log(eig Phi) / dt. For a
linear response the fit is exact, so the roots measure the integration, not a curve shape.
(Tested in ``tests/test_flown_modes.py``; numbers in docs/modes.md.)
"""

from __future__ import annotations

import math
import numpy as np

from mfv_jsb.plants import jsbsim as jsb
from mfv_jsb.studies.lateral_modes import name_lateral_roots
from mfv_jsb.studies.modes import name_longitudinal_roots
from mfv_jsb.vehicle import units

__all__ = ["LATERAL_COLUMNS", "LONGITUDINAL_COLUMNS", "fit_roots", "fly_doublet", "flown_modes"]

#: What the lateral fit reads (beta, p, r, phi: the states of the linear lateral block).
LATERAL_COLUMNS = ("aero/beta-rad", "velocities/p-rad_sec", "velocities/r-rad_sec", "attitude/phi-rad")
#: What the longitudinal fit reads (V, alpha, theta, q, h). [choice] With h: the flown phugoid
#: feels the density gradient, which the printed 4x4 block leaves out (docs/modes.md).
LONGITUDINAL_COLUMNS = ("velocities/vt-fps", "aero/alpha-rad", "attitude/theta-rad",
                        "velocities/q-rad_sec", "position/h-sl-ft")


def fly_doublet(surface: str, amplitude_rad: float = math.radians(0.5), half_s: float = 1.0,
                duration_s: float = 20.0, dt: float = 0.01, V: float = 50.0, h: float = 3000.0,
                xi: float = 0.0, lateral_frames: str = "nelson") -> tuple[np.ndarray, np.ndarray]:
    """Fly a doublet (``+amplitude`` for ``half_s``, then ``-amplitude``, then 0) from JSBSim's trim.

    Parameters
    ----------
    surface
        ``"rudder"`` (logs :data:`LATERAL_COLUMNS`) or ``"elevator"`` (:data:`LONGITUDINAL_COLUMNS`).
    amplitude_rad, half_s, duration_s, dt
        The doublet and the flight; ``dt`` is the plant step.
    V, h, xi, lateral_frames
        The trim condition and the plant's frames (:class:`~mfv_jsb.plants.jsbsim.JSBSimPlant`).

    Returns
    -------
    t : numpy.ndarray
        Time after each step (s).
    x : numpy.ndarray
        ``(steps, columns)``, the properties after each step (JSBSim's units).
    """
    if surface not in ("rudder", "elevator"):
        raise ValueError(f"surface must be 'rudder' or 'elevator', got {surface!r}")
    trim = jsb.trim(V, h, xi)
    plant = jsb.JSBSimPlant(dt=dt, lateral_frames=lateral_frames)
    plant.reset(trim)
    cols = LATERAL_COLUMNS if surface == "rudder" else LONGITUDINAL_COLUMNS
    read = [plant.props.node(c).get_double_value for c in cols]
    steps = int(round(duration_s / dt))
    t, x = np.empty(steps), np.empty((steps, len(cols)))
    for k in range(steps):
        tk = k * dt
        u = amplitude_rad if tk < half_s else (-amplitude_rad if tk < 2.0 * half_s else 0.0)
        de, dr = (trim.delta_e, u) if surface == "rudder" else (trim.delta_e + u, 0.0)
        plant.set_lateral(0.0, dr, xi, xi)
        plant.step(de, trim.throttle, xi, 0.0, 0.0)
        t[k] = (k + 1) * dt
        x[k] = [r() for r in read]
    return t, x


def fit_roots(x: np.ndarray, dt: float) -> np.ndarray:
    """Continuous roots log(eig Phi) / dt of the least-squares map x[k+1] = Phi x[k] + c.

    Parameters
    ----------
    x
        ``(steps, n)`` samples of a free response at interval ``dt``.
    """
    x = np.asarray(x, dtype=float)
    scale = np.abs(x - x.mean(axis=0)).max(axis=0)
    z = (x - x.mean(axis=0)) / np.where(scale > 0.0, scale, 1.0)    # conditioning only
    before = np.vstack([z[:-1].T, np.ones(len(z) - 1)])
    phi = z[1:].T @ np.linalg.pinv(before)
    return np.log(np.linalg.eigvals(phi[:, :-1]).astype(complex)) / dt


def flown_modes(dt: float = 0.01, lateral_frames: str = "nelson", V: float = 50.0, h: float = 3000.0,
                xi: float = 0.0, settle_s: float = 2.5) -> dict[str, dict]:
    """The Dutch roll, roll, spiral, short period and phugoid the default plant flies at ``dt``.

    A 0.5-deg rudder doublet (20 s) and a 0.5-deg elevator doublet (150 s, for the phugoid),
    both fitted from ``settle_s`` on (the doublets end at 2 s).

    Returns
    -------
    dict
        ``lateral``: :func:`~mfv_jsb.studies.lateral_modes.name_lateral_roots` of the rudder
        doublet; ``longitudinal``: {``short_period``, ``phugoid``: {``omega_rad_s``, ``zeta``}}.
    """
    t, x = fly_doublet("rudder", dt=dt, V=V, h=h, xi=xi, lateral_frames=lateral_frames)
    lateral = name_lateral_roots(list(fit_roots(x[t >= settle_s], dt)))
    t, x = fly_doublet("elevator", duration_s=150.0, dt=dt, V=V, h=h, xi=xi, lateral_frames=lateral_frames)
    x = x * np.array([units.FT_TO_M, 1.0, 1.0, 1.0, units.FT_TO_M])
    return {"lateral": lateral, "longitudinal": name_longitudinal_roots(fit_roots(x[t >= settle_s], dt))}

