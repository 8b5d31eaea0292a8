"""Lateral-directional modes: the (beta, p, r, phi) state matrix, its modes, the Navion's book values.

The state matrix is assembled by hand from dimensional stability derivatives (the check on
JSBSim's own ``FGLinearization``, :mod:`mfv_jsb.studies.modes`), and its eigenvalues are named
Dutch roll (the oscillatory pair), roll subsidence (the fast real root) and spiral (the slow one).

Book values: Nelson, *Flight Stability and Automatic Control*, 2nd ed. (McGraw-Hill, 1998),
Chapter 5 (lateral motion, stick fixed), the worked example on the general aviation airplane
(the Navion of App. B): its lateral dimensional derivatives and roots at the App. B flight
condition, sea level, u0 = 176 ft/s, W = 2750 lb, Ixz = 0. [choice] The example's number and
page could not be checked against a copy here; the roots are reproduced from the book's own
dimensional derivatives to three digits (``tests/test_modes_lateral.py``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from mfv_jsb.vehicle import aerogen, units

__all__ = [
    "LATERAL_MODES",
    "LATERAL_STATE",
    "NELSON_DERIVATIVES",
    "NELSON_ROOTS",
    "NELSON_V",
    "LateralDerivatives",
    "dimensional_derivatives",
    "lateral_matrix",
    "lateral_modes",
    "name_lateral_roots",
    "navion_matrix",
]

#: State order of the lateral matrices (rad, rad/s, rad/s, rad); psi is neutral and left out.
LATERAL_STATE = ("beta", "p", "r", "phi")
#: Lateral-directional modes, fastest real root second.
LATERAL_MODES = ("dutch_roll", "roll_subsidence", "spiral")


@dataclass(frozen=True, slots=True)
class LateralDerivatives:
    """Dimensional lateral stability derivatives (Nelson's notation, Ixz = 0).

    ``Y_*``: side force per unit mass (m/s^2 per rad, m/s per rad/s); ``L_*``, ``N_*``: rolling
    and yawing moment over Ixx, Izz (1/s^2 per rad of beta, 1/s per rad/s of p, r).
    """

    Y_beta: float
    Y_p: float
    Y_r: float
    L_beta: float
    L_p: float
    L_r: float
    N_beta: float
    N_p: float
    N_r: float


#: The book's flight condition: u0 = 176 ft/s at sea level (rho = 0.002377 slug/ft^3, the
#: standard atmosphere's).
NELSON_V = 176.0 * units.FT_TO_M
#: The book's dimensional derivatives at that condition (Y_beta = -45.72 ft/s^2; Y_p = Y_r = 0).
NELSON_DERIVATIVES = LateralDerivatives(
    Y_beta=-45.72 * units.FT_TO_M, Y_p=0.0, Y_r=0.0,
    L_beta=-15.97, L_p=-8.4, L_r=2.19,
    N_beta=4.49, N_p=-0.35, N_r=-0.76)
#: The book's roots (1/s): spiral, roll subsidence, Dutch roll (upper half-plane root).
NELSON_ROOTS = {"spiral": -0.0088, "roll_subsidence": -8.435, "dutch_roll": complex(-0.487, 2.335)}


def dimensional_derivatives(coefficients: Mapping[str, float], rho: float, V: float, S: float,
                            b: float, mass: float, Ixx: float, Izz: float) -> LateralDerivatives:
    """Dimensional derivatives from the non-dimensional ones (Nelson's definitions, Ch. 5).

    Parameters
    ----------
    coefficients
        ``CY_beta, Cl_beta, Cl_p, Cl_r, Cn_beta, Cn_p, Cn_r`` (per rad; rates normalised by
        b / 2V); ``CY_p`` and ``CY_r`` default to 0 (the Navion has none).
    rho, V, S, b, mass, Ixx, Izz
        Air density (kg/m^3), airspeed (m/s), reference area (m^2) and span (m), mass (kg),
        roll and yaw moments of inertia (kg m^2).
    """
    c = dict(coefficients)
    qS = 0.5 * rho * V * V * S
    rate = b / (2.0 * V)
    return LateralDerivatives(
        Y_beta=qS * c["CY_beta"] / mass, Y_p=qS * c.get("CY_p", 0.0) * rate / mass,
        Y_r=qS * c.get("CY_r", 0.0) * rate / mass,
        L_beta=qS * b * c["Cl_beta"] / Ixx, L_p=qS * b * c["Cl_p"] * rate / Ixx,
        L_r=qS * b * c["Cl_r"] * rate / Ixx,
        N_beta=qS * b * c["Cn_beta"] / Izz, N_p=qS * b * c["Cn_p"] * rate / Izz,
        N_r=qS * b * c["Cn_r"] * rate / Izz)


def lateral_matrix(d: LateralDerivatives, V: float, g: float, alpha0: float = 0.0,
                   theta0: float = 0.0) -> np.ndarray:
    """4x4 A of (beta, p, r, phi) about wings-level flight, body axes at angle of attack ``alpha0``.

    beta' = Y_beta/V beta + (Y_p/V + sin alpha0) p + (Y_r/V - cos alpha0) r + g cos(theta0)/V phi,
    p' = L_beta beta + L_p p + L_r r, r' = N_beta beta + N_p p + N_r r, phi' = p + tan(theta0) r
    (v' = Y/m + g cos(theta) sin(phi) + p w - r u with u, w = V cos, V sin alpha0; Ixz = 0).
    ``alpha0 = theta0 = 0`` gives Nelson's stability-axis matrix in level flight.
    """
    sa, ca = math.sin(alpha0), math.cos(alpha0)
    return np.array([
        [d.Y_beta / V, d.Y_p / V + sa, d.Y_r / V - ca, g * math.cos(theta0) / V],
        [d.L_beta, d.L_p, d.L_r, 0.0],
        [d.N_beta, d.N_p, d.N_r, 0.0],
        [0.0, 1.0, math.tan(theta0), 0.0],
    ])


def navion_matrix(V: float, rho: float, g: float, alpha0: float = 0.0, theta0: float = 0.0,
                  inputs: aerogen.AeroInputs = aerogen.INPUTS) -> np.ndarray:
    """:func:`lateral_matrix` of the Navion's derivatives, mass and geometry (the aircraft's at xi = 0).

    The coefficients, S_w, b0, mass, Ixx and Izz are the table generator's sourced inputs
    (Nelson App. B), not read back from the XML: the check on JSBSim is then independent of it.

    Nelson's derivatives are stability-axis values; the aircraft (``aero/mfv/stability-axes-on``
    = 1, :data:`mfv_jsb.vehicle.aerogen.STABILITY_AXES_ON`) applies them as such at its angle of
    attack ``alpha0``, with a body-diagonal inertia (Ixx, Izz, Ixz = 0). In body axes at
    ``alpha0``: the stability-axis rates are (p_s, r_s) = R^T (p, r) and the body moments
    (L, N) = R (L_s, N_s), R = [[cos a, -sin a], [sin a, cos a]]; the side force is Nelson's
    C_Y_beta (body y is stability y). ``alpha0 = theta0 = 0`` is the book's model (stability axes).
    """
    names = ("CY_beta", "Cl_beta", "Cl_p", "Cl_r", "Cn_beta", "Cn_p", "Cn_r")
    coefficients = {n: getattr(inputs, n).value for n in names}
    # unit inertia: L_*, N_* are the stability-axis moments themselves, per unit state
    m = dimensional_derivatives(coefficients, rho, V, inputs.S_w.value, inputs.b0.value,
                                inputs.mass.value, 1.0, 1.0)
    ca, sa = math.cos(alpha0), math.sin(alpha0)
    R = np.array([[ca, -sa], [sa, ca]])
    to_stability = np.eye(3)
    to_stability[1:, 1:] = R.T                       # (beta, p_s, r_s) of (beta, p, r)
    moments = R @ np.array([[m.L_beta, m.L_p, m.L_r], [m.N_beta, m.N_p, m.N_r]]) @ to_stability
    (Lb, Lp, Lr), (Nb, Np, Nr) = moments / np.array([[inputs.Ixx.value], [inputs.Izz.value]])
    d = LateralDerivatives(m.Y_beta, m.Y_p, m.Y_r, Lb, Lp, Lr, Nb, Np, Nr)
    return lateral_matrix(d, V, g, alpha0, theta0)


def _half_or_double(real_part: float) -> float:
    """Time (s) for the amplitude to halve (stable) or double (unstable): ln 2 / |real part|."""
    return math.log(2.0) / abs(real_part) if real_part else math.inf


def _real_mode(e: float) -> dict[str, float | bool]:
    return {"eigenvalue": e, "stable": e < 0.0, "time_constant_s": 1.0 / abs(e),
            "time_to_half_or_double_s": _half_or_double(e)}


def lateral_modes(A: np.ndarray) -> dict[str, dict[str, float | bool]]:
    """Dutch roll, roll subsidence and spiral of A's (beta, p, r, phi) block.

    Parameters
    ----------
    A
        At least 4x4, states ordered :data:`LATERAL_STATE`.

    Returns
    -------
    dict
        ``dutch_roll``: ``eigenvalue_real``, ``eigenvalue_imag`` (1/s), ``omega_rad_s``,
        ``zeta``, ``period_s`` (2 pi / damped frequency), ``stable``,
        ``time_to_half_or_double_s`` (of the amplitude: ln 2 / |real part|);
        ``roll_subsidence`` (the real root of larger magnitude) and ``spiral`` (the smaller):
        ``eigenvalue``, ``stable``, ``time_constant_s`` (1 / |eigenvalue|),
        ``time_to_half_or_double_s``.

    Raises
    ------
    ValueError
        If the block has not one oscillatory pair and two real roots (e.g. a coupled
        roll-spiral oscillation): the modes cannot be named then.
    """
    return name_lateral_roots(np.linalg.eigvals(np.asarray(A, dtype=float)[:4, :4]))


def name_lateral_roots(roots: Sequence[complex]) -> dict[str, dict[str, float | bool]]:
    """:func:`lateral_modes` from the four roots themselves (e.g. a book's), conjugates included."""
    ev = np.asarray(roots, dtype=complex)
    tiny = 1e-12 * max(1.0, float(np.abs(ev).max()))
    upper = [e for e in ev if e.imag > tiny]
    real = sorted((float(e.real) for e in ev if abs(e.imag) <= tiny), key=abs)
    if len(upper) != 1 or len(real) != 2 or 0.0 in real:
        raise ValueError("expected one oscillatory (Dutch roll) and two non-zero real "
                         f"(roll, spiral) lateral modes, eigenvalues {ev}")
    dr = upper[0]
    spiral, roll = real
    return {
        "dutch_roll": {"eigenvalue_real": float(dr.real), "eigenvalue_imag": float(dr.imag),
                       "omega_rad_s": float(abs(dr)), "zeta": float(-dr.real / abs(dr)),
                       "period_s": 2.0 * math.pi / float(dr.imag), "stable": bool(dr.real < 0.0),
                       "time_to_half_or_double_s": _half_or_double(float(dr.real))},
        "roll_subsidence": _real_mode(roll),
        "spiral": _real_mode(spiral),
    }
