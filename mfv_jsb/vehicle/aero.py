"""The aircraft's data read back from ``aircraft/mfv/mfv.xml``: one source of truth for both plants.

The reduced model never sees :mod:`mfv_jsb.vehicle.aerogen`; it parses the same XML JSBSim loads and
interpolates the tables by JSBSim's rule (linear in each variable, clamped at the edges).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import cached_property, lru_cache
from pathlib import Path

import numpy as np

from mfv_jsb.vehicle import paths
from mfv_jsb.vehicle import units
from mfv_jsb.jit import kernel

#: xi-scheduled linear terms, in the order :meth:`AeroData.coefficients` returns them.
LINEAR_TERMS = ("CL_de", "CL_q", "CL_alphadot", "CD_de", "Cm_de", "Cm_q", "Cm_alphadot")
_N_LINEAR = len(LINEAR_TERMS)


@dataclass(frozen=True)
class AeroData:
    """Mass, geometry and aerodynamic tables of the vehicle, in SI units.

    Tables are stored as tuples of rows; ``alpha_rad`` and ``xi`` are the breakpoints. The
    kernels read them packed into one float64 array (:attr:`packed`, built once).
    """

    mass: float            # kg
    Iyy: float             # kg m^2
    S_w: float             # m^2
    c_A: float             # m
    b0: float              # m
    thrust_max: float      # N per unit throttle
    alpha_rad: tuple[float, ...]
    xi: tuple[float, ...]
    CL: tuple[tuple[float, ...], ...]
    CD: tuple[tuple[float, ...], ...]
    Cm: tuple[tuple[float, ...], ...]
    linear: tuple[tuple[float, ...], ...]   # one row per xi breakpoint, columns LINEAR_TERMS
    alpha_knee: tuple[float, ...]           # end of the linear lift range per xi breakpoint

    @property
    def alpha_range(self) -> tuple[float, float]:
        """The tables' alpha span (rad); outside it JSBSim clamps, so runs stop there."""
        return self.alpha_rad[0], self.alpha_rad[-1]

    @cached_property
    def packed(self) -> np.ndarray:
        """The tables as one flat float64 array for the kernels (layout: :func:`pack_tables`)."""
        return pack_tables(self)

    def coefficients(self, alpha: float, xi: float) -> tuple[float, ...]:
        """(C_L, C_D, C_m) of the basic tables, then the LINEAR_TERMS, at (alpha, xi).

        Bilinear interpolation clamped at the edges, the same rule as JSBSim's FGTable.
        """
        return coefficients_kernel(self.packed, float(alpha), float(xi))

    def linear_range_max(self, xi: float) -> float:
        """End of the linear lift range (rad) at deformation ``xi``."""
        return linear_range_max_kernel(self.packed, float(xi))


def pack_tables(data: AeroData) -> np.ndarray:
    """``[n_alpha, n_xi, alpha..., xi..., CL, CD, Cm (row-major n_alpha x n_xi),
    linear (n_xi x 7), alpha_knee (n_xi)]`` as float64."""
    parts = [[len(data.alpha_rad), len(data.xi)], data.alpha_rad, data.xi]
    parts += [v for t in (data.CL, data.CD, data.Cm) for v in t]
    parts += list(data.linear) + [data.alpha_knee]
    return np.array([v for part in parts for v in part], dtype=np.float64)


@kernel
def _locate(A: np.ndarray, start: int, n: int, x: float) -> tuple[int, float]:
    """Lower index and fraction of ``x`` in the grid ``A[start:start + n]``, clamped (JSBSim's rule)."""
    if x <= A[start]:
        return 0, 0.0
    if x >= A[start + n - 1]:
        return n - 2, 1.0
    lo, hi = 0, n
    while lo < hi:                      # bisect_right
        mid = (lo + hi) // 2
        if x < A[start + mid]:
            hi = mid
        else:
            lo = mid + 1
    i = min(lo - 1, n - 2)              # a NaN x lands here: NaN fraction, index in range
    x0 = A[start + i]
    return i, (x - x0) / (A[start + i + 1] - x0)


@kernel
def _bilinear(A: np.ndarray, table: int, nx: int, ia: int, fa: float, ix: int, fx: float) -> float:
    r0 = table + ia * nx
    r1 = r0 + nx
    a = A[r0 + ix] + fx * (A[r0 + ix + 1] - A[r0 + ix])
    b = A[r1 + ix] + fx * (A[r1 + ix + 1] - A[r1 + ix])
    return a + fa * (b - a)


@kernel
def coefficients_kernel(A: np.ndarray, alpha: float, xi: float):
    """(CL, CD, Cm, CL_de, CL_q, CL_ad, CD_de, Cm_de, Cm_q, Cm_ad) at (alpha, xi) from packed tables."""
    na, nx = int(A[0]), int(A[1])
    ia, fa = _locate(A, 2, na, alpha)
    ix, fx = _locate(A, 2 + na, nx, xi)
    tab = 2 + na + nx
    CL = _bilinear(A, tab, nx, ia, fa, ix, fx)
    CD = _bilinear(A, tab + na * nx, nx, ia, fa, ix, fx)
    Cm = _bilinear(A, tab + 2 * na * nx, nx, ia, fa, ix, fx)
    lo = tab + 3 * na * nx + ix * _N_LINEAR
    hi = lo + _N_LINEAR
    f = fx
    return (CL, CD, Cm,
            A[lo] + f * (A[hi] - A[lo]), A[lo + 1] + f * (A[hi + 1] - A[lo + 1]),
            A[lo + 2] + f * (A[hi + 2] - A[lo + 2]), A[lo + 3] + f * (A[hi + 3] - A[lo + 3]),
            A[lo + 4] + f * (A[hi + 4] - A[lo + 4]), A[lo + 5] + f * (A[hi + 5] - A[lo + 5]),
            A[lo + 6] + f * (A[hi + 6] - A[lo + 6]))


@kernel
def linear_range_max_kernel(A: np.ndarray, xi: float) -> float:
    """End of the linear lift range (rad) at ``xi`` from packed tables."""
    na, nx = int(A[0]), int(A[1])
    ix, fx = _locate(A, 2 + na, nx, xi)
    knee = 2 + na + nx + 3 * na * nx + nx * _N_LINEAR
    return A[knee + ix] + fx * (A[knee + ix + 1] - A[knee + ix])


# ----------------------------------------------------------------------------- parsing

def _numbers(text: str) -> list[float]:
    return [float(v) for v in text.split()]


def _tables(root: ET.Element) -> dict[str, ET.Element]:
    return {t.get("name"): t for t in root.iter("table") if t.get("name")}


def _table_2d(el: ET.Element) -> tuple[tuple[float, ...], tuple[float, ...], list[list[float]]]:
    lines = [ln.split() for ln in el.findtext("tableData").strip().splitlines()]
    cols = tuple(float(v) for v in lines[0])
    rows = tuple(float(ln[0]) for ln in lines[1:])
    data = [[float(v) for v in ln[1:]] for ln in lines[1:]]
    return rows, cols, data


def _table_1d(el: ET.Element) -> tuple[tuple[float, ...], list[float]]:
    pairs = [ln.split() for ln in el.findtext("tableData").strip().splitlines()]
    return tuple(float(p[0]) for p in pairs), [float(p[1]) for p in pairs]


def _value(root: ET.Element, path: str, unit: str) -> float:
    el = root.find(path)
    if el is None or el.get("unit") != unit:
        raise ValueError(f"aircraft XML: {path} must be given in {unit}")
    return float(el.text)


def parse_aircraft(xml_text: str) -> AeroData:
    """Read mass, geometry and the aerodynamic tables from the aircraft XML text.

    The XML is the one :mod:`mfv_jsb.vehicle.aerogen` writes: English units (converted here with
    JSBSim's constants), named tables ``aero/coefficient/<name>`` over ``aero/alpha-rad`` and
    ``morph/xi``.
    """
    root = ET.fromstring(xml_text)
    tabs = _tables(root)
    alpha, xi, CL = _table_2d(tabs["aero/coefficient/CL_basic"])
    grids = {k: _table_2d(tabs[f"aero/coefficient/{k}"]) for k in ("CD_basic", "Cm_basic")}
    for name, (a2, x2, _) in grids.items():
        if a2 != alpha or x2 != xi:
            raise ValueError(f"aircraft XML: table {name} has a grid different from CL_basic")
    linear_cols = []
    for name in (*LINEAR_TERMS, "alpha-knee"):
        key = f"aero/coefficient/{name}" if name != "alpha-knee" else "aero/alpha-knee-rad"
        x1, vals = _table_1d(tabs[key])
        if x1 != xi:
            raise ValueError(f"aircraft XML: table {key} has xi breakpoints different from CL_basic")
        linear_cols.append(vals)
    knee = tuple(linear_cols.pop())
    ft, ft2 = units.FT_TO_M, units.FT_TO_M**2
    thrust_lbf = None
    for force in root.iter("force"):
        if force.get("name") == "thrust":
            thrust_lbf = float(force.find("function/product/value").text)
    if thrust_lbf is None:
        raise ValueError("aircraft XML: no external force named 'thrust'")
    return AeroData(
        mass=_value(root, "mass_balance/emptywt", "LBS") / (units.SLUG_TO_LB * units.KG_TO_SLUG),
        Iyy=_value(root, "mass_balance/iyy", "SLUG*FT2") / units.KGM2_TO_SLUGFT2,
        S_w=_value(root, "metrics/wingarea", "FT2") * ft2,
        c_A=_value(root, "metrics/chord", "FT") * ft,
        b0=_value(root, "metrics/wingspan", "FT") * ft,
        thrust_max=thrust_lbf / units.LBF_PER_N,
        alpha_rad=alpha, xi=xi,
        CL=tuple(tuple(r) for r in CL),
        CD=tuple(tuple(r) for r in grids["CD_basic"][2]),
        Cm=tuple(tuple(r) for r in grids["Cm_basic"][2]),
        linear=tuple(zip(*linear_cols)),
        alpha_knee=knee,
    )


def load_aircraft(path: Path | None = None) -> AeroData:
    """Parse ``aircraft/mfv/mfv.xml`` (default: the installed project's)."""
    return parse_aircraft((path or paths.aircraft_file()).read_text())


def aircraft_data(root: Path | None = None) -> AeroData:
    """:func:`load_aircraft` of the aircraft file under ``root`` (default: the installed
    project's), parsed once per process while the file is unchanged (3 ms a parse)."""
    xml = paths.aircraft_file(root)
    return _parsed(xml, xml.stat().st_mtime_ns)


@lru_cache(maxsize=16)
def _parsed(path: Path, mtime_ns: int) -> AeroData:
    return load_aircraft(path)


def derivative_at(data: AeroData, name: str, xi: float, alpha: float = 0.0,
                  d_alpha: float = math.radians(0.5)) -> float:
    """Slope of a basic table (``"CL"``, ``"CD"``, ``"Cm"``) in alpha at (alpha, xi), per rad.

    A central difference over ``d_alpha``; exact in the linear range because the tables are
    piecewise linear with breakpoints at 0.5 deg.
    """
    k = ("CL", "CD", "Cm").index(name)
    hi = data.coefficients(alpha + d_alpha, xi)[k]
    lo = data.coefficients(alpha - d_alpha, xi)[k]
    return (hi - lo) / (2.0 * d_alpha)
