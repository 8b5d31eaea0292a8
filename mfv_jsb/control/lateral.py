"""Lateral-directional control: bank-angle hold with the ailerons, yaw damper and sideslip
suppression with the rudder (the 6-DOF plant only; the paper's controllers are longitudinal).

Successive loop closure after Beard & McLain, *Small Unmanned Aircraft* (2012), sec. 6.3:

    da = sat(k_phi (phi - phi_c) + k_p p + k_i int(phi - phi_c) dt, da_max)      # roll (6.3.1)
    dr = sat(k_r r - k_beta beta - k_ib int(beta) dt, dr_max)                    # yaw (6.3.3)

Signs are those of the aircraft (Nelson's Navion data, aircraft/mfv/mfv.xml): C_l_da < 0 and
C_n_dr < 0, so a positive aileron rolls left and a positive rudder yaws left; every gain is
positive. The integrators stop while their surface is saturated (conditional integration,
[choice]: the simplest anti-windup).

Gains (:func:`design`) from B&M's roll model phi'' = -a1 phi' + a2 da (sec. 6.3.1) at the
design point: a1 = -qbar S b C_l_p (b / 2V) / I_xx, a2 = qbar S b |C_l_da| / I_xx; B&M's rule
k_phi = da_max / e_phi_max, wn = sqrt(a2 k_phi), k_p = (2 zeta wn - a1) / a2, and an integrator
zero at wn / 5. The yaw loop places the Dutch roll (w^2 ~ N_beta + |N_dr| k_beta, 2 zeta w ~
-N_r - Y_beta / V + |N_dr| k_r, Stevens & Lewis, *Aircraft Control and Simulation*, 3rd ed.,
sec. 4.5 yaw damper) and adds a slow sideslip integrator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from mfv_jsb.checks import require_finite, require_non_negative, require_positive
from mfv_jsb.jit import block, kernel
from mfv_jsb.vehicle.atmosphere import density

if TYPE_CHECKING:
    from mfv_jsb.vehicle import aerogen

__all__ = ["LateralParams", "DEFAULT", "default", "design", "FIELDS", "STATE", "pack", "lateral_kernel"]


@dataclass(frozen=True, slots=True)
class LateralParams:
    """Gains [rad/rad, s, 1/s] and limits [rad] of the lateral-directional law (module docstring)."""

    phi_cmd: float = 0.0
    k_phi: float = 1.0
    k_p: float = 0.1
    k_i: float = 0.2
    k_r: float = 0.5
    k_beta: float = 0.5
    k_ib: float = 0.1
    da_max: float = math.radians(20.0)
    dr_max: float = math.radians(25.0)

    def __post_init__(self) -> None:
        require_finite(self, "phi_cmd")
        require_non_negative(self, "k_phi", "k_p", "k_i", "k_r", "k_beta", "k_ib")
        require_positive(self, "da_max", "dr_max")


def design(V: float = 50.0, h: float = 3000.0, inp: aerogen.AeroInputs | None = None) -> LateralParams:
    """The default gains at the design point (V [m/s], h [m]; the paper's cruise), xi = 0, of
    the vehicle ``inp`` (default: :data:`mfv_jsb.vehicle.aerogen.INPUTS`).

    [choice] da_max 20 deg and dr_max 25 deg (the realistic servos' travel, docs/realism.md);
    e_phi_max 15 deg and zeta 0.9 in roll (B&M's rule); Dutch roll wn 2.1 rad/s, zeta 0.7;
    integrator zeros at a fifth of each loop's frequency.
    """
    if inp is None:
        from mfv_jsb.vehicle import aerogen          # [choice] on first use: 17 ms of every import
        inp = aerogen.INPUTS
    if not (inp.Cl_da.value < 0.0 and inp.Cn_dr.value < 0.0):
        raise ValueError("the law's signs assume C_l_da < 0 and C_n_dr < 0")
    qSb = 0.5 * density(h) * V * V * inp.S_w.value * inp.b0.value
    b2V = inp.b0.value / (2.0 * V)
    da_max, dr_max = math.radians(20.0), math.radians(25.0)
    a1 = -qSb * inp.Cl_p.value * b2V / inp.Ixx.value
    a2 = qSb * -inp.Cl_da.value / inp.Ixx.value
    k_phi = da_max / math.radians(15.0)
    wn = math.sqrt(a2 * k_phi)
    k_p = (2.0 * 0.9 * wn - a1) / a2
    k_i = k_phi * wn / 5.0
    n_beta = qSb * inp.Cn_beta.value / inp.Izz.value
    n_r = qSb * inp.Cn_r.value * b2V / inp.Izz.value
    n_dr = qSb * -inp.Cn_dr.value / inp.Izz.value
    y_beta_V = qSb / inp.b0.value * inp.CY_beta.value / (inp.mass.value * V)
    w_dr = 2.1
    k_beta = max(0.0, (w_dr * w_dr - n_beta) / n_dr)
    k_r = max(0.0, (2.0 * 0.7 * w_dr + n_r + y_beta_V) / n_dr)
    return LateralParams(0.0, k_phi, k_p, k_i, k_r, k_beta, k_beta * w_dr / 5.0, da_max, dr_max)


@lru_cache(maxsize=1)
def default() -> LateralParams:
    """The default law: :func:`design` at the paper's cruise (50 m/s, 3000 m).

    [choice] Designed on first use, not at import: the design evaluates the compiled density
    kernel, and loading the first compiled kernel starts numba (about 0.4 s), which
    ``mfv-jsb validate`` and ``--help`` never need.
    """
    return design()


def __getattr__(name: str):
    if name == "DEFAULT":        # the law :func:`default` designs, under its earlier name
        return default()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

FIELDS = tuple(f.name for f in fields(LateralParams))
PHI_CMD, K_PHI, K_P, K_I, K_R, K_BETA, K_IB, DA_MAX, DR_MAX = range(len(FIELDS))
#: Run state: the bank-error and sideslip integrals.
STATE = ("i_phi", "i_beta")


def pack(params: LateralParams) -> tuple[float, ...]:
    """The FIELDS block of ``params``."""
    return block(FIELDS, (getattr(params, f) for f in FIELDS))


@kernel
def lateral_kernel(p: np.ndarray, o: int, s: np.ndarray, so: int, dt: float, phi: float,
                   beta: float, roll_rate: float, yaw_rate: float) -> tuple[float, float]:
    """(da, dr) [rad] from bank, sideslip, body roll and yaw rates; integrals in ``s[so:so+2]``."""
    e = phi - p[o + PHI_CMD]
    lim_a, lim_r = p[o + DA_MAX], p[o + DR_MAX]
    da = p[o + K_PHI] * e + p[o + K_P] * roll_rate + p[o + K_I] * s[so]
    dr = p[o + K_R] * yaw_rate - p[o + K_BETA] * beta - p[o + K_IB] * s[so + 1]
    if abs(da) < lim_a:
        s[so] += e * dt
    else:
        da = math.copysign(lim_a, da)
    if abs(dr) < lim_r:
        s[so + 1] += beta * dt
    else:
        dr = math.copysign(lim_r, dr)
    return da, dr
