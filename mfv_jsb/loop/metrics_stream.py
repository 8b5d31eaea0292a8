"""Metrics streamed over a run's logged control steps (batch runs keep no log).

The composed control step calls :func:`accumulate` with the logged row's columns named in
:data:`mfv_jsb.loop.compose.ACC_COLUMNS`; :func:`mfv_jsb.loop.batch.metrics_of` turns the sums
into RMS values and fractions, named as :func:`mfv_jsb.results.metrics.compute_metrics` names them.
"""

from __future__ import annotations

import math

import numpy as np

from mfv_jsb.jit import kernel
from mfv_jsb.results.metrics import H_ERR_LATE_T_S

#: Streamed metrics of a run: sums, extremes and counts.
ACC_FIELDS = ("n", "sum_e1sq", "sum_e2sq", "max_abs_e1_deg", "max_abs_e2", "in_mu1", "in_mu2",
              "in_band1", "in_band2", "de_min_deg", "de_max_deg", "throttle_min", "throttle_max",
              "alpha_min_deg", "alpha_max_deg", "q_min_dps", "q_max_dps", "max_abs_h_err",
              "max_abs_h_err_after_70s")
(A_N, A_E1SQ, A_E2SQ, A_MAX_E1, A_MAX_E2, A_IN_MU1, A_IN_MU2, A_IN_BAND1, A_IN_BAND2,
 A_DE_MIN, A_DE_MAX, A_THR_MIN, A_THR_MAX, A_ALPHA_MIN, A_ALPHA_MAX, A_Q_MIN, A_Q_MAX,
 A_H_ERR, A_H_ERR_LATE) = range(len(ACC_FIELDS))


@kernel
def accumulate(acc, t, e1, e2, mu1, mu2, de, thr, alpha, q, h, h_d, lo1, hi1, lo2, hi2):
    """Add one logged row to ``acc`` (ACC_FIELDS; start from :func:`init_acc`).

    Arguments in :data:`mfv_jsb.loop.compose.ACC_COLUMNS` then ``ACC_PARAMS`` order (the
    envelopes' band factors).
    """
    acc[A_N] += 1.0
    acc[A_E1SQ] += e1 * e1
    acc[A_E2SQ] += e2 * e2
    acc[A_MAX_E1] = max(acc[A_MAX_E1], abs(e1))
    acc[A_MAX_E2] = max(acc[A_MAX_E2], abs(e2))
    acc[A_IN_MU1] += abs(e1) <= mu1
    acc[A_IN_MU2] += abs(e2) <= mu2
    acc[A_IN_BAND1] += -lo1 * mu1 < e1 < hi1 * mu1
    acc[A_IN_BAND2] += -lo2 * mu2 < e2 < hi2 * mu2
    acc[A_DE_MIN] = min(acc[A_DE_MIN], de)
    acc[A_DE_MAX] = max(acc[A_DE_MAX], de)
    acc[A_THR_MIN] = min(acc[A_THR_MIN], thr)
    acc[A_THR_MAX] = max(acc[A_THR_MAX], thr)
    acc[A_ALPHA_MIN] = min(acc[A_ALPHA_MIN], alpha)
    acc[A_ALPHA_MAX] = max(acc[A_ALPHA_MAX], alpha)
    acc[A_Q_MIN] = min(acc[A_Q_MIN], q)
    acc[A_Q_MAX] = max(acc[A_Q_MAX], q)
    h_err = abs(h - h_d)
    acc[A_H_ERR] = max(acc[A_H_ERR], h_err)
    if t >= H_ERR_LATE_T_S:
        acc[A_H_ERR_LATE] = max(acc[A_H_ERR_LATE], h_err)


def init_acc(n_runs: int) -> np.ndarray:
    """Empty streamed metrics for ``n_runs`` runs, shape (n_runs, len(ACC_FIELDS))."""
    acc = np.zeros((n_runs, len(ACC_FIELDS)))
    acc[:, [A_DE_MIN, A_THR_MIN, A_ALPHA_MIN, A_Q_MIN]] = math.inf
    # Maxima start at -inf, so a run with no sample reports NaN (None), not 0.
    acc[:, [A_MAX_E1, A_MAX_E2, A_DE_MAX, A_THR_MAX, A_ALPHA_MAX, A_Q_MAX, A_H_ERR,
            A_H_ERR_LATE]] = -math.inf
    return acc
