"""The paper's reduced longitudinal model (Eq. 1), its subsystems (Eqs. 10-13), trim and linearisation.

State x = (V [m/s], alpha [rad], theta [rad], q [rad/s], h [m]); inputs u = (delta_e [rad],
throttle [-]). The coefficients come from the aircraft XML through :class:`mfv_jsb.vehicle.aero.AeroData`
(the tables JSBSim flies), the density from :mod:`mfv_jsb.vehicle.atmosphere` (JSBSim's US 1976).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from collections.abc import Mapping
from typing import NamedTuple

import numpy as np

from mfv_jsb.realism.turbulence import air_relative
from mfv_jsb.vehicle.aero import AeroData, coefficients_kernel
from mfv_jsb.vehicle.atmosphere import density, density_kernel
from mfv_jsb.jit import block, kernel
from mfv_jsb.memo import remembered

#: Gravity of the paper's model (Table 3). JSBSim uses its own WGS84 gravity; see
#: :meth:`mfv_jsb.plants.jsbsim.JSBSimPlant.effective_gravity` to match it.
G_PAPER = 9.8
#: Elevator travel (rad) a trim may use: the actuator limit of paper-model.md section 4 [choice].
ELEVATOR_LIMIT = math.radians(20.0)


class Subsystems(NamedTuple):
    """Paper Eqs. 10-13: theta'' = f1 + g1 delta_e + d1, V' = f2 + g2 throttle + d2 (SI)."""

    f1: float
    g1: float
    f2: float
    g2: float


@dataclass(frozen=True, slots=True)
class Trim:
    """A trimmed flight condition (SI, radians)."""

    V: float
    h: float
    xi: float
    gamma: float
    alpha: float
    theta: float
    delta_e: float
    throttle: float

    def state(self) -> tuple[float, float, float, float, float]:
        """(V, alpha, theta, q = 0, h)."""
        return (self.V, self.alpha, self.theta, 0.0, self.h)

    def as_dict(self) -> dict[str, float]:
        """The trim in the units the command line prints (degrees, throttle fraction)."""
        return {"alpha_deg": math.degrees(self.alpha), "theta_deg": math.degrees(self.theta),
                "elevator_deg": math.degrees(self.delta_e), "throttle": self.throttle}


class TrimError(ValueError):
    """No trim exists at the requested condition (the message says why)."""


#: The model's parameter block (offsets from the block start); the k_* are multiplicative
#: uncertainty factors on the tables (1 = nominal), for the plant of a Monte Carlo run.
MODEL_FIELDS = ("mass", "g", "thrust_max", "S_w", "c_I", "half_c",
                "k_CL", "k_CD", "k_Cm", "k_CL_de", "k_CD_de", "k_Cm_de")
(M_MASS, M_G, M_THRUST, M_S, M_C_I, M_HALF_C,
 K_CL, K_CD, K_CM, K_CL_DE, K_CD_DE, K_CM_DE) = range(len(MODEL_FIELDS))
#: Names of the uncertainty factors a model accepts (``scales``), in block order.
SCALE_NAMES = ("CL", "CD", "Cm", "CL_de", "CD_de", "Cm_de")


def model_block(aero: AeroData, g: float = G_PAPER, scales: Mapping[str, float] | None = None
                ) -> tuple[float, ...]:
    """The MODEL_FIELDS values of the model with tables ``aero``, gravity ``g`` and ``scales``."""
    scales = dict(scales or {})
    unknown = set(scales) - set(SCALE_NAMES)
    if unknown:
        raise ValueError(f"unknown model scale(s) {sorted(unknown)}; valid: {', '.join(SCALE_NAMES)}")
    k = [scales.get(name, 1.0) for name in SCALE_NAMES]
    return block(MODEL_FIELDS, (aero.mass, g, aero.thrust_max, aero.S_w, aero.c_A / aero.Iyy,
                                0.5 * aero.c_A, *k))


@kernel(inline=True)
def scaled_coefficients(A: np.ndarray, p: np.ndarray, o: int, alpha: float, xi: float):
    """The tables' coefficients at (alpha, xi) with the model's uncertainty factors applied."""
    CL, CD, Cm, CL_de, CL_q, CL_ad, CD_de, Cm_de, Cm_q, Cm_ad = coefficients_kernel(A, alpha, xi)
    return (CL * p[o + K_CL], CD * p[o + K_CD], Cm * p[o + K_CM], CL_de * p[o + K_CL_DE], CL_q,
            CL_ad, CD_de * p[o + K_CD_DE], Cm_de * p[o + K_CM_DE], Cm_q, Cm_ad)


@kernel
def terms_kernel(A: np.ndarray, p: np.ndarray, o: int, V: float, alpha: float, theta: float,
                 q: float, h: float, xi: float, throttle: float):
    """Everything Eq. 1 needs that does not multiply delta_e, for the model block ``p[o:]``.

    Returns (QS, Vdot0, dVdot_dde, alphadot0, dalphadot_dde, qdot0, dqdot_dde).
    """
    # Still air: the air-relative speed and angle of attack are the inertial ones (rotation 0),
    # where rotated_terms_kernel's Eq. 1 reduces exactly (cos 0 = 1, sin 0 = 0) to the plain form.
    # [choice] The rotation's sine and cosine passed as the constants they are (the same numbers
    # as sin(alpha - alpha), cos(alpha - alpha)) into the inlined kernel, where they fold
    # (:func:`_rotated` drops the rotation's terms): the reduced batch flies as fast as with a
    # separate still-air formula (benchmarks/compare_revisions.py --quantity batch_cpu).
    return rotated_terms_kernel(A, p, o, V, alpha, theta, q, h, xi, throttle, V, alpha, 0.0, 1.0)


@kernel
def derivatives_kernel(A: np.ndarray, p: np.ndarray, o: int, V: float, alpha: float, theta: float,
                       q: float, h: float, delta_e: float, throttle: float, xi: float,
                       d1: float, d2: float):
    """(V', alpha', theta', q', h') of Eq. 1 with the disturbances of Eqs. 10-13."""
    _, Vd0, dVd, ad0, dad, qd0, dqd = terms_kernel(A, p, o, V, alpha, theta, q, h, xi, throttle)
    return (Vd0 + dVd * delta_e + d2, ad0 + dad * delta_e, q, qd0 + dqd * delta_e + d1,
            V * math.sin(theta - alpha))


@kernel
def air_terms_kernel(A: np.ndarray, p: np.ndarray, o: int, V: float, alpha: float, theta: float,
                     q: float, h: float, xi: float, throttle: float, V_a: float, alpha_a: float):
    """:func:`terms_kernel` in wind: the aerodynamics at the air-relative speed ``V_a`` and angle
    of attack ``alpha_a`` (:func:`mfv_jsb.realism.turbulence.air_relative`), lift and drag
    rotated by alpha_a - alpha into Eq. 1's inertial flight-path axes (lift L, drag D along
    the air-relative velocity: -D cos d + L sin d along V, L cos d + D sin d normal to it).
    [choice] The alpha-rate terms take the inertial alpha' (the wind's rate is not modelled).

    Returns (QS, Vdot0, dVdot_dde, alphadot0, dalphadot_dde, qdot0, dqdot_dde), affine in delta_e.
    """
    return rotated_terms_kernel(A, p, o, V, alpha, theta, q, h, xi, throttle, V_a, alpha_a,
                                math.sin(alpha_a - alpha), math.cos(alpha_a - alpha))


@kernel(inline=True)
def _rotated(a: float, b: float, sd: float, cd: float) -> float:
    """``a cos d + b sin d``; exactly ``a`` without a rotation (``sd`` = 0), so that a constant
    ``sd`` = 0 folds the term ``b`` away (``0 * b`` does not fold: it is NaN for an infinite b)."""
    return a if sd == 0.0 else cd * a + sd * b


@kernel(inline=True)
def rotated_terms_kernel(A: np.ndarray, p: np.ndarray, o: int, V: float, alpha: float, theta: float,
                         q: float, h: float, xi: float, throttle: float, V_a: float, alpha_a: float,
                         sd: float, cd: float):
    """:func:`air_terms_kernel` given the sine and cosine of the rotation alpha_a - alpha."""
    CL, CD, Cm, CL_de, CL_q, CL_ad, CD_de, Cm_de, Cm_q, Cm_ad = scaled_coefficients(A, p, o, alpha_a, xi)
    m, g = p[o + M_MASS], p[o + M_G]
    QS = 0.5 * density_kernel(h) * V_a * V_a * p[o + M_S]
    ci2v = p[o + M_HALF_C] / V_a
    T = p[o + M_THRUST] * throttle
    sa, ca = math.sin(alpha), math.cos(alpha)
    gamma = theta - alpha
    # alpha' (Eq. 1) with the normal force L cos d + D sin d; the lift's alpha-rate term solved exactly.
    den = 1.0 + QS * cd * CL_ad * ci2v / (m * V)
    adot0 = (q - (T * sa + QS * _rotated(CL + CL_q * ci2v * q, CD, sd, cd)) / (m * V)
             + g * math.cos(gamma) / V) / den
    dadot = -QS * _rotated(CL_de, CD_de, sd, cd) / (m * V) / den
    # V' (Eq. 1) with the path force -D cos d + L sin d.
    Vdot0 = (T * ca + QS * _rotated(-CD, CL + CL_q * ci2v * q + CL_ad * ci2v * adot0, sd, cd)) / m \
        - g * math.sin(gamma)
    dVdot = QS * _rotated(-CD_de, CL_de + CL_ad * ci2v * dadot, sd, cd) / m
    k = QS * p[o + M_C_I]
    qdot0 = k * (Cm + ci2v * (Cm_q * q + Cm_ad * adot0))
    dqdot = k * (Cm_de + ci2v * Cm_ad * dadot)
    return QS, Vdot0, dVdot, adot0, dadot, qdot0, dqdot


@kernel(inline=True)
def wind_derivatives_kernel(A: np.ndarray, p: np.ndarray, o: int, V: float, alpha: float,
                            theta: float, q: float, h: float, delta_e: float, throttle: float,
                            xi: float, d1: float, d2: float, w_north: float, w_down: float):
    """:func:`derivatives_kernel` in the wind (w_north, w_down) [m/s] (exactly it in still air)."""
    if w_north == 0.0 and w_down == 0.0:
        return derivatives_kernel(A, p, o, V, alpha, theta, q, h, delta_e, throttle, xi, d1, d2)
    V_a, alpha_a = air_relative(V, alpha, theta, w_north, w_down)
    _, Vd0, dVd, ad0, dad, qd0, dqd = air_terms_kernel(A, p, o, V, alpha, theta, q, h, xi,
                                                       throttle, V_a, alpha_a)
    return (Vd0 + dVd * delta_e + d2, ad0 + dad * delta_e, q, qd0 + dqd * delta_e + d1,
            V * math.sin(theta - alpha))


@kernel
def subsystems_kernel(A: np.ndarray, p: np.ndarray, o: int, V: float, alpha: float, theta: float,
                      q: float, h: float, xi: float, delta_e: float, throttle: float):
    """(f1, g1, f2, g2) of Eqs. 10-13 (see :meth:`ReducedModel.subsystems`)."""
    _, Vd0, dVd, _, _, qd0, dqd = terms_kernel(A, p, o, V, alpha, theta, q, h, xi, throttle)
    g2 = p[o + M_THRUST] * math.cos(alpha) / p[o + M_MASS]
    f2 = Vd0 - g2 * throttle + dVd * delta_e
    return qd0, dqd, f2, g2


class ReducedModel:
    """Paper Eq. 1 with the aircraft's tables.

    Parameters
    ----------
    aero
        Tables and mass properties read from the aircraft XML.
    g
        Gravity (m/s^2). The paper's 9.8 by default; pass JSBSim's effective local gravity to
        compare the two plants term by term.
    scales
        Multiplicative factors on the tables, by :data:`SCALE_NAMES` (default all 1): model
        uncertainty for a plant, never for the controller's design model.

    Notes
    -----
    The model holds no run state: every method is a function of its arguments.
    [choice] C_m carries the pitch-damping and alpha-rate terms of the tables, and C_L the
    pitch-rate and alpha-rate terms, so that the model and JSBSim integrate the same forces.
    """

    def __init__(self, aero: AeroData, g: float = G_PAPER,
                 scales: Mapping[str, float] | None = None) -> None:
        self.aero = aero
        self.g = g
        #: The MODEL_FIELDS block the kernels read.
        self.params = np.array(model_block(aero, g, scales))
        self._m = aero.mass
        self._T = aero.thrust_max
        self._S = aero.S_w

    # ------------------------------------------------------------------ Eq. 1

    def _terms(self, V: float, alpha: float, theta: float, q: float, h: float, xi: float,
               throttle: float) -> tuple[float, ...]:
        """Everything Eq. 1 needs that does not multiply delta_e.

        Returns (QS, Vdot0, dVdot_dde, alphadot0, dalphadot_dde, qdot0, dqdot_dde).
        """
        return terms_kernel(self.aero.packed, self.params, 0, float(V), float(alpha),
                            float(theta), float(q), float(h), float(xi), float(throttle))

    def coefficients(self, alpha: float, xi: float) -> tuple[float, ...]:
        """The tables' coefficients at (alpha, xi) with this model's ``scales`` applied."""
        return scaled_coefficients(self.aero.packed, self.params, 0, float(alpha), float(xi))

    def derivatives(self, x: tuple[float, ...], u: tuple[float, float], xi: float,
                    d: tuple[float, float] = (0.0, 0.0)) -> tuple[float, float, float, float, float]:
        """State derivative (V', alpha', theta', q', h') of paper Eq. 1.

        Parameters
        ----------
        x
            (V, alpha, theta, q, h).
        u
            (delta_e [rad], throttle [-]).
        xi
            Span deformation in [0, 1].
        d
            Disturbances (d1 on theta'' [rad/s^2], d2 on V' [m/s^2]), paper Eqs. 10-13.
        """
        V, alpha, theta, q, h = (float(v) for v in x)
        return derivatives_kernel(self.aero.packed, self.params, 0, V, alpha, theta, q, h,
                                  float(u[0]), float(u[1]), float(xi), float(d[0]), float(d[1]))

    def subsystems(self, x: tuple[float, ...], xi: float, delta_e: float, throttle: float) -> Subsystems:
        """f1, g1, f2, g2 of paper Eqs. 10-13 at state ``x`` (SI).

        theta'' = q' is affine in delta_e; f1 and g1 are its offset and slope exactly (the
        alpha-rate term included). ``throttle`` enters f1 only through T sin(alpha) in alpha'
        and ``delta_e`` enters f2 only through C_D_de: [choice] the closed loop passes the
        inputs of the previous control step for these cross terms (paper Remark 1 computes
        the attitude law first).
        """
        V, alpha, theta, q, h = (float(v) for v in x)
        return Subsystems(*subsystems_kernel(self.aero.packed, self.params, 0, V, alpha, theta,
                                             q, h, float(xi), float(delta_e), float(throttle)))

    # ------------------------------------------------------------------ trim

    def trim(self, V: float, h: float, xi: float, gamma: float = 0.0) -> Trim:
        """Steady straight flight at speed ``V``, altitude ``h``, flight-path angle ``gamma`` (rad).

        With q = 0, alpha' = 0: C_m = 0 fixes delta_e, V' = 0 fixes the thrust, and the root of
        alpha' = 0 in alpha (searched in the linear lift range, lowest root) closes the trim.

        Raises
        ------
        TrimError
            If no alpha in the linear range balances lift, or the trim needs a throttle outside
            [0, 1] or an elevator beyond +-20 deg.
        """
        if V <= 0.0:
            raise TrimError(f"trim needs a positive speed, got V = {V} m/s")
        if not 0.0 <= xi <= 1.0:
            raise TrimError(f"xi must lie in [0, 1], got {xi}")
        # [choice] Memoised on disk (mfv_jsb.memo): a warm run then needs no scipy.optimize (0.15 s).
        # The key holds every number the solution reads: the condition, this model's block
        # (mass, gravity, geometry, uncertainty factors) and the aircraft's packed tables.
        key = np.array([V, h, xi, gamma], dtype=np.float64).tobytes() + self.params.tobytes() \
            + self.aero.packed.tobytes()
        alpha, de, throttle = remembered("ReducedModel.trim", key, 3,
                                         lambda: self._solve_trim(V, h, xi, gamma))
        return Trim(V, h, xi, gamma, alpha, alpha + gamma, de, throttle)

    def _solve_trim(self, V: float, h: float, xi: float, gamma: float) -> tuple[float, float, float]:
        """(alpha, delta_e, throttle) of :meth:`trim`, computed."""
        a, m, g = self.aero, self._m, self.g
        QS = 0.5 * density(h) * V * V * self._S

        def inputs(alpha: float) -> tuple[float, float]:
            CL, CD, Cm, CL_de, _, _, CD_de, Cm_de, _, _ = self.coefficients(alpha, xi)
            de = -Cm / Cm_de
            thrust = (QS * (CD + CD_de * de) + m * g * math.sin(gamma)) / math.cos(alpha)
            return de, thrust

        def residual(alpha: float) -> float:
            CL, _, _, CL_de, *_ = self.coefficients(alpha, xi)
            de, thrust = inputs(alpha)
            return thrust * math.sin(alpha) + QS * (CL + CL_de * de) - m * g * math.cos(gamma)

        lo, hi = a.alpha_rad[0], a.linear_range_max(xi)
        grid = np.linspace(lo, hi, 200)
        r = [residual(float(al)) for al in grid]
        root = next((i for i in range(len(r) - 1) if r[i] <= 0.0 < r[i + 1]), None)
        if root is None:
            raise TrimError(
                f"no trim at V = {V} m/s, h = {h} m, xi = {xi}, gamma = {math.degrees(gamma):.2f} deg: "
                "lift cannot balance weight within the linear alpha range")
        from scipy.optimize import brentq     # [choice] imported when trimming: 0.3 s
        alpha = brentq(residual, grid[root], grid[root + 1], xtol=1e-14, rtol=1e-14)
        de, thrust = inputs(alpha)
        throttle = thrust / self._T
        where = f"V = {V} m/s, h = {h} m, xi = {xi}, gamma = {math.degrees(gamma):.2f} deg"
        if not 0.0 <= throttle <= 1.0:
            raise TrimError(f"no trim at {where}: it needs throttle {throttle:.3f}, outside [0, 1]")
        if abs(de) > ELEVATOR_LIMIT:
            raise TrimError(f"no trim at {where}: it needs elevator {math.degrees(de):.2f} deg")
        return alpha, de, throttle

    # ------------------------------------------------------------------ linearisation

    def linearise(self, trim: Trim, step: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
        """Jacobians (A, B) of Eq. 1 at a trim: x' = A dx + B du, x = (V, alpha, theta, q, h).

        Central differences with relative step ``step``; u = (delta_e, throttle).
        """
        x0 = np.array(trim.state())
        u0 = np.array([trim.delta_e, trim.throttle])

        def f(x: np.ndarray, u: np.ndarray) -> np.ndarray:
            return np.array(self.derivatives(tuple(x), tuple(u), trim.xi))

        def jac(v0: np.ndarray, fn) -> np.ndarray:
            cols = []
            for i in range(v0.size):
                dv = np.zeros_like(v0)
                dv[i] = step * max(1.0, abs(v0[i]))
                cols.append((fn(v0 + dv) - fn(v0 - dv)) / (2.0 * dv[i]))
            return np.column_stack(cols)

        A = jac(x0, lambda x: f(x, u0))
        B = jac(u0, lambda u: f(x0, u))
        return A, B
