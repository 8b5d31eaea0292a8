"""Seeded Dryden turbulence (MIL-F-8785C 3.7.2 / MIL-HDBK-1797), the 1-cosine discrete gust,
and the air-relative correction the reduced model needs.

Intensities and scale lengths (MIL-F-8785C, h in ft, W20 the wind at 20 ft):

* h <= 1000 ft: L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2, sigma_w = 0.1 W20,
  sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4;
* h >= 2000 ft: L_u = L_v = L_w = 1750 ft, sigma_u = sigma_v = sigma_w from the
  probability-of-exceedance curves of Fig. 7 (:data:`POE_TABLE_FPS`);
* in between: linear in h between the two (as JSBSim does).

Dryden spectra, one-sided in the spatial frequency Omega [rad/m] (each integrates to sigma^2)::

    Phi_u = sigma_u^2 (2 L_u / pi) / (1 + (L_u Omega)^2)
    Phi_v = sigma_v^2 (L_v / pi) (1 + 3 (L_v Omega)^2) / (1 + (L_v Omega)^2)^2     (w alike)

Frozen field flown at constant speed V (Taylor): omega = V Omega. The series are sampled
exactly (no filter discretisation error): u is the first-order Gauss-Markov process
u_{k+1} = a u_k + sigma sqrt(1 - a^2) n_k, a = exp(-V dt / L); v and w are the two-state
shaping filter sqrt(L / (pi V)) sigma (1 + sqrt(3) T s) / (1 + T s)^2, T = L / V, driven by
white noise and discretised by the matrix exponential (van Loan), so each sample has exactly
the Dryden covariance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from mfv_jsb.jit import kernel
from mfv_jsb.realism.config import POE_LEVELS, Gust, Turbulence

FT = 0.3048
#: MIL-F-8785C Fig. 7: sigma [ft/s] by probability-of-exceedance curve (rows 1..7, i.e. 2e-1,
#: 1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6) at the altitudes [ft] of :data:`POE_ALTITUDES_FT`.
POE_ALTITUDES_FT = (500.0, 1750.0, 3750.0, 7500.0, 15000.0, 25000.0, 35000.0, 45000.0, 55000.0,
                    65000.0, 75000.0, 80000.0)
POE_TABLE_FPS = (
    (3.2, 2.2, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    (4.2, 3.6, 3.3, 1.6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    (6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0),
    (8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0),
    (11.8, 13.0, 16.0, 15.1, 11.6, 9.7, 8.1, 8.2, 7.9, 4.9, 3.2, 2.1),
    (15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1),
    (18.7, 21.5, 28.4, 30.2, 30.7, 31.0, 25.2, 23.1, 17.5, 10.7, 8.4, 7.2),
)
#: Stream number of the turbulence under the run seed (sensor noise uses another).
TURBULENCE_STREAM = 2


@dataclass(frozen=True, slots=True)
class DrydenParams:
    """Intensities [m/s] and scale lengths [m] of the three components."""

    sigma_u: float
    sigma_v: float
    sigma_w: float
    L_u: float
    L_v: float
    L_w: float


def dryden_params(h_m: float, turbulence: Turbulence) -> DrydenParams:
    """MIL-F-8785C intensities and scale lengths at altitude ``h_m`` (times ``turbulence.scale``)."""
    h = max(h_m / FT, 10.0)
    row = POE_TABLE_FPS[POE_LEVELS[turbulence.probability_of_exceedance] - 1]
    poe_sigma = float(np.interp(h, POE_ALTITUDES_FT, row))
    w20 = turbulence.wind20_mps / FT
    if h <= 1000.0:
        k = 0.177 + 0.000823 * h
        L_u, L_w = h / k**1.2, h
        s_w = 0.1 * w20
        s_u = s_w / k**0.4
    elif h <= 2000.0:
        f = (h - 1000.0) / 1000.0
        L_u = L_w = 1000.0 + 750.0 * f
        s_u = s_w = 0.1 * w20 + f * (poe_sigma - 0.1 * w20)
    else:
        L_u = L_w = 1750.0
        s_u = s_w = poe_sigma
    g = turbulence.scale * FT
    return DrydenParams(g * s_u, g * s_u, g * s_w, L_u * FT, L_u * FT, L_w * FT)


def dryden_psd(f_hz: np.ndarray, sigma: float, L: float, V: float, component: str) -> np.ndarray:
    """One-sided temporal PSD [(m/s)^2/Hz] of a Dryden component at speed ``V`` [m/s]."""
    omega = 2.0 * np.pi * np.asarray(f_hz) / V          # spatial frequency, rad/m
    x = (L * omega) ** 2
    if component == "u":
        phi = sigma**2 * 2.0 * L / np.pi / (1.0 + x)
    else:
        phi = sigma**2 * L / np.pi * (1.0 + 3.0 * x) / (1.0 + x) ** 2
    return phi * 2.0 * np.pi / V                          # per rad/m -> per Hz of time


@kernel(allocates=True)
def _shaping(Ad: np.ndarray, C: np.ndarray, z0: np.ndarray, e: np.ndarray) -> np.ndarray:
    """y_k = C z_k, z_{k+1} = Ad z_k + e_k: the sampled shaping filter, from state ``z0``."""
    n, m = e.shape
    z = z0.copy()
    out = np.empty(n)
    for k in range(n):
        y = 0.0
        for i in range(m):
            y += C[i] * z[i]
        out[k] = y
        zn = np.empty(m)
        for i in range(m):
            acc = e[k, i]
            for j in range(m):
                acc += Ad[i, j] * z[j]
            zn[i] = acc
        z = zn
    return out


def _sampled(rng: np.random.Generator, n: int, Ad: np.ndarray, Qd: np.ndarray, C: np.ndarray) -> np.ndarray:
    """``n`` samples of the stationary process z' = Ad z + N(0, Qd), y = C z (exact covariance)."""
    from scipy.linalg import solve_discrete_lyapunov   # [choice] imported when used: 0.3 s
    P = solve_discrete_lyapunov(Ad, Qd)                  # stationary start: P = Ad P Ad^T + Qd
    e = rng.standard_normal((n, len(C))) @ np.linalg.cholesky(Qd).T
    z0 = np.linalg.cholesky(P) @ rng.standard_normal(len(C))
    return _shaping(Ad, C, z0, e)


def _first_order(rng: np.random.Generator, n: int, sigma: float, L: float, V: float, dt: float) -> np.ndarray:
    # Gauss-Markov: a = exp(-V dt / L), increment variance sigma^2 (1 - a^2).
    a = math.exp(-V * dt / L)
    return _sampled(rng, n, np.array([[a]]), np.array([[sigma * sigma * (1.0 - a * a)]]), np.array([1.0]))


@lru_cache(maxsize=256)
def _second_order_discrete(T: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Ad, Qd) of the unit-gain two-state shaping filter with time constant ``T`` at step ``dt``.

    [choice] Memoised (read-only arrays): a pure function of (T, dt), the same for v and w and for
    every run at one start point, and scipy's ``expm`` of this 4 x 4 takes milliseconds when
    OpenBLAS runs it on more than one thread (measured: 4-16 ms, 0.02 ms on one).
    """
    # States z1' = z2, z2' = (w - z1 - 2 T z2) / T^2; van Loan discretisation.
    A = np.array([[0.0, 1.0], [-1.0 / T**2, -2.0 / T]])
    B = np.array([[0.0], [1.0 / T**2]])
    M = np.block([[-A, 0.5 * B @ B.T], [np.zeros((2, 2)), A.T]]) * dt
    from scipy.linalg import expm
    E = expm(M)
    Ad = E[2:, 2:].T
    Qd = Ad @ E[:2, 2:]
    Qd = 0.5 * (Qd + Qd.T)
    Ad.flags.writeable = Qd.flags.writeable = False
    return Ad, Qd


def _second_order(rng: np.random.Generator, n: int, sigma: float, L: float, V: float, dt: float) -> np.ndarray:
    # y = K (1 + sqrt(3) T s) / (1 + T s)^2 w, T = L / V, w white of two-sided intensity 1/2 per
    # rad/s, K^2 = 2 pi sigma^2 L / (pi V) (the one-sided per-Hz spectrum of the module docstring).
    # y = K (z1 + sqrt(3) T z2) of the states of _second_order_discrete.
    T = L / V
    K = sigma * math.sqrt(2.0 * L / V)
    Ad, Qd = _second_order_discrete(T, dt)
    return _sampled(rng, n, Ad, Qd, np.array([K, K * math.sqrt(3.0) * T]))


def dryden_series(seed: int, n_steps: int, dt: float, V: float, h_m: float,
                  turbulence: Turbulence) -> np.ndarray:
    """The run's turbulence, ``(n_steps, 3)``: gust velocities (u_g, v_g, w_g) [m/s] at t = k dt,
    flown at ``V`` [m/s] at altitude ``h_m``. [choice] Axes: along the heading, to the right,
    down (the heading is north: JSBSim's gust-north/east/down-fps take them as they are).

    Same ``seed``, same series (its own stream of the run seed); zeros when disabled.
    """
    if not turbulence.enabled or turbulence.model != "dryden" or turbulence.scale == 0.0:
        return np.zeros((n_steps, 3))     # scale 0: still air (its zero covariance has no Cholesky factor)
    d = dryden_params(h_m, turbulence)
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed, TURBULENCE_STREAM])))
    u = _first_order(rng, n_steps, d.sigma_u, d.L_u, V, dt)
    v = _second_order(rng, n_steps, d.sigma_v, d.L_v, V, dt)
    w = _second_order(rng, n_steps, d.sigma_w, d.L_w, V, dt)
    return np.column_stack([u, v, w])


@kernel
def one_minus_cosine(t: float, t_start: float, amplitude: float, half_length: float, V: float) -> float:
    """MIL-F-8785C 3.7.3 discrete gust at time ``t``: (A / 2)(1 - cos(pi x / d)), x = V (t - t0),
    for 0 <= x <= 2 d, else 0."""
    x = V * (t - t_start)
    if x < 0.0 or x > 2.0 * half_length:
        return 0.0
    return 0.5 * amplitude * (1.0 - math.cos(math.pi * x / half_length))


def gust_series(gust: Gust, n_steps: int, dt: float, V: float) -> np.ndarray:
    """The discrete gust as ``(n_steps, 3)`` (u_g, v_g, w_g) [m/s], axes as :func:`dryden_series`."""
    out = np.zeros((n_steps, 3))
    if gust.enabled:
        col = 0 if gust.axis == "u" else 2
        steps = range(n_steps)
        if V > 0.0:    # only the steps around 0 <= V (t - t0) <= 2 d: elsewhere the gust is 0.0
            first = max(0, math.floor(gust.t_start_s / dt) - 1)
            steps = range(first, min(n_steps, math.ceil((gust.t_start_s + 2.0 * gust.half_length_m / V) / dt) + 2))
        for k in steps:
            out[k, col] = one_minus_cosine(k * dt, gust.t_start_s, gust.amplitude_mps, gust.half_length_m, V)
    return out


@kernel
def air_relative(V: float, alpha: float, theta: float, w_north: float, w_down: float) -> tuple[float, float]:
    """Air-relative speed and angle of attack of the reduced model in wind (wings level, heading north).

    ``V``, ``alpha``, ``theta``: the reduced model's inertial speed, angle of attack (body x to
    inertial velocity) and pitch; ``w_north``, ``w_down``: the wind (the field's u_g and w_g).
    With gamma = theta - alpha the inertial velocity is (V cos gamma, -V sin gamma) north/down;
    the air-relative one is that minus the wind; returns (V_a, theta - gamma_a).
    """
    gamma = theta - alpha
    vn = V * math.cos(gamma) - w_north
    vd = -V * math.sin(gamma) - w_down
    return math.sqrt(vn * vn + vd * vd), theta - math.atan2(-vd, vn)
