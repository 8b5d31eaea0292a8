"""Prescribed performance: the envelope mu(t) and the error transformation (paper Eqs. 17-22, 33-38).

The tracking error e is kept inside ``(-delta_lo mu(t), delta_hi mu(t))`` (the *guaranteed*
band) by working with the transformed error

    eps = 1/2 ln( (delta_lo mu + e) / (delta_hi mu - e) ),    e = mu S(eps),

which goes to -inf / +inf at the two bounds. The paper plots and judges ``+-mu(t)`` (the
*plotted* band); with its delta ~ 100 the guarantee is about a hundred times wider.

Funnel breach: at or beyond a bound eps does not exist. ``transform`` never raises and never
returns NaN: it clamps e to ``(1 - BREACH_MARGIN)`` of the bound it crossed, computes the
outputs from the clamped value and sets ``breached=True``. Whether to stop the run is the
closed loop's decision. Units are whatever the caller uses for e and mu (the attitude law
works in degrees, the velocity law in m/s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from mfv_jsb.checks import require_positive
from mfv_jsb.jit import kernel

#: [choice] Relative margin of the breach clamp: e is clamped into
#: ``[-(1 - BREACH_MARGIN) delta_lo mu, (1 - BREACH_MARGIN) delta_hi mu]``. Any e outside that
#: interval (at, beyond, or within 1e-6 relative of a bound) is reported as ``breached``, so
#: ``breached=False`` means the outputs are the exact transform of the given e.
BREACH_MARGIN = 1e-6


class PpcTransform(NamedTuple):
    """Result of ``transform`` (plain floats).

    Attributes
    ----------
    eps : float
        Transformed error (Eq. 20 / 37).
    eps_dot : float
        Its derivative (Eq. 21 / 38).
    M1, M2, M3 : float
        Terms of ``eps'' = M1 + M2 + M3 e''`` (Eq. 22). ``M3 = (delta_lo + delta_hi) mu / (2 P)``
        with ``P = (delta_lo mu + e)(delta_hi mu - e)``.
    breached : bool
        True if e was at, beyond, or within ``BREACH_MARGIN`` (relative) of a bound and was
        clamped; the other fields are then computed from the clamped error ``e``.
    e : float
        The error actually used (equal to the input unless ``breached``).
    """

    eps: float
    eps_dot: float
    M1: float
    M2: float
    M3: float
    breached: bool
    e: float


@dataclass(frozen=True, slots=True)
class PerformanceEnvelope:
    """Performance function and asymmetry of one channel (paper Eqs. 17-19).

    ``mu(t) = (mu0 - mu_inf) exp(-kappa t) + mu_inf``; guaranteed band
    ``-delta_lo mu(t) < e < delta_hi mu(t)``.

    Parameters
    ----------
    mu0 : float
        mu(0), > mu_inf.
    mu_inf : float
        Final value, > 0.
    kappa : float
        Convergence rate [1/s], > 0.
    delta_lo, delta_hi : float
        Lower / upper band factors (the paper's delta_11, delta_12 or delta_21, delta_22), > 0.
    """

    mu0: float
    mu_inf: float
    kappa: float
    delta_lo: float
    delta_hi: float

    def __post_init__(self) -> None:
        require_positive(self, "mu_inf", "mu0", "kappa", "delta_lo", "delta_hi")
        if not self.mu0 > self.mu_inf:
            raise ValueError(
                f"PerformanceEnvelope.mu0 must be > mu_inf ({self.mu_inf!r}), got {self.mu0!r}"
            )

    def mu(self, t: float) -> float:
        """mu(t) (Eq. 19)."""
        return (self.mu0 - self.mu_inf) * math.exp(-self.kappa * t) + self.mu_inf

    def mu_dot(self, t: float) -> float:
        """mu'(t) = -kappa (mu0 - mu_inf) exp(-kappa t) (Eq. 35)."""
        return -self.kappa * (self.mu0 - self.mu_inf) * math.exp(-self.kappa * t)

    def mu_ddot(self, t: float) -> float:
        """mu''(t) = kappa^2 (mu0 - mu_inf) exp(-kappa t)."""
        return self.kappa * self.kappa * (self.mu0 - self.mu_inf) * math.exp(-self.kappa * t)

    def mu_derivs(self, t: float) -> tuple[float, float, float]:
        """(mu, mu', mu'') at t, with one exponential."""
        return mu_derivs_kernel(self.mu0, self.mu_inf, self.kappa, float(t))

    def pack(self) -> tuple[float, ...]:
        """The ENVELOPE_FIELDS block of this envelope."""
        return (self.mu0, self.mu_inf, self.kappa, self.delta_lo, self.delta_hi)

    def guaranteed_band(self, t: float) -> tuple[float, float]:
        """(lower, upper) = (-delta_lo mu(t), delta_hi mu(t)): what the transformation enforces."""
        m = self.mu(t)
        return -self.delta_lo * m, self.delta_hi * m

    def plotted_band(self, t: float) -> tuple[float, float]:
        """(-mu(t), mu(t)): the band the paper's figures draw and judge against."""
        m = self.mu(t)
        return -m, m


#: An envelope's parameter block (offsets from the block start).
ENVELOPE_FIELDS = ("mu0", "mu_inf", "kappa", "delta_lo", "delta_hi")
MU0, MU_INF, KAPPA, DELTA_LO, DELTA_HI = range(len(ENVELOPE_FIELDS))


@kernel
def mu_derivs_kernel(mu0: float, mu_inf: float, kappa: float, t: float) -> tuple[float, float, float]:
    """(mu, mu', mu'') of Eq. 19 at t, with one exponential."""
    a = (mu0 - mu_inf) * math.exp(-kappa * t)
    return a + mu_inf, -kappa * a, kappa * kappa * a


def S(eps: float, delta_lo: float, delta_hi: float) -> float:
    """Inverse transformation (Eq. 18): ``e / mu = (delta_hi e^eps - delta_lo e^-eps) / (e^eps + e^-eps)``.

    Written with tanh so that large |eps| does not overflow:
    ``S = (delta_hi - delta_lo)/2 + (delta_hi + delta_lo)/2 tanh(eps)``.
    """
    return 0.5 * (delta_hi - delta_lo) + 0.5 * (delta_hi + delta_lo) * math.tanh(eps)


def transform_mu(
    e: float,
    e_dot: float,
    mu: float,
    mu_dot: float,
    mu_ddot: float,
    delta_lo: float,
    delta_hi: float,
) -> PpcTransform:
    """Error transformation from given mu, mu', mu'' (Eqs. 20-22).

    Parameters
    ----------
    e, e_dot : float
        Tracking error and its derivative (units of mu).
    mu, mu_dot, mu_ddot : float
        Envelope value and derivatives at the current time (mu > 0).
    delta_lo, delta_hi : float
        Band factors.

    Returns
    -------
    PpcTransform
        eps, eps', M1, M2, M3, breached, and the (possibly clamped) e.
    """
    return PpcTransform(*transform_kernel(float(e), float(e_dot), float(mu), float(mu_dot),
                                          float(mu_ddot), float(delta_lo), float(delta_hi)))


@kernel(inline=True)
def breach_bounds(mu: float, delta_lo: float, delta_hi: float) -> tuple[float, float]:
    """(lo, hi): the guaranteed band ``(-delta_lo mu, delta_hi mu)`` shrunk by
    :data:`BREACH_MARGIN`; an error e is breached unless ``lo < e < hi``."""
    return -(1.0 - BREACH_MARGIN) * delta_lo * mu, (1.0 - BREACH_MARGIN) * delta_hi * mu


@kernel(inline=True)
def breached_kernel(e: float, mu: float, delta_lo: float, delta_hi: float) -> bool:
    """True when ``e`` is at, beyond or within :data:`BREACH_MARGIN` of a bound of the
    guaranteed band, or NaN: the flag :func:`transform_kernel` reports, and the one a run is
    judged by (on the true error, :mod:`mfv_jsb.loop.chain`)."""
    lo, hi = breach_bounds(mu, delta_lo, delta_hi)
    return not (lo < e < hi)  # a NaN e also lands here and is reported as breached


@kernel
def transform_kernel(e: float, e_dot: float, mu: float, mu_dot: float, mu_ddot: float,
                     delta_lo: float, delta_hi: float):
    """:func:`transform_mu` as a tuple (eps, eps', M1, M2, M3, breached, e)."""
    lo, hi = breach_bounds(mu, delta_lo, delta_hi)
    breached = breached_kernel(e, mu, delta_lo, delta_hi)
    if breached:
        e = hi if e >= hi else lo  # [choice] clamp, see BREACH_MARGIN
    a = delta_lo * mu + e  # A (> 0)
    b = delta_hi * mu - e  # B (> 0)
    a_dot = delta_lo * mu_dot + e_dot
    b_dot = delta_hi * mu_dot - e_dot
    eps = 0.5 * math.log(a / b)  # Eq. 20
    eps_dot = 0.5 * (a_dot / a - b_dot / b)  # Eq. 21
    m1 = (delta_lo * mu_ddot * a - a_dot * a_dot) / (2.0 * a * a)  # Eq. 22
    m2 = -(delta_hi * mu_ddot * b - b_dot * b_dot) / (2.0 * b * b)
    m3 = 0.5 * (1.0 / a + 1.0 / b)
    return eps, eps_dot, m1, m2, m3, breached, e


def transform(env: PerformanceEnvelope, t: float, e: float, e_dot: float) -> PpcTransform:
    """Error transformation of ``e`` against envelope ``env`` at time ``t`` (Eqs. 17-22).

    Never raises or returns NaN for a finite or out-of-band e: see ``PpcTransform.breached``.

    Parameters
    ----------
    env : PerformanceEnvelope
        The channel's envelope.
    t : float
        Time [s].
    e, e_dot : float
        Tracking error and its derivative, in the units of ``env.mu0``.

    Returns
    -------
    PpcTransform
    """
    mu, mu_dot, mu_ddot = env.mu_derivs(t)
    return transform_mu(e, e_dot, mu, mu_dot, mu_ddot, env.delta_lo, env.delta_hi)
