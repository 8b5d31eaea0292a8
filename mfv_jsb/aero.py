"""The aircraft's data read back from ``aircraft/mfv/mfv.xml``: one source of truth for both plants.

The reduced model never sees :mod:`mfv_jsb.aerogen`; it parses the same XML JSBSim loads and
interpolates the tables by JSBSim's rule (linear in each variable, clamped at the edges).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from bisect import bisect_right
from dataclasses import dataclass
from pathlib import Path

from mfv_jsb import paths, units

#: xi-scheduled linear terms, in the order :meth:`AeroData.coefficients` returns them.
LINEAR_TERMS = ("CL_de", "CL_q", "CL_alphadot", "CD_de", "Cm_de", "Cm_q", "Cm_alphadot")


@dataclass(frozen=True)
class AeroData:
    """Mass, geometry and aerodynamic tables of the vehicle, in SI units.

    Tables are stored as tuples of rows for fast pure-Python lookups; ``alpha_rad`` and ``xi``
    are the breakpoints.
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

    def coefficients(self, alpha: float, xi: float) -> tuple[float, ...]:
        """(C_L, C_D, C_m) of the basic tables, then the LINEAR_TERMS, at (alpha, xi).

        Bilinear interpolation clamped at the edges, the same rule as JSBSim's FGTable.
        """
        ia, fa = _locate(self.alpha_rad, alpha)
        ix, fx = _locate(self.xi, xi)
        out = [_bilinear(t, ia, fa, ix, fx) for t in (self.CL, self.CD, self.Cm)]
        lo, hi = self.linear[ix], self.linear[ix + 1]
        out.extend(a + fx * (b - a) for a, b in zip(lo, hi))
        return tuple(out)

    def linear_range_max(self, xi: float) -> float:
        """End of the linear lift range (rad) at deformation ``xi``."""
        ix, fx = _locate(self.xi, xi)
        return self.alpha_knee[ix] + fx * (self.alpha_knee[ix + 1] - self.alpha_knee[ix])


def _locate(grid: tuple[float, ...], x: float) -> tuple[int, float]:
    """Lower index and fraction of ``x`` in ``grid``, clamped (JSBSim's table rule)."""
    n = len(grid)
    if x <= grid[0]:
        return 0, 0.0
    if x >= grid[-1]:
        return n - 2, 1.0
    i = bisect_right(grid, x) - 1
    return i, (x - grid[i]) / (grid[i + 1] - grid[i])


def _bilinear(t: tuple[tuple[float, ...], ...], ia: int, fa: float, ix: int, fx: float) -> float:
    r0, r1 = t[ia], t[ia + 1]
    a = r0[ix] + fx * (r0[ix + 1] - r0[ix])
    b = r1[ix] + fx * (r1[ix + 1] - r1[ix])
    return a + fa * (b - a)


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

    The XML is the one :mod:`mfv_jsb.aerogen` writes: English units (converted here with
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
