"""Aerodynamic tables of the span-morphing vehicle: Navion data at xi = 0, span rules for xi > 0.

The paper's coefficients C_L(xi), C_D(xi), C_m(xi) come from an unpublished thesis. Its mass and
geometry are the Ryan Navion's, so this module rebuilds the tables from the Navion's published
derivatives (Nelson, *Flight Stability and Automatic Control*, App. B) and classical span-scaling
methods (Helmbold/DATCOM lift slope, lifting-line downwash, Raymer's Oswald trend). Every input
is a field of :class:`AeroInputs` with its source or the word "assumption"; the same provenance
goes into the generated data sheet ``docs/aero-data.md`` and the aircraft XML's comments.
The lateral-directional derivatives are Nelson's stability-axis values; with
:data:`STABILITY_AXES_ON` the aircraft applies them in that frame (data sheet, "Frames").

Run ``python -m mfv_jsb.vehicle.aerogen`` to regenerate ``aircraft/mfv/mfv.xml`` and the data sheet; a
test fails when the committed files drift from what this module writes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from mfv_jsb.realism.config import PROFILES
from mfv_jsb.vehicle import units
from mfv_jsb.vehicle.model import SCALE_NAMES
from mfv_jsb.vehicle.paths import write_generated

# Provenance labels used in the data sheet.
NELSON = "Nelson, Flight Stability and Automatic Control, 2nd ed., App. B (Navion)"
TEPER = "Teper 1969 (Navion data, via Nelson)"
PAPER = "paper, Table 3"
ASSUMPTION = "assumption"


@dataclass(frozen=True, slots=True)
class Sourced:
    """A number and where it comes from."""

    value: float
    unit: str
    source: str
    note: str = ""


@dataclass(frozen=True, slots=True)
class AeroInputs:
    """Every input of the table generator, with its source (aero-data.md of the brief)."""

    # Mass and geometry (paper Table 3 = Navion).
    mass: Sourced = Sourced(1247.0, "kg", PAPER)
    S_w: Sourced = Sourced(17.09, "m^2", PAPER, "fixed reference area of every coefficient")
    c_A: Sourced = Sourced(1.74, "m", PAPER, "mean aerodynamic chord, fixed reference")
    b0: Sourced = Sourced(10.18, "m", NELSON, "span at xi = 0")
    Ixx: Sourced = Sourced(1420.9, "kg m^2", NELSON)
    Iyy: Sourced = Sourced(4067.5, "kg m^2", PAPER, "kept constant over xi, as in the paper")
    Izz: Sourced = Sourced(4786.0, "kg m^2", NELSON)
    thrust_max: Sourced = Sourced(2130.0, "N", PAPER, "T = T_dt * throttle, throttle in [0, 1]")
    # Navion longitudinal derivatives at xi = 0 (per rad).
    CL_ref: Sourced = Sourced(0.41, "-", NELSON, "taken as C_L at alpha = 0, de = 0 (assumption)")
    CD_ref: Sourced = Sourced(0.05, "-", NELSON, "drag at C_L_ref fixes C_Dp")
    CL_alpha: Sourced = Sourced(4.44, "1/rad", NELSON)
    CD_alpha: Sourced = Sourced(0.33, "1/rad", NELSON, "not used: see oswald_e0")
    Cm_alpha: Sourced = Sourced(-0.683, "1/rad", NELSON)
    CL_alphadot: Sourced = Sourced(0.0, "1/rad", NELSON)
    Cm_alphadot: Sourced = Sourced(-4.36, "1/rad", NELSON)
    CL_q: Sourced = Sourced(3.8, "1/rad", NELSON)
    Cm_q: Sourced = Sourced(-9.96, "1/rad", NELSON)
    CL_de: Sourced = Sourced(0.355, "1/rad", NELSON)
    Cm_de: Sourced = Sourced(-0.923, "1/rad", NELSON)
    CD_de: Sourced = Sourced(0.0, "1/rad", ASSUMPTION, "no documented estimate")
    Cm0: Sourced = Sourced(0.0, "-", ASSUMPTION, "gives a trim elevator of about -2 deg")
    # Navion lateral-directional derivatives (per rad), kept over xi.
    CY_beta: Sourced = Sourced(-0.564, "1/rad", NELSON)
    Cl_beta: Sourced = Sourced(-0.074, "1/rad", NELSON)
    Cn_beta: Sourced = Sourced(0.071, "1/rad", NELSON)
    Cl_p: Sourced = Sourced(-0.410, "1/rad", NELSON)
    Cn_p: Sourced = Sourced(-0.0575, "1/rad", NELSON)
    Cl_r: Sourced = Sourced(0.107, "1/rad", NELSON)
    Cn_r: Sourced = Sourced(-0.125, "1/rad", NELSON)
    Cl_da: Sourced = Sourced(-0.134, "1/rad", NELSON)
    Cn_da: Sourced = Sourced(-0.0035, "1/rad", NELSON)
    CY_dr: Sourced = Sourced(0.157, "1/rad", NELSON)
    Cl_dr: Sourced = Sourced(0.107, "1/rad", NELSON)
    Cn_dr: Sourced = Sourced(-0.072, "1/rad", NELSON)
    # Tail and wing section.
    S_t: Sourced = Sourced(3.99, "m^2", NELSON, "horizontal tail area")
    AR_t: Sourced = Sourced(4.0, "-", NELSON, "horizontal tail aspect ratio")
    V_H: Sourced = Sourced(0.66, "-", NELSON, "tail volume ratio")
    a0_section: Sourced = Sourced(0.097 * 180.0 / math.pi, "1/rad", NELSON, "0.097 per deg")
    # Assumptions of the xi = 0 build.
    oswald_e0: Sourced = Sourced(0.75, "-", ASSUMPTION,
                                 "Nelson's C_D_alpha = 0.33 implies e = 0.58 and no climb margin")
    # Span morphing (telescoping outer panels).
    span_gain: Sourced = Sourced(0.4, "-", ASSUMPTION, "b(xi) = b0 (1 + 0.4 xi): +40 % span at xi = 1")
    c_tip: Sourced = Sourced(1.185, "m", ASSUMPTION, "chord of the telescoping panels")
    cf_skin: Sourced = Sourced(0.0055, "-", ASSUMPTION, "skin friction of the added wetted area")
    cg_aft_of_ac: Sourced = Sourced(0.045, "-", ASSUMPTION, "h_cg - h_ac of the wing-body, in chords")
    # Beyond the linear range.
    CL_knee: Sourced = Sourced(1.3, "-", ASSUMPTION, "end of the linear lift range")
    CL_max: Sourced = Sourced(1.5, "-", ASSUMPTION, "maximum lift, reached with zero slope")
    CL_floor: Sourced = Sourced(0.9, "-", ASSUMPTION, "post-stall lift plateau")
    CD_separation: Sourced = Sourced(1.0, "1/rad^2", ASSUMPTION,
                                     "extra drag k (alpha - alpha_knee)^2 past the knee")


INPUTS = AeroInputs()

#: Table grid: alpha rows (deg) and xi columns. Linear interpolation (JSBSim's rule) is exact in
#: the linear lift range; 0.5 deg keeps the quadratic drag polar within 2e-5 of the formula.
ALPHA_GRID_DEG = tuple(-10.0 + 0.5 * i for i in range(61))
XI_GRID = tuple(round(0.1 * i, 1) for i in range(11))


@dataclass(frozen=True, slots=True)
class SpanGeometry:
    """Wing geometry at one deformation xi."""

    xi: float
    span_m: float
    area_m2: float
    aspect_ratio: float


@dataclass(frozen=True, slots=True)
class Derivatives:
    """Longitudinal coefficients at one xi (per rad, referenced to S_w and c_A)."""

    xi: float
    CL0: float
    CL_alpha: float
    CDp: float
    K: float
    Cm0: float
    Cm_alpha: float
    Cm_alphadot: float
    CL_alphadot: float
    CL_q: float
    Cm_q: float
    CL_de: float
    Cm_de: float
    CD_de: float
    downwash_gradient: float
    oswald_e: float


def geometry(xi: float, inp: AeroInputs = INPUTS) -> SpanGeometry:
    """Span, planform area and aspect ratio of the telescoping wing (assumed geometry).

    b(xi) = b0 (1 + span_gain xi), S(xi) = S0 + c_tip (b(xi) - b0), AR = b^2 / S.
    """
    b = inp.b0.value * (1.0 + inp.span_gain.value * xi)
    S = inp.S_w.value + inp.c_tip.value * (b - inp.b0.value)
    return SpanGeometry(xi, b, S, b * b / S)


def lift_slope(aspect_ratio: float, inp: AeroInputs = INPUTS) -> float:
    """Helmbold / DATCOM lift slope of a straight wing per its own area, 1/rad."""
    kappa = inp.a0_section.value / (2.0 * math.pi)
    return 2.0 * math.pi * aspect_ratio / (2.0 + math.sqrt(4.0 + (aspect_ratio / kappa) ** 2))


def raymer_oswald(aspect_ratio: float) -> float:
    """Raymer's straight-wing Oswald factor trend e = 1.78 (1 - 0.045 AR^0.68) - 0.64."""
    return 1.78 * (1.0 - 0.045 * aspect_ratio**0.68) - 0.64


def derivatives(xi: float, inp: AeroInputs = INPUTS) -> Derivatives:
    """Longitudinal derivatives at deformation xi by the span-scaling rules of aero-data.md."""
    g0, g = geometry(0.0, inp), geometry(xi, inp)
    a_w0, a_w = lift_slope(g0.aspect_ratio, inp), lift_slope(g.aspect_ratio, inp)
    a_t = lift_slope(inp.AR_t.value, inp)
    deda0 = 2.0 * a_w0 / (math.pi * g0.aspect_ratio)
    deda = 2.0 * a_w / (math.pi * g.aspect_ratio)
    tail_share = a_t * inp.S_t.value / inp.S_w.value
    wing_body0 = inp.CL_alpha.value - tail_share * (1.0 - deda0)
    lift_ratio = a_w * g.area_m2 / (a_w0 * g0.area_m2)  # wing-body lift scales with a_w S
    wing_body = wing_body0 * lift_ratio
    CL_alpha = wing_body + tail_share * (1.0 - deda)
    CL0 = inp.CL_ref.value * lift_ratio
    arm = inp.cg_aft_of_ac.value
    Cm_alpha = (inp.Cm_alpha.value + (wing_body - wing_body0) * arm
                - a_t * inp.V_H.value * ((1.0 - deda) - (1.0 - deda0)))
    Cm0 = inp.Cm0.value + (CL0 - inp.CL_ref.value) * arm
    # Oswald factor: Raymer's trend rescaled to e0 at xi = 0.
    e = raymer_oswald(g.aspect_ratio) * inp.oswald_e0.value / raymer_oswald(g0.aspect_ratio)
    # [choice] induced drag referenced to the fixed S_w: D_i / (Q S_w) = C_L^2 S_w / (pi e b^2),
    # i.e. K = 1 / (pi e AR) * S_w / S(xi); equal to 1 / (pi e AR) at xi = 0.
    K = inp.S_w.value / (math.pi * e * g.span_m**2)
    K0 = 1.0 / (math.pi * inp.oswald_e0.value * g0.aspect_ratio)
    CDp0 = inp.CD_ref.value - K0 * inp.CL_ref.value**2
    CDp = CDp0 + inp.cf_skin.value * 2.0 * (g.area_m2 - g0.area_m2) / inp.S_w.value
    return Derivatives(
        xi=xi, CL0=CL0, CL_alpha=CL_alpha, CDp=CDp, K=K, Cm0=Cm0, Cm_alpha=Cm_alpha,
        Cm_alphadot=inp.Cm_alphadot.value * deda / deda0, CL_alphadot=inp.CL_alphadot.value,
        CL_q=inp.CL_q.value, Cm_q=inp.Cm_q.value, CL_de=inp.CL_de.value, Cm_de=inp.Cm_de.value,
        CD_de=inp.CD_de.value, downwash_gradient=deda, oswald_e=e,
    )


#: Lateral-directional terms: XML name -> (AeroInputs field, span rule). Rules (coefficients
#: referenced to S_w and the current span b, [choice] strip theory for the wing terms):
#: ``"roll_damping"`` C_lp ~ a_w J2 / b^2, ``"dihedral"`` C_lbeta ~ a_w J1 / b, ``"wing_rate"``
#: (C_lr, C_np) ~ J2 / b^2, ``"moment"`` (tail, fuselage, inboard aileron: dimensional moment
#: unchanged) ~ 1 / b, ``"rate"`` (C_nr: dimensional damping unchanged) ~ 1 / b^2, ``"force"``
#: (side force, referenced to S_w only) unchanged.
LATERAL_TERMS = {
    "CY_beta": ("CY_beta", "force"), "CY_dr": ("CY_dr", "force"),
    "Cl_beta": ("Cl_beta", "dihedral"), "Cl_p": ("Cl_p", "roll_damping"), "Cl_r": ("Cl_r", "wing_rate"),
    "Cl_da": ("Cl_da", "moment"), "Cl_dr": ("Cl_dr", "moment"),
    "Cn_beta": ("Cn_beta", "moment"), "Cn_p": ("Cn_p", "wing_rate"), "Cn_r": ("Cn_r", "rate"),
    "Cn_da": ("Cn_da", "moment"), "Cn_dr": ("Cn_dr", "moment"),
}


def chord_moment(n: int, xi: float, inp: AeroInputs = INPUTS) -> float:
    """J_n = integral of c(y) y^n dy over the half span (m^(n+2)): the tapered inner wing
    (root chord from S_w = b0 (c_r + c_tip) / 2) plus the telescoping panel of chord c_tip."""
    b0, ct = inp.b0.value, inp.c_tip.value
    cr = 2.0 * inp.S_w.value / b0 - ct
    y0, y1 = 0.5 * b0, 0.5 * geometry(xi, inp).span_m
    inner = cr * y0 ** (n + 1) / (n + 1) + (ct - cr) / y0 * y0 ** (n + 2) / (n + 2)
    return inner + ct * (y1 ** (n + 1) - y0 ** (n + 1)) / (n + 1)


def lateral_derivatives(xi: float, inp: AeroInputs = INPUTS) -> dict[str, float]:
    """The Navion lateral-directional derivatives rescaled to span b(xi) by :data:`LATERAL_TERMS`."""
    g0, g = geometry(0.0, inp), geometry(xi, inp)
    r = g0.span_m / g.span_m
    lift = lift_slope(g.aspect_ratio, inp) / lift_slope(g0.aspect_ratio, inp)
    j1 = chord_moment(1, xi, inp) / chord_moment(1, 0.0, inp)
    j2 = chord_moment(2, xi, inp) / chord_moment(2, 0.0, inp)
    factor = {"force": 1.0, "moment": r, "rate": r * r, "dihedral": lift * j1 * r,
              "roll_damping": lift * j2 * r * r, "wing_rate": j2 * r * r}
    return {name: getattr(inp, f).value * factor[rule] for name, (f, rule) in LATERAL_TERMS.items()}


def panel_centroid(xi: float, inp: AeroInputs = INPUTS) -> float:
    """Spanwise position (m) of a telescoping panel's centroid: a panel of length span_gain b0 / 2,
    stowed inside the wing tip at xi = 0 (assumption), moving out by span_gain b0 xi / 2."""
    length = 0.5 * inp.span_gain.value * inp.b0.value
    return 0.5 * inp.b0.value - 0.5 * length + length * xi


def half_centroid(xi: float, inp: AeroInputs = INPUTS) -> float:
    """Spanwise centre of pressure (m) of one wing half at its own deformation xi: strip theory
    with a uniform section coefficient, y = J1 / J0 (:func:`chord_moment`; the strip
    integration of Nelson's roll-control and roll-damping estimates)."""
    return chord_moment(1, xi, inp) / chord_moment(0, xi, inp)


def asymmetric_moments(alpha: float, xi_left: float, xi_right: float, qbar_S: float,
                       inp: AeroInputs = INPUTS) -> tuple[float, float]:
    """Body rolling and yawing moments (N m, or lbf ft with ``qbar_S`` in lbf and the arms in
    ft: here m) of a wing whose halves sit at different deformations (the asymmetric rules).

    Each half carries half the basic lift and drag at its own span, C_L(alpha, xi_side) / 2 and
    C_D(alpha, xi_side) / 2, at its centre of pressure y_side (:func:`half_centroid`); lift and
    drag resolved into body axes through alpha::

        A_L = C_L,l y_l - C_L,r y_r,    A_D = C_D,l y_l - C_D,r y_r
        l = qbar S / 2 (A_L cos alpha + A_D sin alpha)
        n = qbar S / 2 (A_L sin alpha - A_D cos alpha)

    Exactly zero when ``xi_left == xi_right``. From the formulas (not the tables): the hand
    calculation the XML's ``aero/moment/l_asym`` and ``n_asym`` are checked against.
    """
    dl, dr = derivatives(xi_left, inp), derivatives(xi_right, inp)
    yl, yr = half_centroid(xi_left, inp), half_centroid(xi_right, inp)
    A_L = lift_coefficient(alpha, dl, inp) * yl - lift_coefficient(alpha, dr, inp) * yr
    A_D = drag_coefficient(alpha, dl, inp) * yl - drag_coefficient(alpha, dr, inp) * yr
    half = 0.5 * qbar_S
    return (half * (A_L * math.cos(alpha) + A_D * math.sin(alpha)),
            half * (A_L * math.sin(alpha) - A_D * math.cos(alpha)))


def alpha_knee(d: Derivatives, inp: AeroInputs = INPUTS) -> float:
    """Angle of attack (rad) where the linear lift range ends (C_L = CL_knee)."""
    return (inp.CL_knee.value - d.CL0) / d.CL_alpha


def lift_coefficient(alpha: float, d: Derivatives, inp: AeroInputs = INPUTS) -> float:
    """Basic C_L (de = 0, q = 0): linear, then a quadratic cap to C_L_max and a post-stall plateau."""
    a1 = alpha_knee(d, inp)
    width = 2.0 * (inp.CL_max.value - inp.CL_knee.value) / d.CL_alpha  # zero slope at a1 + width
    if alpha <= a1:
        return d.CL0 + d.CL_alpha * alpha
    x = alpha - a1
    if x <= width:
        return inp.CL_knee.value + d.CL_alpha * x - 0.5 * d.CL_alpha * x * x / width
    past = x - width
    return max(inp.CL_floor.value, inp.CL_max.value - 0.5 * d.CL_alpha * past * past / width)


def drag_coefficient(alpha: float, d: Derivatives, inp: AeroInputs = INPUTS) -> float:
    """Basic C_D: parabolic polar on the basic C_L plus separation drag past the knee."""
    CL = lift_coefficient(alpha, d, inp)
    sep = max(0.0, alpha - alpha_knee(d, inp))
    return d.CDp + d.K * CL * CL + inp.CD_separation.value * sep * sep


def moment_coefficient(alpha: float, d: Derivatives) -> float:
    """Basic C_m (de = 0, q = 0): linear in alpha over the whole table (assumption)."""
    return d.Cm0 + d.Cm_alpha * alpha


@dataclass(frozen=True)
class TableSet:
    """The generated tables: alpha (rad) x xi grids and the xi-scheduled linear terms."""

    alpha_rad: np.ndarray
    xi: np.ndarray
    CL: np.ndarray
    CD: np.ndarray
    Cm: np.ndarray
    per_xi: dict[str, np.ndarray]


#: xi-scheduled linear terms, written as 1-D tables over xi: name in XML -> Derivatives field.
LINEAR_TERMS = {
    "CL_de": "CL_de", "CL_q": "CL_q", "CL_alphadot": "CL_alphadot", "CD_de": "CD_de",
    "Cm_de": "Cm_de", "Cm_q": "Cm_q", "Cm_alphadot": "Cm_alphadot",
}


def build_tables(inp: AeroInputs = INPUTS) -> TableSet:
    """Evaluate the coefficient model on the table grid."""
    alpha = np.radians(np.array(ALPHA_GRID_DEG))
    xis = np.array(XI_GRID)
    ders = [derivatives(float(x), inp) for x in xis]
    CL = np.array([[lift_coefficient(a, d, inp) for d in ders] for a in alpha])
    CD = np.array([[drag_coefficient(a, d, inp) for d in ders] for a in alpha])
    Cm = np.array([[moment_coefficient(a, d) for d in ders] for a in alpha])
    per_xi = {name: np.array([getattr(d, f) for d in ders]) for name, f in LINEAR_TERMS.items()}
    per_xi["alpha_knee"] = np.array([alpha_knee(d, inp) for d in ders])
    lateral = [lateral_derivatives(float(x), inp) for x in xis]
    per_xi.update({name: np.array([lat[name] for lat in lateral]) for name in LATERAL_TERMS})
    return TableSet(alpha, xis, CL, CD, Cm, per_xi)


# ----------------------------------------------------------------------------- XML rendering

def _fmt(x: float) -> str:
    return f"{x:.7f}"


def _table_open(name: str | None) -> str:
    """``<table>``, named (a property JSBSim ties to its value) or not (an unnamed copy)."""
    return f'<table name="{name}">' if name else "<table>"


def _table_2d(name: str | None, data: np.ndarray, alpha: np.ndarray, xi: np.ndarray, pad: str,
              column: str = "morph/xi") -> str:
    head = pad + "    " + " " * 11 + " ".join(f"{x:>11.2f}" for x in xi)
    rows = [pad + "    " + f"{a:>11.7f}" + " ".join(f"{v:>11.7f}" for v in row)
            for a, row in zip(alpha, data)]
    return "\n".join([
        f'{pad}{_table_open(name)}',
        f'{pad}  <independentVar lookup="row">aero/alpha-rad</independentVar>',
        f'{pad}  <independentVar lookup="column">{column}</independentVar>',
        f"{pad}  <tableData>",
        head, *rows,
        f"{pad}  </tableData>",
        f"{pad}</table>",
    ])


def _table_1d(name: str | None, data: np.ndarray, xi: np.ndarray, pad: str,
              row: str = "morph/xi") -> str:
    rows = [f"{pad}    {x:>5.2f} {_fmt(v):>12}" for x, v in zip(xi, data)]
    return "\n".join([
        f'{pad}{_table_open(name)}',
        f'{pad}  <independentVar lookup="row">{row}</independentVar>',
        f"{pad}  <tableData>", *rows, f"{pad}  </tableData>",
        f"{pad}</table>",
    ])


def _term(name: str, desc: str, factors: list[str], coeff: str) -> str:
    """One aerodynamic term: product of properties and one coefficient (a table or a value)."""
    pad = "      "
    props = "\n".join(f"{pad}    <property>{p}</property>" for p in factors)
    return (f'{pad}<function name="{name}">\n{pad}  <description>{desc}</description>\n'
            f"{pad}  <product>\n{props}\n{coeff}\n{pad}  </product>\n{pad}</function>")


QS = ["aero/qbar-psf", "metrics/Sw-sqft"]
QSC = QS + ["metrics/cbarw-ft"]
#: The current span (ft); the lateral-directional moments' reference length (a switch: b0 or
#: b(xi)) and b / b0 (a switch: 1 or b(xi) / b0; times aero/bi2vel it is b(xi) / 2V).
SPAN_FT = "morph/wingspan-ft"
SPAN_REF = "aero/mfv/span-ref-ft"
SPAN_RATIO = "aero/mfv/span-ratio"
#: Properties the generated XML declares as inputs (the plant writes them).
ELEVATOR = "fcs/mfv/elevator-rad"
AILERON = "fcs/mfv/aileron-rad"
RUDDER = "fcs/mfv/rudder-rad"
THROTTLE = "fcs/mfv/throttle"
#: What the aerodynamics and the thrust read: the input itself when the actuator (engine)
#: switch is 0, JSBSim's <actuator> output when it is 1 (a <switch>, bitwise the input when off).
POSITION = {ELEVATOR: "fcs/mfv/elevator-pos-rad", AILERON: "fcs/mfv/aileron-pos-rad",
            RUDDER: "fcs/mfv/rudder-pos-rad", THROTTLE: "fcs/mfv/throttle-pos"}
#: Run-time realism switches (0 = ideal, 1 = on) and parameters, set by the JSBSim plant.
ACTUATORS_ON = "realism/actuators-on"
ENGINE_ON = "realism/engine-on"
MASS_ON = "realism/mass-on"
#: 1: the lateral-directional terms use the current span and the span rules; 0 (ideal): the
#: Navion constants on the fixed metrics/bw-ft. Gated because the span rules move the paper
#: numbers by up to 2.1e-6 relative (scenarios 1 and 2; via the 6-DOF plant's tiny lateral
#: motion), beyond the baseline's 1e-9.
SPAN_ON = "realism/span-on"
PANEL_WEIGHT = "realism/mass/panel-weight-lbs"
ENGINE_LAG = "realism/engine/lag-per-sec"


def servo_properties(surface: str) -> dict[str, str]:
    """The actuator parameters of ``surface`` (elevator, aileron, rudder): JSBSim lag coefficient
    1 / tau [1/s], rate limit [rad/s], position limits [rad]."""
    return {k: f"realism/{surface}/{k}" for k in ("lag-per-sec", "rate-limit-rad_sec", "min-rad", "max-rad")}


SURFACES = {"elevator": ELEVATOR, "aileron": AILERON, "rudder": RUDDER}
XI = "morph/xi"
#: Per-side deformations, read when ASYMMETRIC_ON = 1 (the plant then writes XI as their mean);
#: with it 0 (the default) both halves follow XI and every asymmetric term is exactly 0.
XI_LEFT = "morph/xi-left"
XI_RIGHT = "morph/xi-right"
ASYMMETRIC_ON = "morph/asymmetric-on"
SIDES = {"left": XI_LEFT, "right": XI_RIGHT}
D1 = "disturbance/d1-rad_sec2"
D2 = "disturbance/d2-mps2"
#: 1: the Navion's lateral-directional data in the frames Nelson publishes them in (stability-axis
#: C_l_*, C_n_* on stability-axis rates, rotated into body moments through alpha; a side force
#: whose body component is exactly Nelson's C_Y, drag and lift staying on the wind axes);
#: 0: the earlier application (the same numbers as body-axis derivatives on body rates, C_Y on the
#: wind-axis side force), bitwise. Every run flies 1 unless its scenario says ``lateral_frames: legacy``
#: (the JSBSim plant writes it on every FDM: :data:`mfv_jsb.plants.jsbsim.LATERAL_FRAMES`).
STABILITY_AXES_ON = "aero/mfv/stability-axes-on"
#: Its value in the XML (what a bare FDM of the aircraft flies).
STABILITY_AXES_DEFAULT = 1
#: The frames a run flies (scenario key ``lateral_frames``) -> :data:`STABILITY_AXES_ON`: ``nelson``
#: (the default) Nelson's stability-axis derivatives in stability axes, ``legacy`` the earlier
#: body-axis application (docs/modes.md).
LATERAL_FRAMES = {"nelson": 1.0, "legacy": 0.0}
#: The roll and yaw rates (rad/s) the Navion's C_l_p, C_l_r, C_n_p, C_n_r multiply: with
#: STABILITY_AXES_ON the stability-axis rates p_s = p cos(alpha) + r sin(alpha),
#: r_s = r cos(alpha) - p sin(alpha) of the body rates relative to the air, else those body rates.
LATERAL_RATES = {"p": "aero/mfv/p-rad_sec", "r": "aero/mfv/r-rad_sec"}
#: b0 / 2V (s) as an aerodynamics-level function. The lateral moment terms are such functions
#: (evaluated before the axes, so that both body axes can read all of them in the same step), and
#: JSBSim updates its own aero/bi2vel only after them: they use this, JSBSim's arithmetic
#: (metrics/bw-ft / (2 vt)) on this step's airspeed.
BI2VEL = "aero/mfv/bi2vel"
#: Multiplicative uncertainty factors (default 1.0, set per run by the JSBSim plant): name of
#: :data:`mfv_jsb.vehicle.model.SCALE_NAMES` -> property. Each multiplies the term the reduced model's
#: factor of the same name multiplies (``CL``: the basic lift table, ``CL_de``: lift due to the
#: elevator, ...), so both plants fly the same uncertain aircraft.
SCALE_PROPERTIES = {name: f"uncertainty/{name}-scale" for name in SCALE_NAMES}
_SCALED_TERMS = {"CL": "basic lift C_L(alpha, xi)", "CD": "basic drag C_D(alpha, xi)",
                 "Cm": "basic pitching moment C_m(alpha, xi)", "CL_de": "lift due to elevator",
                 "CD_de": "drag due to elevator", "Cm_de": "pitching moment due to elevator"}


def _plain(name: str, desc: str, body: str, pad: str = "      ") -> str:
    """A named function of one expression."""
    return (f'{pad}<function name="{name}">\n{pad}  <description>{desc}</description>\n'
            f"{pad}  {body}\n{pad}</function>")


def _frame_switch(on: str, off: str) -> str:
    """``on`` with STABILITY_AXES_ON = 1, else ``off`` (an ``<ifthen>``: only the taken branch runs)."""
    return f"<ifthen> {_prop(STABILITY_AXES_ON)} {on} {off} </ifthen>"


_COS = "<cos> <property>aero/alpha-rad</property> </cos>"
_SIN = "<sin> <property>aero/alpha-rad</property> </sin>"


def _lateral_inputs() -> str:
    """The aerodynamics-level functions of :data:`LATERAL_RATES` and :data:`BI2VEL`."""
    p, r = _prop("velocities/p-aero-rad_sec"), _prop("velocities/r-aero-rad_sec")
    two_v = _prod("<value>2.0</value>", _prop("velocities/vt-fps"))
    return "\n".join([
        _plain(BI2VEL, "b0 / 2V (s), JSBSim's aero/bi2vel of this step",
               f"<quotient> {_prop('metrics/bw-ft')} {two_v} </quotient>"),
        _plain(LATERAL_RATES["p"], "Roll rate of the derivatives: p cos(alpha) + r sin(alpha) (stability axes), or p",
               _frame_switch(f"<sum> {_prod(p, _COS)} {_prod(r, _SIN)} </sum>", p)),
        _plain(LATERAL_RATES["r"], "Yaw rate of the derivatives: r cos(alpha) - p sin(alpha) (stability axes), or r",
               _frame_switch(f"<difference> {_prod(r, _COS)} {_prod(p, _SIN)} </difference>", r))])


def _lateral_moment(axis: str, roll: tuple[str, ...], yaw: tuple[str, ...]) -> str:
    """The body roll (``axis`` "l") or yaw ("n") moment of the Navion terms.

    With STABILITY_AXES_ON the terms are stability-axis moments L_s, N_s, turned into body axes
    through alpha as JSBSim's own stability frame does (FGAerodynamics' Ts2b):
    l = L_s cos(alpha) - N_s sin(alpha), n = L_s sin(alpha) + N_s cos(alpha). Else their plain
    sum, in the axis' order (bitwise the earlier axis sum).
    """
    Ls = "<sum> " + " ".join(_prop(n) for n in roll) + " </sum>"
    Ns = "<sum> " + " ".join(_prop(n) for n in yaw) + " </sum>"
    if axis == "l":
        return _plain("aero/moment/l_navion", "Body roll of the Navion terms: L_s cos(alpha) - N_s sin(alpha), or their sum",
                      _frame_switch(f"<difference> {_prod(Ls, _COS)} {_prod(Ns, _SIN)} </difference>", Ls))
    return _plain("aero/moment/n_navion", "Body yaw of the Navion terms: L_s sin(alpha) + N_s cos(alpha), or their sum",
                  _frame_switch(f"<sum> {_prod(Ls, _SIN)} {_prod(Ns, _COS)} </sum>", Ns))


def _side_compensation(side: tuple[str, ...], drag: tuple[str, ...]) -> str:
    """The wind-axis side-force term that makes the body side force exactly Nelson's.

    [choice] Lift and drag stay on JSBSim's wind axes, so the paper's C_L and C_D keep their
    meaning (force normal to and along the relative wind) at any sideslip; the side force is on
    the wind axis too. There the drag vector, turned by beta, adds -D sin(beta) to the body y
    force, which Nelson's C_Y_beta already holds. A wind-axis side force
    C = (Y + D sin beta) / cos beta gives the body y force C cos beta - D sin beta = Y, Nelson's
    Y = qbar S (C_Y_beta beta + C_Y_dr dr): with STABILITY_AXES_ON this term is
    C - Y = Y (1 / cos beta - 1) + D tan beta (D: the drag axis' terms, evaluated before the side
    axis), else exactly 0.
    """
    beta = _prop("aero/beta-rad")
    y = "<sum> " + " ".join(_prop(n) for n in side) + " </sum>"
    d = "<sum> " + " ".join(_prop(n) for n in drag) + " </sum>"
    sec_minus_1 = f"<difference> <quotient> <value>1.0</value> <cos> {beta} </cos> </quotient> <value>1.0</value> </difference>"
    return _plain("aero/force/Y_wind_axis", "Makes the body side force Nelson's: Y (1 / cos beta - 1) + D tan beta, or 0",
                  _frame_switch(f"<sum> {_prod(y, sec_minus_1)} {_prod(d, f'<tan> {beta} </tan>')} </sum>",
                                "<value>0.0</value>"))


def _actuator(name: str, surface: str, cmd: str) -> str:
    """JSBSim <actuator> (lag, rate limit, clip) on ``cmd``; a <switch> selects it (a copy of
    the command when off: bitwise identical)."""
    pr = servo_properties(surface)
    return f"""      <actuator name="{name}">
        <input>{cmd}</input>
        <lag>{pr["lag-per-sec"]}</lag>
        <rate_limit>{pr["rate-limit-rad_sec"]}</rate_limit>
        <clipto> <min>{pr["min-rad"]}</min> <max>{pr["max-rad"]}</max> </clipto>
      </actuator>"""


def lateral_coefficient(name: str) -> str:
    """The property the aerodynamics read for a lateral derivative (a switch, see below)."""
    return f"aero/mfv/{name}"


def _switch(name: str, default: str, on_value: str, on: str) -> str:
    return (f'      <switch name="{name}">\n        <default value="{default}"/>\n'
            f'        <test value="{on_value}">{on} == 1</test>\n      </switch>')


def _span_channels(t: TableSet, inp: AeroInputs) -> tuple[str, str]:
    """The span rules (evaluated only when realism/span-on = 1) and the switches selecting them.

    Off, every switch copies the Navion value (the same decimal text as a <value>) or metrics/bw-ft
    and the ratio 1.0, so the lateral terms multiply exactly the numbers of the fixed-span terms.
    """
    pad = "        "
    rules = [f"""      <fcs_function name="{lateral_coefficient(c)}-span">
        <function>
{_table_1d(f"aero/coefficient/{c}", t.per_xi[c], t.xi, pad)}
        </function>
      </fcs_function>""" for c in LATERAL_TERMS]
    rules.append(f"""      <fcs_function name="{SPAN_RATIO}-span">
        <function> <quotient> <property>morph/wingspan-m</property> <value>{inp.b0.value}</value> </quotient> </function>
      </fcs_function>""")
    select = [_switch(lateral_coefficient(c), _fmt(getattr(inp, c).value), f"{lateral_coefficient(c)}-span", SPAN_ON)
              for c in LATERAL_TERMS]
    select += [_switch(SPAN_REF, "metrics/bw-ft", SPAN_FT, SPAN_ON),
               _switch(SPAN_RATIO, "1.0", f"{SPAN_RATIO}-span", SPAN_ON)]
    return "\n".join(rules), "\n".join(select)


def _realism_system(inp: AeroInputs, t: TableSet) -> str:
    """The realism switches and parameters (defaults: the ``realistic`` profile, switched off),
    the actuators, the engine lag and the moving panel masses."""
    real = PROFILES["realistic"]
    props = [f'    <property value="0">{p}</property>' for p in (ACTUATORS_ON, ENGINE_ON, MASS_ON, SPAN_ON)]
    for surface in SURFACES:
        servo = getattr(real.actuators, surface)
        values = (1.0 / servo.time_constant_s, servo.rate_limit_rad_s, servo.min_rad, servo.max_rad)
        props += [f'    <property value="{v:.9f}">{p}</property>'
                  for p, v in zip(servo_properties(surface).values(), values)]
    props.append(f'    <property value="{1.0 / real.engine.time_constant_s:.9f}">{ENGINE_LAG}</property>')
    w_lbs = real.mass.panel_mass_kg * units.KG_TO_SLUG * units.SLUG_TO_LB
    props.append(f'    <property value="{w_lbs:.9f}">{PANEL_WEIGHT}</property>')
    servos = [_actuator(f"fcs/mfv/{surface}-actuator-rad", surface, cmd) for surface, cmd in SURFACES.items()]
    select = [_switch(POSITION[cmd], cmd, f"fcs/mfv/{surface}-actuator-rad", ACTUATORS_ON)
              for surface, cmd in SURFACES.items()]
    select.append(_switch(POSITION[THROTTLE], THROTTLE, "fcs/mfv/throttle-lag", ENGINE_ON))
    span_rules, span_select = _span_channels(t, inp)
    y0_in = panel_centroid(0.0, inp) / units.FT_TO_M * 12.0
    travel_in = (panel_centroid(1.0, inp) - panel_centroid(0.0, inp)) / units.FT_TO_M * 12.0
    nl = "\n"
    panel_sides = nl.join(_panel_side(side, y0_in, travel_in) for side in SIDES)
    return f"""  <system name="mfv-realism">
    <!-- Realism effects (docs/realism.md), each switched on per run by the JSBSim plant.
         Off (0, the default) every output below equals its input exactly. -->
{nl.join(props)}
    <!-- Effect channels run only when their switch is on (set before run_ic, not toggled in a run);
         the "select" channel always runs and picks each effect's output or the ideal input. -->
    <channel name="actuators" execute="{ACTUATORS_ON}">
{nl.join(servos)}
    </channel>
    <channel name="engine" execute="{ENGINE_ON}">
      <actuator name="fcs/mfv/throttle-lag">
        <description>Engine: first-order thrust response, lag coefficient 1 / tau</description>
        <input>{THROTTLE}</input>
        <lag>{ENGINE_LAG}</lag>
      </actuator>
    </channel>
    <channel name="span-rules" execute="{SPAN_ON}">
{span_rules}
    </channel>
    <channel name="select">
{nl.join(select)}
{span_select}
    </channel>
    <channel name="panel-mass" execute="{MASS_ON}">
      <!-- Point masses 0, 1: the panels at their current centroid y(xi); 2, 3: the same mass
           removed at the stowed centroid y(0) (already in the base inertia). Net mass and CG
           unchanged; Ixx and Izz grow by 2 m (y(xi)^2 - y(0)^2). Weight 0 when off. -->
      <fcs_function name="fcs/mfv/panel-weight-lbs">
        <function> <product> <property>{MASS_ON}</property> <property>{PANEL_WEIGHT}</property> </product> </function>
        <output>inertia/pointmass-weight-lbs[0]</output>
        <output>inertia/pointmass-weight-lbs[1]</output>
      </fcs_function>
      <fcs_function name="fcs/mfv/panel-weight-removed-lbs">
        <function> <product> <value>-1.0</value> <property>fcs/mfv/panel-weight-lbs</property> </product> </function>
        <output>inertia/pointmass-weight-lbs[2]</output>
        <output>inertia/pointmass-weight-lbs[3]</output>
      </fcs_function>
{panel_sides}
    </channel>
  </system>"""


def _panel_side(side: str, y0_in: float, travel_in: float) -> str:
    """One half's panel point mass at y = +-(y(0) + travel xi_side) (inches): xi_side is the
    half's own deformation when morph/asymmetric-on = 1, else morph/xi (a <switch>: bitwise)."""
    sign, index = ("", 0) if side == "right" else ("-", 1)
    xi_side = f"fcs/mfv/panel-xi-{side}"
    y = (f"<sum> <value>{y0_in:.9f}</value> <product> <value>{travel_in:.9f}</value> "
         f"<property>{xi_side}</property> </product> </sum>")
    if sign:
        y = f"<product> <value>-1.0</value> {y} </product>"
    return f"""{_switch(xi_side, XI, SIDES[side], ASYMMETRIC_ON)}
      <fcs_function name="fcs/mfv/panel-y-{side}-in">
        <description>{side.capitalize()} panel centroid {sign}(y(0) + travel xi-{side}) (inches)</description>
        <function>
          {y}
        </function>
        <output>inertia/pointmass-location-Y-inches[{index}]</output>
      </fcs_function>"""


def _pointmasses(inp: AeroInputs) -> str:
    # [choice] In inches, the unit of the run-time location properties: JSBSim's M->IN constant
    # (39.3701) is rounded, so a location in M would not cancel the moving masses at xi = 0.
    y0 = panel_centroid(0.0, inp) / units.FT_TO_M * 12.0
    rows = []
    for i, (name, y) in enumerate((("panel-right", y0), ("panel-left", -y0),
                                   ("panel-right-stowed", y0), ("panel-left-stowed", -y0))):
        rows.append(f"""    <pointmass name="{name}">
      <weight unit="LBS"> 0.0 </weight>
      <location unit="IN"> <x>0.0</x> <y>{y:.9f}</y> <z>0.0</z> </location>
    </pointmass>""")
    return "\n".join(rows)


def _gated(name: str, desc: str, body: str) -> str:
    """A function that is ``body`` when ASYMMETRIC_ON = 1 and exactly 0 otherwise (JSBSim's
    ``<ifthen>`` evaluates only the branch it takes: a symmetric run does not compute ``body``)."""
    pad = "      "
    return (f'{pad}<function name="{name}">\n{pad}  <description>{desc}</description>\n'
            f"{pad}  <ifthen>\n{pad}    <property>{ASYMMETRIC_ON}</property>\n{body}\n"
            f"{pad}    <value>0.0</value>\n{pad}  </ifthen>\n{pad}</function>")


def _prod(*parts: str) -> str:
    return "<product> " + " ".join(parts) + " </product>"


def _prop(name: str) -> str:
    return f"<property>{name}</property>"


def asymmetric_property(coef: str, side: str) -> str:
    """Property of the basic coefficient ``coef`` (CL, CD, Cm; or ``arm-ft``) of one wing half."""
    return f"aero/mfv/asym/{coef}-{side}"


def _asymmetry(t: TableSet, inp: AeroInputs) -> tuple[str, dict[str, str]]:
    """The per-side terms (docs/aero-data.md, asymmetric morphing): the halves' basic
    coefficients and arms (aerodynamics-level functions, evaluated before the axes), and per
    axis the increment over the symmetric aircraft at the mean xi.

    Lift, drag, pitch: ``C(xi_l) / 2 + C(xi_r) / 2 - C(xi)``, so the total is the sum of the
    halves; roll and yaw: :func:`asymmetric_moments`. Every term is gated by ASYMMETRIC_ON
    (:func:`_gated`): 0.0 exactly when it is off, and 0.0 exactly when the sides are equal.
    """
    pad = "          "
    arms = np.array([half_centroid(float(x), inp) / units.FT_TO_M for x in t.xi])
    pre = []
    for side, xi_prop in SIDES.items():
        for coef, data in (("CL", t.CL), ("CD", t.CD), ("Cm", t.Cm)):
            pre.append(_gated(asymmetric_property(coef, side), f"Basic {coef}(alpha, xi-{side}) of the {side} half",
                              _table_2d(None, data, t.alpha_rad, t.xi, pad, column=xi_prop)))
        pre.append(_gated(asymmetric_property("arm-ft", side),
                          f"Centre of pressure of the {side} half (ft): J1 / J0 at xi-{side}",
                          _table_1d(None, arms, t.xi, pad, row=xi_prop)))
    L, R = "left", "right"

    def mean_minus(coef: str) -> str:     # C(xi_l) / 2 + C(xi_r) / 2 - C(xi)
        both = f"<sum> {_prop(asymmetric_property(coef, L))} {_prop(asymmetric_property(coef, R))} </sum>"
        return (f"<difference> {_prod('<value>0.5</value>', both)} "
                f"{_prop(f'aero/coefficient/{coef}_basic')} </difference>")

    def arm(coef: str) -> str:             # C_l y_l - C_r y_r (ft)
        return (f"<difference> {_prod(_prop(asymmetric_property(coef, L)), _prop(asymmetric_property('arm-ft', L)))} "
                f"{_prod(_prop(asymmetric_property(coef, R)), _prop(asymmetric_property('arm-ft', R)))} </difference>")

    qs = [_prop(q) for q in QS]
    cos, sin = "<cos> <property>aero/alpha-rad</property> </cos>", "<sin> <property>aero/alpha-rad</property> </sin>"
    lift, drag = arm("CL"), arm("CD")
    body = f"{pad}{{}}"
    terms = {
        "LIFT": _gated("aero/force/L_asym", "Lift of the halves at their own span minus the lift at the mean xi",
                       body.format(_prod(*qs, _prop(SCALE_PROPERTIES["CL"]), mean_minus("CL")))),
        "DRAG": _gated("aero/force/D_asym", "Drag of the halves at their own span minus the drag at the mean xi",
                       body.format(_prod(*qs, _prop(SCALE_PROPERTIES["CD"]), mean_minus("CD")))),
        "PITCH": _gated("aero/moment/m_asym", "Pitch of the halves at their own span minus the pitch at the mean xi",
                        body.format(_prod(*qs, _prop("metrics/cbarw-ft"), _prop(SCALE_PROPERTIES["Cm"]),
                                          mean_minus("Cm")))),
        # [choice] the uncertainty factors of the basic lift and drag scale their asymmetry too
        "ROLL": _gated("aero/moment/l_asym", "Roll from the halves' lift and drag asymmetry (strip theory)",
                       body.format(_prod(*qs, "<value>0.5</value>", "<sum> " + _prod(_prop(SCALE_PROPERTIES["CL"]), lift, cos)
                                         + " " + _prod(_prop(SCALE_PROPERTIES["CD"]), drag, sin) + " </sum>"))),
        "YAW": _gated("aero/moment/n_asym", "Yaw from the halves' drag and lift asymmetry (strip theory)",
                      body.format(_prod(*qs, "<value>0.5</value>", "<difference> " + _prod(_prop(SCALE_PROPERTIES["CL"]), lift, sin)
                                        + " " + _prod(_prop(SCALE_PROPERTIES["CD"]), drag, cos) + " </difference>"))),
    }
    return "\n".join(pre), terms


def render_xml(t: TableSet, inp: AeroInputs = INPUTS, inputs: tuple[float, float] = (0.0, 0.0)) -> str:
    """The complete aircraft file ``aircraft/mfv/mfv.xml``.

    ``inputs`` are the default (elevator [rad], throttle) of the declared input properties: the
    cruise trim, so that the stock ``jsbsim`` command flies level from ``cruise3000.xml``.
    """
    p6 = "          "
    pd = t.per_xi

    def xi_tab(name: str) -> str:
        return _table_1d(f"aero/coefficient/{name}", pd[name], t.xi, p6)

    def grid(name: str, data: np.ndarray) -> str:
        return _table_2d(f"aero/coefficient/{name}", data, t.alpha_rad, t.xi, p6)

    lbf_per_N = units.LBF_PER_N
    rate_q, rate_ad = ["aero/ci2vel", "velocities/q-aero-rad_sec"], ["aero/ci2vel", "aero/alphadot-rad_sec"]
    rates = LATERAL_RATES

    def longitudinal(kind: str, sym: str, coef: str, ref: list[str], what: str, data: np.ndarray,
                     terms: tuple[str, ...]) -> list[str]:
        """Basic table over (alpha, xi) plus the xi-scheduled linear terms named in ``terms``."""
        extra = {"de": ([POSITION[ELEVATOR]], "elevator"), "q": (rate_q, "pitch rate"),
                 "alphadot": (rate_ad, "alpha rate")}
        scaled = {"basic": coef, "de": f"{coef}_de"}   # the terms with an uncertainty factor

        def factors_of(term: str) -> list[str]:
            own = [SCALE_PROPERTIES[scaled[term]]] if term in scaled else []
            return ref + (extra[term][0] if term in extra else []) + own

        out = [_term(f"aero/{kind}/{sym}_basic", f"{what}, {coef}(alpha, xi)", factors_of("basic"),
                     grid(f"{coef}_basic", data))]
        for term in terms:
            out.append(_term(f"aero/{kind}/{sym}_{term}",
                             f"{what} due to {extra[term][1]}, {coef}_{term}(xi)",
                             factors_of(term), xi_tab(f"{coef}_{term}")))
        return out

    def lateral(kind: str, rows: tuple[tuple[str, str, str, str], ...]) -> list[str]:
        """Lateral-directional terms on switched reference length and coefficient
        (:func:`_span_channels`): with realism/span-on = 0 they multiply the same numbers in the
        same order as the Navion terms on b0 (the rate terms by an extra exact 1.0). The moment
        terms are stability-axis moments with STABILITY_AXES_ON (:data:`LATERAL_RATES`)."""
        ref = [*QS, SPAN_REF] if kind == "moment" else QS
        return [_term(f"aero/{kind}/{name}", f"{desc}, {coef}", ref + (
                    [BI2VEL, SPAN_RATIO, rates[var]] if var in rates else [var]),
                      f"          <property>{lateral_coefficient(coef)}</property>")
                for name, desc, var, coef in rows]

    lift = longitudinal("force", "L", "CL", QS, "Lift", t.CL, ("de", "q", "alphadot"))
    drag = longitudinal("force", "D", "CD", QS, "Drag", t.CD, ("de",))
    pitch = longitudinal("moment", "m", "Cm", QSC, "Pitch", t.Cm, ("de", "q", "alphadot"))
    dr, da = POSITION[RUDDER], POSITION[AILERON]
    side_rows = (("Y_beta", "Side force due to sideslip", "aero/beta-rad", "CY_beta"),
                 ("Y_dr", "Side force due to rudder", dr, "CY_dr"))
    roll_rows = (("l_beta", "Roll due to sideslip", "aero/beta-rad", "Cl_beta"),
                 ("l_p", "Roll damping", "p", "Cl_p"),
                 ("l_r", "Roll due to yaw rate", "r", "Cl_r"),
                 ("l_da", "Roll due to aileron", da, "Cl_da"),
                 ("l_dr", "Roll due to rudder", dr, "Cl_dr"))
    yaw_rows = (("n_beta", "Yaw due to sideslip", "aero/beta-rad", "Cn_beta"),
                ("n_p", "Yaw due to roll rate", "p", "Cn_p"),
                ("n_r", "Yaw damping", "r", "Cn_r"),
                ("n_da", "Yaw due to aileron", da, "Cn_da"),
                ("n_dr", "Yaw due to rudder", dr, "Cn_dr"))
    side, roll, yaw = (lateral(k, rows) for k, rows in (("force", side_rows), ("moment", roll_rows),
                                                         ("moment", yaw_rows)))
    names = {k: tuple(f"aero/{kind}/{row[0]}" for row in rows)
             for k, kind, rows in (("Y", "force", side_rows), ("l", "moment", roll_rows), ("n", "moment", yaw_rows))}
    names["D"] = ("aero/force/D_basic", "aero/force/D_de", "aero/force/D_asym")

    asym_pre, asym = _asymmetry(t, inp)

    def axis(name: str, terms: list[str]) -> str:
        return f'    <axis name="{name}">\n' + "\n".join(terms) + "\n    </axis>"

    nl = "\n"

    # Mass properties in JSBSim's own units, converted with JSBSim's constants, so that the
    # reduced model (which converts back the same way) and JSBSim hold identical numbers.
    w_lbs = inp.mass.value * units.KG_TO_SLUG * units.SLUG_TO_LB
    inertia = {k: getattr(inp, k).value * units.KGM2_TO_SLUGFT2 for k in ("Ixx", "Iyy", "Izz")}
    thrust_lbf = inp.thrust_max.value * lbf_per_N
    knee = _table_1d("aero/alpha-knee-rad", pd["alpha_knee"], t.xi, "        ")
    scale_props = "\n".join(f'    <property value="1.0">{p}</property>' for p in SCALE_PROPERTIES.values())
    return f"""<?xml version="1.0"?>
<!-- Generated by mfv_jsb.vehicle.aerogen from the data sheet docs/aero-data.md. Do not edit by hand:
     change mfv_jsb/vehicle/aerogen.py and run `python -m mfv_jsb.vehicle.aerogen`. -->
<fdm_config name="mfv" version="2.0" release="BETA">
  <fileheader>
    <author>mfv-jsb</author>
    <description>Span-morphing UAV of Ye et al., Drones 2025, 9(4), 292 (Navion mass and geometry);
      C_L, C_D, C_m tabulated over alpha and the span deformation xi (property morph/xi).</description>
    <reference refID="Nelson" author="R. C. Nelson" title="Flight Stability and Automatic Control" date="1998"/>
    <reference refID="Ye2025" author="Ye, Cai, Xu, Shang, Hu" title="Prescribed Performance Sliding Mode Fault-Tolerant Tracking Control for Unmanned Morphing Flight Vehicles with Actuator Faults" date="2025"/>
  </fileheader>

  <metrics>
    <wingarea unit="FT2"> {inp.S_w.value * units.M2_TO_FT2:.9f} </wingarea>
    <wingspan unit="FT"> {inp.b0.value / units.FT_TO_M:.9f} </wingspan>
    <chord unit="FT"> {inp.c_A.value / units.FT_TO_M:.9f} </chord>
    <htailarea unit="FT2"> {inp.S_t.value * units.M2_TO_FT2:.9f} </htailarea>
    <location name="AERORP" unit="M"> <x>0.0</x> <y>0.0</y> <z>0.0</z> </location>
    <location name="EYEPOINT" unit="M"> <x>0.0</x> <y>0.0</y> <z>0.0</z> </location>
    <location name="VRP" unit="M"> <x>0.0</x> <y>0.0</y> <z>0.0</z> </location>
  </metrics>

  <mass_balance>
    <ixx unit="SLUG*FT2"> {inertia["Ixx"]:.9f} </ixx>
    <iyy unit="SLUG*FT2"> {inertia["Iyy"]:.9f} </iyy>
    <izz unit="SLUG*FT2"> {inertia["Izz"]:.9f} </izz>
    <ixz unit="SLUG*FT2"> 0.0 </ixz>
    <emptywt unit="LBS"> {w_lbs:.9f} </emptywt>
    <location name="CG" unit="M"> <x>0.0</x> <y>0.0</y> <z>0.0</z> </location>
{_pointmasses(inp)}
  </mass_balance>

  <!-- No ground reactions: the simulation watches position/h-agl-ft itself. -->
  <ground_reactions/>

  <system name="mfv-inputs">
    <!-- Inputs written by the co-simulation each step; the defaults are the cruise trim
         (xi = 0, 50 m/s, 3000 m) for the stock jsbsim command. -->
    <property value="0.0">{XI}</property>
    <!-- Per-side deformations, read only when morph/asymmetric-on = 1 (then morph/xi is their mean). -->
    <property value="0">{ASYMMETRIC_ON}</property>
    <property value="0.0">{XI_LEFT}</property>
    <property value="0.0">{XI_RIGHT}</property>
    <property value="{inputs[0]:.9f}">{ELEVATOR}</property>
    <property value="0.0">{AILERON}</property>
    <property value="0.0">{RUDDER}</property>
    <property value="{inputs[1]:.9f}">{THROTTLE}</property>
    <property value="0.0">{D1}</property>
    <property value="0.0">{D2}</property>
    <!-- 1: the lateral-directional data in Nelson's frames (stability axes), what every run flies by
         default; 0: the earlier body-axis application, lateral_frames: legacy (aerogen.STABILITY_AXES_ON). -->
    <property value="{STABILITY_AXES_DEFAULT}">{STABILITY_AXES_ON}</property>
    <!-- Uncertainty factors on the aerodynamic terms (1 = nominal), set by a Monte Carlo run. -->
{scale_props}
    <channel name="morphing">
      <fcs_function name="morph/wingspan-m">
        <description>b(xi) = b0 (1 + {inp.span_gain.value} xi) (assumed telescoping panels)</description>
        <function>
          <product>
            <value>{inp.b0.value}</value>
            <sum>
              <value>1.0</value>
              <product><value>{inp.span_gain.value}</value><property>{XI}</property></product>
            </sum>
          </product>
        </function>
      </fcs_function>
      <fcs_function name="{SPAN_FT}">
        <description>Current span in ft: the lateral-directional moments' reference length</description>
        <function>
          <product><value>{1.0 / units.FT_TO_M:.9f}</value><property>morph/wingspan-m</property></product>
        </function>
      </fcs_function>
      <fcs_function name="aero/alpha-linear-max-rad">
        <description>End of the linear lift range at the current xi</description>
        <function>
{knee}
        </function>
      </fcs_function>
    </channel>
  </system>

{_realism_system(inp, t)}

  <external_reactions>
    <!-- Thrust T = T_dt throttle along the body x axis through the CG ({inp.thrust_max.value} N). -->
    <force name="thrust" frame="BODY">
      <function>
        <product><value>{thrust_lbf:.9f}</value><property>{POSITION[THROTTLE]}</property></product>
      </function>
      <location unit="M"> <x>0.0</x> <y>0.0</y> <z>0.0</z> </location>
      <direction> <x>1.0</x> <y>0.0</y> <z>0.0</z> </direction>
    </force>
    <!-- Disturbance d2 [m/s^2 on V'] as a body-x force m d2 (lbf). -->
    <force name="disturbance-d2" frame="BODY">
      <function>
        <product>
          <property>inertia/mass-slugs</property>
          <value>{1.0 / units.FT_TO_M:.9f}</value>
          <property>{D2}</property>
        </product>
      </function>
      <location unit="M"> <x>0.0</x> <y>0.0</y> <z>0.0</z> </location>
      <direction> <x>1.0</x> <y>0.0</y> <z>0.0</z> </direction>
    </force>
    <!-- Disturbance d1 [rad/s^2 on theta''] as a pitching moment I_y d1 (lbf ft). -->
    <moment name="disturbance-d1" frame="BODY">
      <function>
        <product>
          <property>inertia/iyy-slugs_ft2</property>
          <property>{D1}</property>
        </product>
      </function>
      <direction> <x>0.0</x> <y>1.0</y> <z>0.0</z> </direction>
    </moment>
  </external_reactions>

  <aerodynamics>
    <!-- Asymmetric morphing (morph/asymmetric-on = 1): each half's basic coefficients at its own
         span and its centre of pressure; the *_asym terms of the axes are exactly 0 when it is 0. -->
{asym_pre}
    <!-- The Navion's lateral moment terms (stability-axis moments with {STABILITY_AXES_ON} = 1;
         evaluated before the axes, which add them up in body axes). -->
{_lateral_inputs()}
{nl.join(roll + yaw)}
{axis("DRAG", drag + [asym["DRAG"]])}
{axis("SIDE", side + [_side_compensation(names["Y"], names["D"])])}
{axis("LIFT", lift + [asym["LIFT"]])}
{axis("ROLL", [_lateral_moment("l", names["l"], names["n"]), asym["ROLL"]])}
{axis("PITCH", pitch + [asym["PITCH"]])}
{axis("YAW", [_lateral_moment("n", names["l"], names["n"]), asym["YAW"]])}
  </aerodynamics>
</fdm_config>
"""


def cruise_trim(xml_text: str, V: float = 50.0, h: float = 3000.0):
    """Level trim of the reduced model (paper g) at xi = 0 for the aircraft in ``xml_text``."""
    from mfv_jsb.vehicle import aero
    from mfv_jsb.vehicle.model import ReducedModel

    return ReducedModel(aero.parse_aircraft(xml_text)).trim(V=V, h=h, xi=0.0)


def render_initfile(tr) -> str:
    """Initial-conditions file for the stock ``jsbsim`` command at the trim ``tr`` (wings level)."""
    return f"""<?xml version="1.0"?>
<!-- Generated by mfv_jsb.vehicle.aerogen: level trim of the reduced model at xi = 0 (elevator
     {math.degrees(tr.delta_e):.4f} deg, throttle {tr.throttle:.4f}: the aircraft's default inputs). -->
<initialize name="cruise3000">
  <ubody unit="M/SEC"> {tr.V * math.cos(tr.alpha):.6f} </ubody>
  <wbody unit="M/SEC"> {tr.V * math.sin(tr.alpha):.6f} </wbody>
  <altitudeMSL unit="M"> {tr.h} </altitudeMSL>
  <latitude unit="DEG"> 0.0 </latitude>
  <longitude unit="DEG"> 0.0 </longitude>
  <psi unit="DEG"> 0.0 </psi>
  <theta unit="DEG"> {math.degrees(tr.theta):.6f} </theta>
</initialize>
"""


# ----------------------------------------------------------------------------- data sheet

def render_datasheet(t: TableSet, inp: AeroInputs = INPUTS) -> str:
    """The human-readable data sheet ``docs/aero-data.md``."""
    lines = [
        "# Aerodynamic data sheet (generated)",
        "",
        "Generated by `python -m mfv_jsb.vehicle.aerogen`; do not edit by hand. The same numbers are in",
        "`aircraft/mfv/mfv.xml`, which both plants read.",
        "",
        "## Inputs",
        "",
        "| input | value | unit | source | note |",
        "|---|---|---|---|---|",
    ]
    for f in fields(inp):
        s: Sourced = getattr(inp, f.name)
        lines.append(f"| {f.name} | {s.value:.6g} | {s.unit} | {s.source} | {s.note} |")
    lines += [
        "",
        "## Rules for xi in (0, 1]",
        "",
        "- Span b = b0 (1 + span_gain xi); area S = S_w + c_tip (b - b0); AR = b^2 / S (assumption).",
        "- Wing lift slope per own area: a_w = 2 pi AR / (2 + sqrt(4 + (AR / kappa)^2)),",
        "  kappa = a0 / (2 pi) (Helmbold / DATCOM straight wing). Tail a_t from the same formula at AR_t.",
        "- Downwash gradient d eps / d alpha = 2 a_w / (pi AR) (lifting line).",
        "- C_L_alpha = wing-body part scaled by a_w S / (a_w0 S0), plus the tail part",
        "  a_t (S_t / S_w)(1 - d eps / d alpha) with the new downwash.",
        "- C_L0 scales like the wing-body lift; C_m0 = C_m0(0) + (C_L0 - C_L0(0)) (h_cg - h_ac).",
        "- C_m_alpha = C_m_alpha(0) + (change of wing-body lift slope) (h_cg - h_ac)",
        "  - a_t V_H (change of 1 - d eps / d alpha).",
        "- C_m_alphadot scales with d eps / d alpha; C_m_q, C_L_q, C_L_de, C_m_de (tail terms) stay constant.",
        "- Drag: C_D = C_Dp + K C_L^2 (+ separation drag past the knee). Oswald e follows Raymer's",
        "  straight-wing trend e = 1.78 (1 - 0.045 AR^0.68) - 0.64 rescaled to e0 at xi = 0.",
        "  Choice: K is referenced to the fixed S_w, K = S_w / (pi e b^2) (= 1 / (pi e AR) at xi = 0).",
        "  C_Dp(0) makes C_D = C_D_ref at C_L_ref; C_Dp grows by cf_skin x 2 (S - S0) / S_w.",
        "- Beyond the knee (C_L = CL_knee) lift follows a quadratic cap reaching CL_max with zero slope,",
        "  then falls to the plateau CL_floor; C_m stays linear in alpha (assumption).",
        "- Lateral-directional derivatives, two paths chosen at run time by `realism/span-on`:",
        "  0 (ideal, the paper studies): the Navion values at every xi on the fixed b0 (`metrics/bw-ft`,",
        "  `aero/bi2vel`); 1: normalised by the current span (`morph/wingspan-ft`; rates by",
        "  `aero/bi2vel` x b(xi) / b0 = b(xi) / 2V) with the span rules below. Switches select each",
        "  coefficient (`aero/mfv/<name>`), the reference length and the span ratio. Gated because the 6-DOF plant's tiny lateral motion",
        "  (Earth rate, ~1e-6 rad) makes the rules move the paper numbers by up to 2.1e-6 relative.",
        "",
        "## Frames of the lateral-directional data (`aero/mfv/stability-axes-on`)",
        "",
        "Nelson's C_l_*, C_n_* are stability-axis derivatives (x_s along the relative wind's projection on the plane",
        "of symmetry: body axes turned by alpha) and his C_Y_beta, C_Y_dr the whole side force along y. Two",
        "applications, chosen at run time (set before `run_ic`):",
        "",
        "- 1 (Nelson's frames): the moment terms (`aero/moment/l_*`, `n_*`) are stability-axis moments L_s, N_s on the",
        "  stability-axis rates p_s = p cos alpha + r sin alpha, r_s = r cos alpha - p sin alpha (`aero/mfv/p-rad_sec`,",
        "  `r-rad_sec`); the roll and yaw axes add l = L_s cos alpha - N_s sin alpha, n = L_s sin alpha + N_s cos alpha",
        "  (`aero/moment/l_navion`, `n_navion`: JSBSim's own stability-to-body rotation, which its",
        "  `moments/roll-stab-aero-lbsft` confirms). Lift and drag stay on the wind axes (C_L, C_D keep their meaning",
        "  at any sideslip), so the drag vector turned by beta would add -D sin beta to the body side force; the side",
        "  axis adds `aero/force/Y_wind_axis` = Y (1 / cos beta - 1) + D tan beta, which makes the body side force",
        "  exactly Nelson's Y = qbar S (C_Y_beta beta + C_Y_dr dr).",
        "- 0: the earlier application, bit for bit: the same numbers as body-axis derivatives on the",
        "  body rates, C_Y on the wind-axis side force (an effective body-axis C_Y_beta - C_D); a scenario selects",
        "  it with `lateral_frames: legacy`. Its spiral is slightly divergent at the Navion condition (docs/modes.md).",
        "",
        f"The XML's default is {STABILITY_AXES_DEFAULT}, and every run flies 1 unless its scenario says otherwise. Symmetric flight (beta = p = r = 0, no aileron or rudder) is the",
        "same in both, bitwise; the asymmetric-morphing moments (below) are body moments in both. Pitch is not touched.",
        "",
        "## Lateral-directional span rules (`realism/span-on` = 1)",
        "",
        "Strip theory over the chord c(y): the tapered inner wing (root chord from S_w = b0 (c_r + c_tip) / 2)",
        "plus the telescoping panel of chord c_tip out to b(xi) / 2; J_n = integral of c y^n dy over the half span,",
        "a_w the Helmbold lift slope above. Coefficients stay referenced to S_w and now to b(xi):",
        "",
        "| rule | derivatives | C(xi) / C(0) | reason |",
        "|---|---|---|---|",
        "| roll_damping | C_l_p | (a_w / a_w0) (J2 / J2_0) (b0 / b)^2 | strip theory: L_p ~ a c y^2 summed over the span |",
        "| dihedral | C_l_beta | (a_w / a_w0) (J1 / J1_0) (b0 / b) | dihedral lift ~ a Gamma c y (assumption: the wing term dominates) |",
        "| wing_rate | C_l_r, C_n_p | (J2 / J2_0) (b0 / b)^2 | wing lift / drag differences ~ C_L c y^2 at the trim C_L (assumption) |",
        "| moment | C_n_beta, C_l_da, C_n_da, C_l_dr, C_n_dr | b0 / b | tail, fuselage, inboard aileron: moment unchanged |",
        "| rate | C_n_r | (b0 / b)^2 | tail yaw damping unchanged (assumption: tail-dominated) |",
        "| force | C_Y_beta, C_Y_dr | 1 | side force referenced to S_w only |",
        "",
        "| xi | b m | " + " | ".join(LATERAL_TERMS) + " |",
        "|---|---|" + "---|" * len(LATERAL_TERMS),
        *[f"| {x:.1f} | {geometry(float(x), inp).span_m:.3f} | "
          + " | ".join(f"{v:.4f}" for v in lateral_derivatives(float(x), inp).values()) + " |" for x in t.xi],
        "",
        "## Asymmetric morphing (`morph/asymmetric-on` = 1)",
        "",
        "Each wing half's telescoping panel has its own deformation, `morph/xi-left` and `morph/xi-right`; the",
        "plant then writes their mean to `morph/xi`, which every table above reads. Off (0, the default) both halves",
        "follow `morph/xi` and every term below is exactly 0 (a JSBSim `<ifthen>`: not even evaluated), so the",
        "symmetric aircraft is bit for bit the one above. The rules (strip theory over the chord c(y) above):",
        "",
        "- Each half carries half of the basic lift, drag and pitching moment at its own span: C_L(alpha, xi_side) / 2,",
        "  C_D(alpha, xi_side) / 2, C_m(alpha, xi_side) / 2 (the same tables, looked up at the half's xi). The axes add",
        "  C(xi_l) / 2 + C(xi_r) / 2 - C(xi) (`aero/force/L_asym`, `D_asym`, `aero/moment/m_asym`): the total is the",
        "  sum of the halves; 0 when the sides are equal. The xi-scheduled elevator and rate terms (tail) stay at the mean xi.",
        "- Centre of pressure of a half: y = J1 / J0 (uniform section coefficient along the half span, the strip",
        "  integration of Nelson's roll-control estimate, ch. 2, and of the roll-damping rule above). [choice] The whole",
        "  half's lift and drag act there, the tail's share included (about 11 % of C_L_alpha at xi = 0): this slightly overstates",
        "  the moment of the lift difference, the conservative side for a roll controller.",
        "- Rolling and yawing moments from the asymmetry (body moments with either frame of the Navion terms),",
        "  lift and drag resolved into body axes through alpha",
        "  (lift L = (sin alpha, 0, -cos alpha) L, drag D = (-cos alpha, 0, -sin alpha) D at (0, +-y, 0)):",
        "  A_L = C_L,l y_l - C_L,r y_r, A_D = C_D,l y_l - C_D,r y_r;",
        "  l = qbar S_w / 2 (A_L cos alpha + A_D sin alpha), n = qbar S_w / 2 (A_L sin alpha - A_D cos alpha)",
        "  (`aero/moment/l_asym`, `n_asym`; positive l right wing down, positive n nose right). A half with less span",
        "  lifts less and drags less: the aircraft rolls towards it and yaws away from it.",
        "- The uncertainty factors of the basic lift, drag and moment multiply their asymmetric terms too.",
        "- Mass (`realism/mass-on` = 1): each half's panel point mass sits at its own y(xi_side), so Ixx and Izz",
        "  follow each half, and the CG moves sideways by m_panel (y_r - y_l) / m.",
        "- The lateral-directional derivatives (previous sections) use the mean span.",
        "",
        "| xi | half-span m | half area J0 m^2 | centre of pressure y m |",
        "|---|---|---|---|",
        *[f"| {x:.1f} | {0.5 * geometry(float(x), inp).span_m:.3f} | {chord_moment(0, float(x), inp):.4f} "
          f"| {half_centroid(float(x), inp):.4f} |" for x in t.xi],
        "",
        "## Realism switches",
        "",
        "Run-time properties (0 = the paper's ideal plant, every output bitwise its input): `realism/actuators-on`",
        "(elevator, aileron, rudder through JSBSim `<actuator>`s: lag, rate limit, clip), `realism/engine-on`",
        "(thrust through a first-order lag), `realism/mass-on` (telescoping panel point masses: Ixx, Izz grow",
        "with xi), `realism/span-on` (the rules above). Values and sources: docs/realism.md.",
        "",
        "## Uncertainty factors",
        "",
        "Multiplicative factors (default 1.0) on the longitudinal terms, for Monte Carlo campaigns;",
        "the reduced model applies the same factors to the same terms (`scales=`).",
        "",
        "| factor | multiplies | JSBSim property |",
        "|---|---|---|",
        *[f"| {name} | {_SCALED_TERMS[name]} | `{prop}` |" for name, prop in SCALE_PROPERTIES.items()],
        "",
        "## Derivatives over xi (per rad)",
        "",
        "| xi | span m | area m^2 | AR | C_L0 | C_L_alpha | C_Dp | K | e | C_m0 | C_m_alpha | C_m_alphadot | d eps/d alpha | alpha_knee deg |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for x in t.xi:
        g, d = geometry(float(x), inp), derivatives(float(x), inp)
        lines.append(
            f"| {x:.1f} | {g.span_m:.3f} | {g.area_m2:.3f} | {g.aspect_ratio:.3f} | {d.CL0:.4f} "
            f"| {d.CL_alpha:.4f} | {d.CDp:.5f} | {d.K:.5f} | {d.oswald_e:.4f} | {d.Cm0:.5f} "
            f"| {d.Cm_alpha:.4f} | {d.Cm_alphadot:.4f} | {d.downwash_gradient:.4f} "
            f"| {math.degrees(alpha_knee(d, inp)):.2f} |")
    lines += [
        "",
        f"Constant over xi: C_L_q = {inp.CL_q.value}, C_m_q = {inp.Cm_q.value}, "
        f"C_L_de = {inp.CL_de.value}, C_m_de = {inp.Cm_de.value}, C_D_de = {inp.CD_de.value}, "
        f"C_L_alphadot = {inp.CL_alphadot.value}.",
        "",
        f"Tables: alpha from {ALPHA_GRID_DEG[0]} to {ALPHA_GRID_DEG[-1]} deg every 0.5 deg, "
        f"xi from {XI_GRID[0]} to {XI_GRID[-1]} every 0.1; JSBSim interpolates linearly and clamps "
        "at the edges, and so does the reduced model.",
        "",
    ]
    return "\n".join(lines)


# ----------------------------------------------------------------------------- files

def generated_files(root: Path) -> dict[Path, str]:
    """Every file this module generates, keyed by its path under ``root``."""
    t = build_tables()
    tr = cruise_trim(render_xml(t))     # the trim depends on the tables, not on the defaults
    return {
        root / "aircraft" / "mfv" / "mfv.xml": render_xml(t, inputs=(tr.delta_e, tr.throttle)),
        root / "aircraft" / "mfv" / "cruise3000.xml": render_initfile(tr),
        root / "docs" / "aero-data.md": render_datasheet(t),
    }


def write(root: Path) -> list[Path]:
    """Write the aircraft XML, its init file and the data sheet under ``root``."""
    return write_generated(generated_files(root))


if __name__ == "__main__":
    for p in write(Path(__file__).resolve().parents[2]):
        print(p)
