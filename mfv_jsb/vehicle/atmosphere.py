"""US 1976 standard atmosphere exactly as JSBSim 1.3 computes it (FGStandardAtmosphere).

Same constants, same geopotential conversion, same layer table (geopotential ft, Rankine), so
that the reduced model's density equals JSBSim's to rounding. Computed in JSBSim's English units
internally and returned in SI.
"""

from __future__ import annotations

import math

from mfv_jsb.vehicle import units
from mfv_jsb.jit import kernel

_FT = units.FT_TO_M
_R_STAR = 8.31432 * units.KG_TO_SLUG / (1.8 * _FT * _FT)   # JSBSim Rstar, English units
_M_AIR = 28.9645 * units.KG_TO_SLUG / 1000.0
R_DRY = _R_STAR / _M_AIR                                     # ft lbf / (slug R)
G0 = 9.80665 / _FT                                           # ft/s^2
EARTH_RADIUS_FT = 6356766.0 / _FT                            # for the geopotential altitude
SL_PRESSURE_PSF = 2116.228
# (geopotential altitude ft, temperature R), JSBSim's StdAtmosTemperatureTable.
_LAYERS = (
    (0.0, 518.67), (36089.2388, 389.97), (65616.7979, 389.97), (104986.8766, 411.57),
    (154199.4751, 487.17), (167322.8346, 487.17), (232939.6325, 386.37),
    (278385.8268, 336.5028), (298556.4304, 336.5028),
)
_LAPSE = tuple((t1 - t0) / (h1 - h0) for (h0, t0), (h1, t1) in zip(_LAYERS, _LAYERS[1:]))


def _pressure_breakpoints() -> tuple[float, ...]:
    p = [SL_PRESSURE_PSF]
    for (h0, t0), lapse, (h1, _) in zip(_LAYERS, _LAPSE, _LAYERS[1:]):
        dh = h1 - h0
        if lapse != 0.0:
            p.append(p[-1] * (t0 / (t0 + lapse * dh)) ** (G0 / (R_DRY * lapse)))
        else:
            p.append(p[-1] * math.exp(-G0 * dh / (R_DRY * t0)))
    return tuple(p)


_P_BREAK = _pressure_breakpoints()
_SLUGFT3_TO_KGM3 = 1.0 / units.KGM3_TO_SLUGFT3
# Flat tuples (numba freezes them as constants).
_H_B = tuple(h for h, _ in _LAYERS)
_T_B = tuple(t for _, t in _LAYERS)
_N_LAYERS = len(_LAPSE)
#: Highest geometric altitude the table holds [m] (its top layer, 298 556 ft geopotential, ~91 km).
MAX_ALTITUDE_M = _H_B[-1] * EARTH_RADIUS_FT / (EARTH_RADIUS_FT - _H_B[-1]) * _FT


def altitude_problem(h_m: float) -> str | None:
    """Why the standard atmosphere cannot give the air at ``h_m`` [m], or None.

    Parameters
    ----------
    h_m : float
        Geometric altitude above sea level.
    """
    if not math.isfinite(h_m):
        return f"must be a finite altitude, got {h_m!r}"
    if h_m > MAX_ALTITUDE_M:
        return f"is above the standard-atmosphere table ({MAX_ALTITUDE_M:.0f} m), got {h_m:g}"
    return None


@kernel
def density_kernel(h_m: float) -> float:
    """Air density (kg/m^3) at geometric altitude ``h_m``; NaN above the table."""
    h_ft = h_m / _FT
    H = h_ft * EARTH_RADIUS_FT / (EARTH_RADIUS_FT + h_ft)   # geopotential altitude
    b = 0
    while b < _N_LAYERS - 1 and H >= _H_B[b + 1]:
        b += 1
    if H > _H_B[_N_LAYERS]:
        return math.nan
    h_b, t_b = _H_B[b], _T_B[b]
    lapse, dh = _LAPSE[b], H - h_b
    T = t_b + lapse * dh
    if lapse != 0.0:
        p = _P_BREAK[b] * (t_b / T) ** (G0 / (R_DRY * lapse))
    else:
        p = _P_BREAK[b] * math.exp(-G0 * dh / (R_DRY * t_b))
    return p / (R_DRY * T) * _SLUGFT3_TO_KGM3


def density(h_m: float) -> float:
    """Air density (kg/m^3) at geometric altitude ``h_m`` above sea level (standard day).

    Raises
    ------
    ValueError
        Above the table (about 91 km), where JSBSim switches to other models.
    """
    rho = density_kernel(float(h_m))
    if math.isnan(rho) and not math.isnan(h_m):
        raise ValueError(f"altitude {h_m} m is above the standard-atmosphere table")
    return rho
