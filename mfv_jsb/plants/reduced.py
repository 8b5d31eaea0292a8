"""The fast plant: the reduced longitudinal model (paper Eq. 1) integrated with classical RK4."""

from __future__ import annotations

from mfv_jsb.aero import AeroData, load_aircraft
from mfv_jsb.model import G_PAPER, ReducedModel, Trim


class ReducedPlant:
    """Paper Eq. 1 as a plant with the same interface as :class:`~mfv_jsb.plants.jsbsim.JSBSimPlant`.

    Parameters
    ----------
    dt
        Integration step (s). [choice] Fixed-step RK4, inputs held over the step (zero-order hold).
    aero
        Aircraft data; default: the installed project's XML.
    g
        Gravity of the plant (m/s^2), the paper's 9.8 by default.
    """

    name = "reduced"

    def __init__(self, dt: float = 0.01, aero: AeroData | None = None, g: float = G_PAPER) -> None:
        self.dt = dt
        self.model = ReducedModel(aero or load_aircraft(), g=g)
        self._t = 0.0
        self._x = (0.0, 0.0, 0.0, 0.0, 0.0)

    def reset(self, trim: Trim, xi: float | None = None) -> None:
        """Start at a trim point: state (V, alpha, theta, q = 0, h), t = 0."""
        self._t, self._x = 0.0, trim.state()

    def step(self, delta_e: float, throttle: float, xi: float, d1: float, d2: float) -> None:
        """Advance one RK4 step with the inputs held."""
        f, h, x = self.model.derivatives, self.dt, self._x
        u, d = (delta_e, throttle), (d1, d2)
        k1 = f(x, u, xi, d)
        k2 = f(tuple(a + 0.5 * h * b for a, b in zip(x, k1)), u, xi, d)
        k3 = f(tuple(a + 0.5 * h * b for a, b in zip(x, k2)), u, xi, d)
        k4 = f(tuple(a + h * b for a, b in zip(x, k3)), u, xi, d)
        self._x = tuple(a + h / 6.0 * (b + 2.0 * c + 2.0 * e + g)
                        for a, b, c, e, g in zip(x, k1, k2, k3, k4))
        self._t += h

    def state(self) -> tuple[float, float, float, float, float, float]:
        """(t [s], V [m/s], alpha [rad], theta [rad], q [rad/s], h [m])."""
        return (self._t, *self._x)

    def height_agl(self) -> float:
        """Height above a flat ground at sea level (m)."""
        return self._x[4]
