"""The oracle: the smallest envelope any controller could hold on one sample, as a linear programme.

For one run description (a campaign sample on the reduced plant) the oracle knows everything
the run will meet: the composite disturbances d1, d2 (paper Eqs. 10-13), the wind series (Dryden
field and 1-cosine gust, the run's seed), the sensor noise (so it reads the true state), the
faults. It flies the reduced model (Eq. 1) linearised along the sample's trim and morphing
schedule (time-varying), with the inputs the run's hardware allows, and minimises the final
value ``m`` of an envelope of the run's form,

    |e_k| <= mu0 w_k + m (1 - w_k),   w_k = exp(-kappa t_k)    (Eq. 17 with mu_inf = m)

(``kappa = 0`` in :func:`solve`'s plain form gives ``min max |e_k|``, the epigraph form). Every
constraint is linear: the discretised dynamics are equalities, the input range, the engine lag
and the elevator's rate limit are linear constraints, the error bound two inequalities per
checked step. scipy's HiGHS (``linprog(method="highs")``) solves it on sparse matrices.

Why it is a lower bound for every causal controller on the linearised model (docs/frontier.md):
a causal controller's input sequence is one feasible point of the programme (its applied
elevator is in range and moves at most R dt per step, its throttle command is in range and
passes through the same engine lag), so its envelope value is >= the programme's minimum.
Everything made smaller or simpler here only enlarges the feasible set (a relaxation):

* faults (LOE, bias) are dropped: the faulted input clip(lambda u + b) ranges over a subset of
  the limits, so the oracle may use the whole range;
* the servo's first-order lag is dropped (rate limit and range kept): the lag's own reach per
  step (2 ca (hi - lo), 3.7 deg per 0.01 s at 3 deg from a limit) exceeds the rate limit's
  0.6 deg except within 3.3 deg of a limit, and dropping a constraint only enlarges the set;
* the errors may be checked on a coarser grid (``stride``): fewer constraints;
* the horizon may be cut into windows (``window_s``), each started from a free state (the first
  one from the run's trim): the run's peak is at least each window's, and a free start state
  only enlarges each window's set. The bound is the largest window's;
* each channel is solved alone: the other channel's envelope is not imposed.

The attitude error's reference theta_d is the run's altitude guidance (Eq. 16 and its command
filter) fed the true altitude, unhedged, its anti-windup clamp left out: a bound for the
controllers that fly that guidance (smc, smc_rl, smc_ppc). A controller that hedges its own
reference (smc_ppc_ftc's h_hedge, F8) chooses part of theta_d: with a free hedge the attitude
channel has no physical floor (theta_d can follow theta), so its e1 oracle is not a bound for it.

The information floor (:func:`information_floor`): a constant sensor bias the controller cannot
observe shifts the true error by minus the bias whatever the controller does (docs/frontier.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["LinearProblem", "OracleResult", "solve", "sample_problem", "oracle",
           "information_floor", "envelope_floor"]


@dataclass(frozen=True)
class LinearProblem:
    """A time-varying linear system with bounded inputs and one output to keep small.

    ``z_{k+1} = F[k] z_k + G[k] v_k + r[k]``, output ``e_k = C[k] z_k + c[k]`` (k = 0..N),
    inputs ``lo[k] <= v_k <= hi[k]`` and ``|v_k - v_{k-1}| <= rate`` (elementwise; inf: none;
    ``v_{-1}`` = ``v_prev``, or free when None). ``z0`` None: a free initial state.

    Attributes
    ----------
    F, G, r : arrays (N, n, n), (N, n, m), (N, n)
    C, c : arrays (N + 1, n), (N + 1,)
    lo, hi : arrays (N, m)
    rate : array (m,)
    z0 : array (n,) or None
    v_prev : array (m,) or None
    """

    F: np.ndarray
    G: np.ndarray
    r: np.ndarray
    C: np.ndarray
    c: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    rate: np.ndarray
    z0: np.ndarray | None
    v_prev: np.ndarray | None

    @property
    def steps(self) -> int:
        """N, the number of input steps."""
        return self.F.shape[0]


@dataclass(frozen=True)
class OracleResult:
    """The programme's answer: ``value`` (m, the envelope's least final value or max |e|),
    HiGHS ``status`` (0: optimal) and ``message``, and the optimal output ``e`` (N + 1,)."""

    value: float
    status: int
    message: str
    e: np.ndarray


def solve(prob: LinearProblem, mu0: float = math.inf, kappa: float = 0.0, dt: float = 1.0,
          stride: int = 1, t0: float = 0.0) -> OracleResult:
    """The least ``m`` with ``|e_k| <= mu0 w_k + m (1 - w_k)`` at every ``stride``-th step.

    ``w_k = exp(-kappa (t0 + k dt))``; ``kappa = 0`` or ``mu0 = inf`` gives ``min max |e_k|``.
    A value that cannot be reached (infeasible: the start already outside mu0) is ``inf``.
    """
    import scipy.sparse as sp
    from scipy.optimize import linprog

    # [choice] m is carried as a constant state (m_{k+1} = m_k) instead of one variable in every
    # error row: a column in every row makes the interior point's normal equations dense
    # (measured: 8 s for 2000 steps); as a state the programme stays banded.
    N, n0, m = prob.G.shape
    n = n0 + 1
    F = np.zeros((N, n, n)); F[:, :n0, :n0] = prob.F; F[:, n0, n0] = 1.0
    G = np.zeros((N, n, m)); G[:, :n0] = prob.G
    r = np.zeros((N, n)); r[:, :n0] = prob.r
    nz, nv = (N + 1) * n, N * m
    k = np.arange(N)
    r0 = k[:, None] * n + np.arange(n)[None, :]                      # (N, n) row ids
    zc = lambda kk: (kk * n)[:, None] + np.arange(n)[None, :]           # noqa: E731 - columns of z_k
    vc = lambda kk: (nz + kk * m)[:, None] + np.arange(m)[None, :]      # noqa: E731 - columns of v_k
    # dynamics: z_{k+1} - F z_k - G v_k = r_k
    rows = [r0.ravel(), np.repeat(r0.ravel(), n), np.repeat(r0.ravel(), m)]
    cols = [zc(k + 1).ravel(), np.broadcast_to(zc(k)[:, None, :], (N, n, n)).ravel(),
            np.broadcast_to(vc(k)[:, None, :], (N, n, m)).ravel()]
    vals = [np.ones(N * n), -F.ravel(), -G.ravel()]
    A_eq = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(N * n, nz + nv))
    # error bounds at the checked steps: +-(C z + c) - b m_k <= a
    ks = np.arange(0, N + 1, max(1, int(stride)))
    if ks[-1] != N:
        ks = np.append(ks, N)
    K = ks.size
    w = np.exp(-kappa * (t0 + ks * dt)) if (kappa > 0.0 and math.isfinite(mu0)) else np.zeros(K)
    a = mu0 * w if math.isfinite(mu0) else np.zeros(K)
    Cm = np.concatenate([prob.C[ks], -(1.0 - w)[:, None]], axis=1)       # (K, n)
    e_rows = np.repeat(np.arange(K), n)
    ub_rows, ub_cols = [e_rows, e_rows + K], [zc(ks).ravel()] * 2
    up, dn = Cm.copy(), -Cm
    dn[:, n0] = Cm[:, n0]
    ub_vals, b_ub, nrow = [up.ravel(), dn.ravel()], [a - prob.c[ks], a + prob.c[ks]], 2 * K
    # rate limits: +-(v_k - v_{k-1}) <= rate (and against v_prev)
    for j in range(m):
        R = float(prob.rate[j])
        if not math.isfinite(R):
            continue
        kk = np.arange(1, N)
        for sgn in (1.0, -1.0):
            rid = nrow + np.arange(kk.size)
            ub_rows += [rid, rid]
            ub_cols += [vc(kk)[:, j], vc(kk - 1)[:, j]]
            ub_vals += [np.full(kk.size, sgn), np.full(kk.size, -sgn)]
            b_ub.append(np.full(kk.size, R))
            nrow += kk.size
            if prob.v_prev is not None:
                ub_rows.append(np.array([nrow])); ub_cols.append(np.array([nz + j]))
                ub_vals.append(np.array([sgn])); b_ub.append(np.array([R + sgn * prob.v_prev[j]]))
                nrow += 1
    A_ub = sp.csr_matrix((np.concatenate(ub_vals), (np.concatenate(ub_rows), np.concatenate(ub_cols))),
                         shape=(nrow, nz + nv))
    bounds = np.empty((nz + nv, 2))
    bounds[:nz] = (-np.inf, np.inf)
    bounds[n0:nz:n, 0] = 0.0                                            # m >= 0
    if prob.z0 is not None:
        bounds[:n0, 0] = bounds[:n0, 1] = prob.z0
    bounds[nz:, 0] = prob.lo.ravel()
    bounds[nz:, 1] = prob.hi.ravel()
    cost = np.zeros(nz + nv)
    cost[n0] = 1.0
    res = linprog(cost, A_ub=A_ub, b_ub=np.concatenate(b_ub), A_eq=A_eq, b_eq=r.ravel(),
                  bounds=bounds, method=METHOD)
    if res.status != 0 or res.x is None:
        return OracleResult(math.inf, int(res.status), str(res.message), np.full(N + 1, math.nan))
    z = res.x[:nz].reshape(N + 1, n)[:, :n0]
    e = np.einsum("kn,kn->k", prob.C, z) + prob.c
    return OracleResult(float(res.x[n0]), 0, str(res.message), e)


# --------------------------------------------------------------------------- a sample's problem

#: Plant state (Eq. 1) and the oracle's extra states: engine lag output and last command
#: (when the engine lags), guidance integral and command filter (channel e1).
X = ("V", "alpha", "theta", "q", "h")
#: [choice] Seconds between the linearisation points along the schedule (trims in between are
#: interpolated linearly; the Jacobians are held per segment).
LINEARISE_EVERY_S = 2.0
#: [choice] HiGHS interior point: on these banded programmes 3-4x faster than its simplex (measured).
METHOD = "highs-ipm"


def _nominal(spec, model, t: np.ndarray):
    """Trim state and inputs along the references and the morphing schedule at times ``t``."""
    from mfv_jsb.mission.morphing import xi_at
    from mfv_jsb.mission.references import altitude_at, speed_at

    out = []
    for tk in t:
        V, _ = speed_at(spec.speed, float(tk))
        h, hd = altitude_at(spec.altitude, float(tk))
        tr = model.trim(V, h, xi_at(spec.morphing, float(tk)), math.asin(max(-1.0, min(1.0, hd / V))))
        out.append(tr)
    return out


def _jacobians(model, tr, step: float = 1e-6):
    """(A 5x5, B 5x2, E 5x2 on (w_north, w_down)) of Eq. 1 in wind at a trim, and the still-air
    derivative there (its residual): A, B from :meth:`ReducedModel.linearise`, E by central
    differences of the wind kernel (exactly the still-air derivatives at zero wind)."""
    from mfv_jsb.vehicle.model import wind_derivatives_kernel

    A, B = model.linearise(tr, step)
    x = tuple(float(v) for v in tr.state())

    def f(wn: float, wd: float) -> np.ndarray:
        return np.array(wind_derivatives_kernel(model.aero.packed, model.params, 0, *x, float(tr.delta_e),
                                                float(tr.throttle), float(tr.xi), 0.0, 0.0, wn, wd))

    E = np.column_stack([(f(step, 0.0) - f(-step, 0.0)) / (2 * step), (f(0.0, step) - f(0.0, -step)) / (2 * step)])
    return A, B, E, f(0.0, 0.0)


def _zoh(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation (Van Loan's block exponential)."""
    from scipy.linalg import expm

    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = expm(M * dt)
    return E[:n, :n], E[:n, n:]


def sample_problem(spec, channel: str, aero=None, t_from: float = 0.0, t_to: float | None = None):
    """The :class:`LinearProblem` of a reduced-plant run description on [t_from, t_to], its step
    and the channel's error in the run's units (e1 [deg], e2 [m/s]).

    The plant is the run's own (its ``plant_scales``); the inputs are the applied elevator
    (range, rate limit) and the throttle command (range, then the engine lag when it is on);
    d1, d2 and the wind are the run's. Starting at t_from = 0 the state is the run's trim; later
    it is free (a relaxation, module docstring).

    Returns
    -------
    (LinearProblem, dt, t0)
    """
    from mfv_jsb.loop.simulate import initial_trim, start_point
    from mfv_jsb.mission.disturbances import disturbance
    from mfv_jsb.plants.reduced import ReducedPlant
    from mfv_jsb.realism.blocks import has_wind, wind
    from mfv_jsb.vehicle import aero as aero_mod

    if channel not in ("e1", "e2"):
        raise ValueError(f"channel must be e1 or e2, got {channel!r}")
    aero = aero or aero_mod.aircraft_data()
    plant = ReducedPlant(spec.dt_plant_s, aero, scales=spec.scales)
    model = plant.model
    dt = spec.dt_plant_s                        # [choice] inputs free every plant step (relaxation)
    every = max(1, round(spec.dt_control_s / dt))
    t_to = spec.duration_s if t_to is None else min(t_to, spec.duration_s)
    k0, k1 = round(t_from / dt), round(t_to / dt)
    N = k1 - k0
    t = (k0 + np.arange(N + 1)) * dt
    # linearisation points and the nominal (trim) trajectory, interpolated in between
    grid = np.unique(np.concatenate([np.arange(t[0], t[-1], LINEARISE_EVERY_S), [t[-1]]]))
    trims = _nominal(spec, model, grid)
    nom = np.array([[*tr.state(), tr.delta_e, tr.throttle] for tr in trims])   # (G, 7)
    X0 = np.column_stack([np.interp(t, grid, nom[:, j]) for j in range(7)])   # (N + 1, 7)
    seg = np.clip(np.searchsorted(grid, t[:-1], side="right") - 1, 0, len(grid) - 1)
    jac = [_jacobians(model, tr) for tr in trims]
    # exogenous inputs
    wnd = wind(spec)[k0:k1 + 1, [0, 2]] if has_wind(spec.realism) else np.zeros((N + 1, 2))
    d = np.array([disturbance(spec.disturbance, float(tk)) for tk in t[:-1]])  # (N, 2): d1 on q', d2 on V'
    real = spec.realism
    lim = spec.limits
    de_lo, de_hi = lim.de_min_rad, lim.de_max_rad
    R = math.inf
    if real.actuators.enabled:
        s = real.actuators.elevator
        de_lo, de_hi = max(de_lo, s.min_rad), min(de_hi, s.max_rad)
        R = s.rate_limit_rad_s * dt
    engine = real.engine.enabled
    guide = channel == "e1"
    n = 5 + (2 if engine else 0) + (3 if guide else 0)
    iT, iC = 5, 6                                 # engine output, last command
    iI = 5 + (2 if engine else 0)                 # guidance integral, theta_c, theta_c'
    F = np.zeros((N, n, n)); Gm = np.zeros((N, n, 2)); r = np.zeros((N, n))
    disc = {}
    if engine:
        c = 1.0 / real.engine.time_constant_s
        ca, cb = dt * c / (2.0 + dt * c), (2.0 - dt * c) / (2.0 + dt * c)
    if guide:
        from mfv_jsb.control.guidance import zoh_kernel
        gp = spec.params.guidance
        p11, p12, p21, p22, g1, g2 = zoh_kernel(gp.wn, gp.zeta, dt)
        h_err = _altitude_sensor_error(spec, N, k0, every)
    for k in range(N):
        j = int(seg[k])
        if j not in disc:
            A, B, E, f0 = jac[j]
            Phi, Gam = _zoh(A, np.column_stack([B, E, np.eye(5)[:, [3, 0]], f0]), dt)
            disc[j] = Phi, Gam
        Phi, Gam = disc[j]
        # deviation dynamics: dx' = A dx + B du + E w + D d + f0 - x_nominal'
        drift = (X0[k + 1, :5] - X0[k, :5])
        F[k, :5, :5] = Phi
        Gm[k, :5, 0] = Gam[:, 0]
        u_thr = Gam[:, 1]
        r[k, :5] = Gam[:, 2:4] @ wnd[k] + Gam[:, 4:6] @ d[k] + Gam[:, 6] - drift
        if engine:
            # applied throttle T_k = cb T_{k-1} + ca (c_{k-1} + c_k) (Tustin, realism.actuator); deviations
            # from the nominal throttle, whose own lag residual goes into r
            nomT = X0[k, 6]
            res_T = ca * (X0[k, 6] + X0[max(k - 1, 0), 6]) + cb * X0[max(k - 1, 0), 6] - nomT
            F[k, :5, iT] = u_thr * cb
            F[k, :5, iC] = u_thr * ca
            Gm[k, :5, 1] = u_thr * ca
            r[k, :5] += u_thr * res_T
            F[k, iT, iT], F[k, iT, iC], Gm[k, iT, 1], r[k, iT] = cb, ca, ca, res_T
            Gm[k, iC, 1] = 1.0
        else:
            Gm[k, :5, 1] = u_thr
        if guide:
            # Eq. 16 on the altitude the guidance reads: theta_raw = theta_e - k_p e_h - k_i I,
            # e_h = dh + the altitude sensor's error (the nominal altitude is h_d); I' = e_h; the
            # command filter's exact ZOH step
            F[k, iI, iI], F[k, iI, 4] = 1.0, dt
            r[k, iI] = dt * h_err[k]
            for row, (pa, pb, gg) in ((iI + 1, (p11, p12, g1)), (iI + 2, (p21, p22, g2))):
                F[k, row, iI + 1], F[k, row, iI + 2] = pa, pb
                F[k, row, 4] += -gg * gp.k_p
                F[k, row, iI] += -gg * gp.k_i
                r[k, row] = gg * (gp.theta_e - gp.k_p * h_err[k])
    # outputs
    C = np.zeros((N + 1, n)); cc = np.zeros(N + 1)
    from mfv_jsb.mission.references import speed_at
    Vd = np.array([speed_at(spec.speed, float(tk))[0] for tk in t])
    if channel == "e2":
        # V_a - V_d, V_a = V - w_north cos(gamma) + w_down sin(gamma) to first order at the trim
        gam = X0[:, 2] - X0[:, 1]
        C[:, 0] = 1.0
        cc = X0[:, 0] - Vd - np.cos(gam) * wnd[:, 0] + np.sin(gam) * wnd[:, 1]
    else:
        C[:, 2], C[:, iI + 1] = math.degrees(1.0), -math.degrees(1.0)
        cc = np.degrees(X0[:, 2])
    lo = np.column_stack([de_lo - X0[:-1, 5], lim.throttle_min - X0[:-1, 6]])
    hi = np.column_stack([de_hi - X0[:-1, 5], lim.throttle_max - X0[:-1, 6]])
    # the elevator's rate limit on deviations: |dv_k - dv_k-1| <= R + max |nominal step| holds
    # whenever the true rate limit does (a relaxation; the nominal step is a few 1e-6 rad)
    nom_step = float(np.max(np.abs(np.diff(X0[:, 5])))) if N > 1 else 0.0
    rate = np.array([R + nom_step if math.isfinite(R) else math.inf, math.inf])
    if k0 == 0:
        V0, h0, _ = start_point(spec)
        tr0 = initial_trim(spec, plant, aero)
        z0 = np.zeros(n)
        z0[:5] = np.array(tr0.state()) - X0[0, :5]
        if guide:
            z0[iI + 1] = tr0.theta
        if engine:
            z0[iT] = z0[iC] = tr0.throttle - X0[0, 6]
        v_prev = np.array([tr0.delta_e - X0[0, 5], tr0.throttle - X0[0, 6]])
    else:
        z0, v_prev = None, None
    return LinearProblem(F, Gm, r, C, cc, lo, hi, rate, z0, v_prev), dt, float(t[0])


def _altitude_sensor_error(spec, N: int, k0: int, every: int) -> np.ndarray:
    """The altitude sensor's error (bias + noise, its lag, delay and quantum left out [choice])
    at plant steps k0 .. k0 + N - 1, held over each control step; zeros without sensors."""
    from mfv_jsb.realism.config import SENSOR_CHANNELS
    from mfv_jsb.realism.sensor import noise_series

    s = spec.realism.sensors
    if not s.enabled:
        return np.zeros(N)
    n_control = round(spec.duration_s / spec.dt_control_s)
    white = noise_series(spec.seed, n_control + 1)[:, SENSOR_CHANNELS.index("h")]
    k = (k0 + np.arange(N)) // every
    return s.h.bias + s.h.noise_std * white[np.minimum(k, white.size - 1)]


def oracle(spec, channel: str, envelope=None, aero=None, window_s: float | None = None,
           stride: int = 1, windows: int | None = None) -> float:
    """The oracle's value of one reduced-plant run description for ``channel`` ("e1" [deg] or
    "e2" [m/s]): the least mu_inf of ``envelope`` (a :class:`~mfv_jsb.control.ppc.PerformanceEnvelope`,
    its mu0 and kappa) any controller could hold, or ``min max |e|`` without an envelope.

    ``window_s`` cuts the horizon into windows (free start after the first); ``windows`` solves
    only the last that many (any subset is still a lower bound; [choice] the last, where the
    envelope is narrowest, so their bound is the strongest). ``stride`` checks every stride-th step. Returns ``inf`` when even the widest final value cannot be held.
    """
    mu0 = envelope.mu0 if envelope is not None else math.inf
    kappa = envelope.kappa if envelope is not None else 0.0
    window_s = window_s or spec.duration_s
    starts = np.arange(0.0, spec.duration_s - 1e-9, window_s)
    if windows is not None:
        starts = starts[len(starts) - windows:] if windows < len(starts) else starts
    best = 0.0
    for a in starts:
        prob, dt, t0 = sample_problem(spec, channel, aero, float(a), float(a) + window_s)
        best = max(best, solve(prob, mu0, kappa, dt, stride, t0).value)
    return best


# --------------------------------------------------------------------------- floors

def envelope_floor(values, needed: int) -> float:
    """The least mu_inf that ``needed`` samples could hold: the ``needed``-th smallest of the
    samples' oracle values (a sample holds only where its controller's value <= mu_inf, which
    needs its oracle's value <= mu_inf); ``inf`` when fewer samples are finite."""
    v = np.sort(np.asarray(values, dtype=float))
    if needed <= 0:
        return 0.0
    return float(v[needed - 1]) if needed <= v.size else math.inf


def information_floor(biases, needed: int) -> float:
    """The least mu_inf that ``needed`` of the samples could hold against their sensor biases
    when the controller cannot observe them.

    A controller that cannot tell bias ``b`` from the truth holds its measured error, so its true
    steady error is ``c - b`` for some ``c`` that does not depend on ``b``; a band of half-width
    mu holds the samples whose bias lies in [c - mu, c + mu]. The least mu for which some c
    covers ``needed`` samples is half the narrowest window holding ``needed`` sorted biases.
    """
    b = np.sort(np.asarray(biases, dtype=float))
    if needed <= 1:
        return 0.0
    if needed > b.size:
        return math.inf
    return float(np.min(b[needed - 1:] - b[:b.size - needed + 1]) / 2.0)
