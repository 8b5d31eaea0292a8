"""Operating points and modes of both plants (issue "High-fidelity vs reduced model"; issue 15).

Per span deformation xi: the trims of the reduced model (paper Eq. 1) with the paper's
g = 9.8 and with JSBSim's effective gravity, JSBSim's own trim, and the short-period and
phugoid modes of the reduced model's linearisation against JSBSim's own
``FGLinearization`` at the same condition. From the same linearisation, JSBSim's
lateral-directional modes (Dutch roll, roll subsidence, spiral; :mod:`.lateral_modes`) for the
ideal plant and with the realism span rules and panel mass, checked against a hand-assembled
Navion matrix, and once at the book's flight condition against Nelson's Navion roots
(:func:`navion_book_check`; docs/modes.md).

``FGLinearization`` needs an engine: it reads ``GetPropulsion()->GetEngine(0)`` without a
check (``src/initialization/FGLinearization.cpp``) and the mfv aircraft has none (thrust is an
external force), so on the aircraft as it is the call dies with SIGSEGV. [choice] JSBSim is
linearised on a temporary copy of the XML with one inert engine (an electric engine of 0 W
driving a ``direct`` thruster): same forces and moments (checked: equal accelerations), and a
non-propeller thruster adds no RPM state. Its B matrix is about JSBSim's stock inputs
(``fcs/throttle-cmd-norm``, ``fcs/elevator-cmd-norm``, ...), which this aircraft does not
read, so it is zero; only the A matrices are compared.
"""

from __future__ import annotations

import json
import math
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

import jsbsim
import numpy as np

from mfv_jsb.realism.config import Mass, Realism, Span
from mfv_jsb.studies.lateral_modes import (LATERAL_MODES, LATERAL_STATE, NELSON_DERIVATIVES, NELSON_ROOTS,
                                           NELSON_V, lateral_matrix, lateral_modes, name_lateral_roots,
                                           navion_matrix)
from mfv_jsb.vehicle import atmosphere, paths
from mfv_jsb.vehicle import units
from mfv_jsb.vehicle.aero import AeroData, load_aircraft
from mfv_jsb.vehicle.model import G_PAPER, ReducedModel, Trim, TrimError
from mfv_jsb.plants import jsbsim as jsb
from mfv_jsb.results.plots import new_figure, write_figure
from mfv_jsb.results.report import atomic_write_text, markdown_table

__all__ = [
    "DEFAULT_XIS",
    "LATERAL_QUANTITIES",
    "MODES",
    "STATE",
    "jsbsim_linearisation",
    "lateral_modes_figure",
    "lateral_point",
    "lateral_table",
    "longitudinal_modes",
    "modes_figure",
    "modes_json",
    "modes_main",
    "modes_table",
    "navion_book_check",
    "operating_point",
    "operating_points",
    "reduced_linearisation",
]

#: Span deformations of the comparison.
DEFAULT_XIS = (0.0, 0.25, 0.5, 0.75, 1.0)
#: State order of the A matrices: the reduced model's x.
STATE = ("V", "alpha", "theta", "q", "h")
#: Longitudinal modes, slowest last in the eigenvalues' order of magnitude.
MODES = ("short_period", "phugoid")
#: FGLinearization's names and units of the states in :data:`STATE`, and the factor to SI.
_JSBSIM_STATE = (("Vt", "ft/s", units.FT_TO_M), ("Alpha", "rad", 1.0), ("Theta", "rad", 1.0),
                 ("Q", "rad/s", 1.0), ("Alt", "ft", units.FT_TO_M))
#: The same for :data:`mfv_jsb.studies.lateral_modes.LATERAL_STATE` (already SI).
_JSBSIM_LATERAL = (("Beta", "rad", 1.0), ("P", "rad/s", 1.0), ("R", "rad/s", 1.0), ("Phi", "rad", 1.0))
_TRIMS = ("reduced_g_paper", "reduced_g_eff", "jsbsim")
#: The morphing-geometry lateral plant: the realism span rules and telescoping panel mass.
_SPAN_MASS = Realism(mass=Mass(enabled=True), span=Span(enabled=True))
#: The lateral quantities compared (relative differences).
LATERAL_QUANTITIES = {"dutch_roll": ("omega_rad_s", "zeta"), "roll_subsidence": ("eigenvalue",),
                      "spiral": ("eigenvalue",)}
_INERT_ENGINE = ('<?xml version="1.0"?>\n'
                 '<electric_engine name="inert"> <power unit="WATTS"> 0 </power> </electric_engine>\n')
_INERT_THRUSTER = '<?xml version="1.0"?>\n<direct name="inert"/>\n'
_PROPULSION = """  <propulsion>
    <!-- mfv_jsb.studies.modes: inert engine so that FGLinearization has an engine 0 (0 W, no thrust). -->
    <engine file="inert_engine">
      <thruster file="inert_thruster">
        <location unit="M"> <x>0.0</x> <y>0.0</y> <z>0.0</z> </location>
      </thruster>
    </engine>
  </propulsion>

"""


# ----------------------------------------------------------------------------- linearisations

def _inert_engine_root(folder: Path, aircraft_xml: str) -> Path:
    """Write a JSBSim root under ``folder``: the aircraft with one inert engine added."""
    marker = "  <external_reactions>"
    if marker not in aircraft_xml or "<propulsion" in aircraft_xml:
        raise ValueError("aircraft XML: expected <external_reactions> and no <propulsion> section")
    (folder / "aircraft" / "mfv").mkdir(parents=True)
    (folder / "engine").mkdir()
    (folder / "aircraft" / "mfv" / "mfv.xml").write_text(
        aircraft_xml.replace(marker, _PROPULSION + marker, 1))
    (folder / "engine" / "inert_engine.xml").write_text(_INERT_ENGINE)
    (folder / "engine" / "inert_thruster.xml").write_text(_INERT_THRUSTER)
    return folder


def _state_block(lin: jsbsim.FGLinearization, spec: Sequence[tuple[str, str, float]]) -> np.ndarray:
    """FGLinearization's A restricted to the states of ``spec`` (name, unit, factor to SI), in SI.

    Raises
    ------
    ValueError
        If JSBSim's state names or units are not the expected ones.
    """
    names, units_ = list(lin.x_names), list(lin.x_units)
    idx, scale = [], []
    for name, unit, to_si in spec:
        if name not in names or units_[names.index(name)] != unit:
            raise ValueError(f"FGLinearization: expected state {name} [{unit}], got "
                             f"{list(zip(names, units_))}")
        idx.append(names.index(name))
        scale.append(to_si)
    s = np.array(scale)
    A = np.asarray(lin.system_matrix)[np.ix_(idx, idx)]
    return s[:, None] * A / s[None, :]


def jsbsim_linearisation(trim: Trim, root: Path | None = None, realism: Realism | None = None,
                         stability_axes: bool = True) -> tuple[np.ndarray, np.ndarray, float]:
    """JSBSim's own linearisation (``FGLinearization``) at a condition, and its effective gravity.

    Parameters
    ----------
    trim
        The condition (state and inputs), normally JSBSim's own trim.
    root
        JSBSim root holding the aircraft; default: the installed project's.
    realism
        Realism effects of the plant (default: the ideal plant the paper studies fly).
    stability_axes
        The aircraft's :data:`~mfv_jsb.vehicle.aerogen.STABILITY_AXES_ON`: the lateral data in
        Nelson's frames (default, what every run flies) or the earlier body-axis application
        (``lateral_frames: legacy``).

    Returns
    -------
    A : numpy.ndarray
        5x5 Jacobian of (V', alpha', theta', q', h') in x = (V, alpha, theta, q, h), SI.
    A_lateral : numpy.ndarray
        4x4 Jacobian of the lateral states :data:`mfv_jsb.studies.lateral_modes.LATERAL_STATE`
        (beta, p, r, phi), SI, from the same linearisation.
    g_eff : float
        :meth:`mfv_jsb.plants.jsbsim.JSBSimPlant.effective_gravity` at the condition (m/s^2).
    """
    xml = paths.aircraft_file(root).read_text()
    with tempfile.TemporaryDirectory(prefix="mfv-lin-") as tmp:
        plant = jsb.JSBSimPlant(root=_inert_engine_root(Path(tmp), xml), realism=realism,
                                lateral_frames="nelson" if stability_axes else "legacy")
        plant.set_condition(trim)
        g_eff = plant.effective_gravity()
        lin = jsbsim.FGLinearization(plant.fdm)
        A, A_lat = _state_block(lin, _JSBSIM_STATE), _state_block(lin, _JSBSIM_LATERAL)
        del lin, plant
    return A, A_lat, g_eff


def reduced_linearisation(model: ReducedModel, V: float, h: float, xi: float) -> tuple[Trim, np.ndarray]:
    """The reduced model's trim at (V, h, xi) and its 5x5 A matrix there (SI)."""
    t = model.trim(V, h, xi)
    return t, model.linearise(t)[0]


def longitudinal_modes(A: np.ndarray) -> dict[str, dict[str, float]]:
    """Short-period and phugoid natural frequency (rad/s) and damping ratio of A's (V, alpha, theta, q) block.

    Parameters
    ----------
    A
        At least 4x4, states ordered (V, alpha, theta, q, ...).

    Raises
    ------
    ValueError
        If the block has not two oscillatory pairs (the modes cannot be named then).
    """
    return name_longitudinal_roots(np.linalg.eigvals(np.asarray(A)[:4, :4]))


def name_longitudinal_roots(roots: Sequence[complex]) -> dict[str, dict[str, float]]:
    """:func:`longitudinal_modes` from the roots themselves (the faster oscillatory pair is the
    short period; real roots, such as the altitude mode, are left out).

    Raises
    ------
    ValueError
        If there are not two oscillatory pairs.
    """
    upper = sorted((e for e in np.asarray(roots, dtype=complex) if e.imag > 0.0), key=abs)
    if len(upper) != 2:
        raise ValueError(f"expected two oscillatory longitudinal modes, eigenvalues {list(roots)}")
    phugoid, short = upper
    return {name: {"omega_rad_s": float(abs(e)), "zeta": float(-e.real / abs(e))}
            for name, e in (("short_period", short), ("phugoid", phugoid))}


# ----------------------------------------------------------------------------- operating points

def _difference(a: dict[str, float], b: dict[str, float]) -> dict[str, float]:
    return {k: a[k] - b[k] for k in a}


def _relative(a: dict[str, dict[str, float]], b: dict[str, dict[str, float]]) -> dict[str, dict[str, float]]:
    """a / b - 1 per mode and quantity."""
    return {m: {k: a[m][k] / b[m][k] - 1.0 for k in a[m]} for m in a}


def operating_point(xi: float, V: float = 50.0, h: float = 3000.0, aero: AeroData | None = None,
                    root: Path | None = None) -> dict:
    """Trims and modes of both plants at one xi (see :func:`operating_points`).

    ``aero`` is the reduced model's data (default: read from the XML JSBSim flies); pass a
    modified one to see what a reduced model that drifted from the XML gives.
    """
    aero = aero or load_aircraft(paths.aircraft_file(root))
    t_jsb = jsb.trim(V, h, xi, root=root)
    A_jsb, A_lat, g_eff = jsbsim_linearisation(t_jsb, root)
    t_paper = ReducedModel(aero).trim(V, h, xi)
    t_red, A_red = reduced_linearisation(ReducedModel(aero, g=g_eff), V, h, xi)
    trims = dict(zip(_TRIMS, (t.as_dict() for t in (t_paper, t_red, t_jsb))))
    m_red, m_jsb = longitudinal_modes(A_red), longitudinal_modes(A_jsb)
    return {
        "xi": float(xi), "V": float(V), "h": float(h), "g_paper": G_PAPER, "g_eff": g_eff,
        "trim": trims,
        "trim_diff": {f"{k}_minus_jsbsim": _difference(trims[k], trims["jsbsim"]) for k in _TRIMS[:2]},
        "modes": {"reduced": m_red, "jsbsim": m_jsb},
        "modes_rel_diff": _relative(m_jsb, m_red),
        "A": {"state": list(STATE), "reduced": A_red.tolist(), "jsbsim": A_jsb.tolist()},
        "lateral": lateral_point(t_jsb, A_lat, g_eff, root),
    }


def lateral_point(trim: Trim, A_jsbsim: np.ndarray, g_eff: float, root: Path | None = None) -> dict:
    """Lateral-directional matrices and modes at one JSBSim trim (part of :func:`operating_point`).

    Parameters
    ----------
    trim
        JSBSim's trim.
    A_jsbsim
        FGLinearization's (beta, p, r, phi) block of the ideal plant at ``trim``.
    g_eff
        The effective gravity there (m/s^2), for the hand-assembled matrix.
    root
        JSBSim root (default: the installed project's).

    Returns
    -------
    dict
        ``modes`` and ``A`` (state order :data:`~mfv_jsb.studies.lateral_modes.LATERAL_STATE`)
        of ``jsbsim`` (the ideal plant every run flies: Navion derivatives on b0, constant
        inertia; the lateral data in Nelson's frames), ``jsbsim_span_mass`` (the realism span
        rules and panel mass on, the same trim: the panels move neither mass nor CG),
        ``jsbsim_legacy`` (the ideal plant with the earlier body-axis application,
        ``lateral_frames: legacy``: :data:`~mfv_jsb.vehicle.aerogen.STABILITY_AXES_ON` = 0) and ``navion_hand``
        (the Navion derivatives assembled by hand as the aircraft applies them:
        :func:`~mfv_jsb.studies.lateral_modes.navion_matrix` at the trim alpha);
        ``hand_max_abs_diff`` = max |A_jsbsim - A_hand|.
    """
    _, A_span, _ = jsbsim_linearisation(trim, root, _SPAN_MASS)
    _, A_legacy, _ = jsbsim_linearisation(trim, root, stability_axes=False)
    A_hand = _navion_as_flown(trim, g_eff)
    mats = {"jsbsim": A_jsbsim, "jsbsim_span_mass": A_span, "jsbsim_legacy": A_legacy, "navion_hand": A_hand}
    return {"modes": {k: lateral_modes(A) for k, A in mats.items()},
            "A": {"state": list(LATERAL_STATE), **{k: A.tolist() for k, A in mats.items()}},
            "hand_max_abs_diff": float(np.abs(A_jsbsim - A_hand).max())}


def _navion_as_flown(trim: Trim, g_eff: float) -> np.ndarray:
    """The Navion's lateral matrix as the aircraft applies it: stability-axis derivatives in body
    axes at the trim alpha (:func:`~mfv_jsb.studies.lateral_modes.navion_matrix`)."""
    return navion_matrix(trim.V, atmosphere.density(trim.h), g_eff, trim.alpha, trim.theta)


def _lateral_relative(a: dict, b: dict) -> dict[str, dict[str, float]]:
    """a / b - 1 of the :data:`LATERAL_QUANTITIES`."""
    return {m: {q: a[m][q] / b[m][q] - 1.0 for q in qs} for m, qs in LATERAL_QUANTITIES.items()}


def navion_book_check(root: Path | None = None) -> dict:
    """The lateral modes at the book's flight condition against Nelson's Navion roots.

    JSBSim trimmed at u0 = 176 ft/s, sea level, xi = 0 (the MFV's mass and inertia are the
    Navion's; it trims there at alpha ~ 0, so its body axes are the book's stability axes).

    Returns
    -------
    dict
        ``condition`` (``V``, ``h``, ``xi``, ``alpha_deg``); ``modes``: ``nelson`` (the book's
        roots), ``nelson_derivatives`` (the book's dimensional derivatives assembled here, g =
        32.2 ft/s^2), ``navion_stability_axes`` (the book's non-dimensional derivatives, the
        book's model: stability axes; standard-atmosphere density and JSBSim's effective
        gravity), ``navion_as_flown`` (the same derivatives as the aircraft applies them, in body
        axes at the trim alpha), ``jsbsim`` (the lateral data in Nelson's frames),
        ``jsbsim_legacy`` (the earlier body-axis application, wind-axis side force:
        ``lateral_frames: legacy``); ``rel_diff`` (each / nelson - 1).
    """
    t = jsb.trim(NELSON_V, 0.0, 0.0, root=root)
    _, A_jsb, g_eff = jsbsim_linearisation(t, root)
    _, A_legacy, _ = jsbsim_linearisation(t, root, stability_axes=False)
    roots = NELSON_ROOTS
    modes = {
        "nelson": name_lateral_roots([roots["spiral"], roots["roll_subsidence"],
                                      roots["dutch_roll"], roots["dutch_roll"].conjugate()]),
        "nelson_derivatives": lateral_modes(lateral_matrix(NELSON_DERIVATIVES, NELSON_V,
                                                           32.2 * units.FT_TO_M)),
        "navion_stability_axes": lateral_modes(navion_matrix(t.V, atmosphere.density(t.h), g_eff)),
        "navion_as_flown": lateral_modes(_navion_as_flown(t, g_eff)),
        "jsbsim": lateral_modes(A_jsb),
        "jsbsim_legacy": lateral_modes(A_legacy),
    }
    return {"condition": {"V": t.V, "h": t.h, "xi": t.xi, "alpha_deg": math.degrees(t.alpha)},
            "modes": modes,
            "rel_diff": {k: _lateral_relative(m, modes["nelson"]) for k, m in modes.items()
                         if k != "nelson"}}


def operating_points(xis: Sequence[float] = DEFAULT_XIS, V: float = 50.0, h: float = 3000.0,
                     aero: AeroData | None = None, root: Path | None = None) -> list[dict]:
    """Per xi, the trims and longitudinal modes of both plants, and JSBSim's lateral modes.

    Parameters
    ----------
    xis
        Span deformations.
    V, h
        Speed (m/s) and altitude (m) of the level trims.
    aero
        Data of the reduced model (default: the XML's).
    root
        JSBSim root (default: the installed project's).

    Returns
    -------
    list of dict
        One dict per xi with keys ``xi, V, h, g_paper, g_eff``; ``trim`` (``reduced_g_paper``,
        ``reduced_g_eff``, ``jsbsim``: ``alpha_deg, theta_deg, elevator_deg, throttle``);
        ``trim_diff`` (each reduced trim minus JSBSim's); ``modes`` (``reduced``, ``jsbsim``:
        ``short_period``/``phugoid`` -> ``omega_rad_s``, ``zeta``; the reduced model linearised
        at its matched-gravity trim, JSBSim by ``FGLinearization`` at its own trim);
        ``modes_rel_diff`` (JSBSim / reduced - 1); ``A`` (both 5x5 matrices, SI, state order
        :data:`STATE`); ``lateral`` (JSBSim's lateral-directional matrices and modes,
        :func:`lateral_point`). Plain floats and lists: ready for JSON.

    Raises
    ------
    mfv_jsb.vehicle.model.TrimError
        If a plant has no trim at a condition.
    """
    aero = aero or load_aircraft(paths.aircraft_file(root))
    return [operating_point(xi, V, h, aero, root) for xi in xis]


# ----------------------------------------------------------------------------- reports

def _trim_row(p: dict) -> list[str]:
    cells = [f"{p['xi']:.2f}"]
    for key, fmt in (("alpha_deg", ".4f"), ("elevator_deg", ".4f"), ("throttle", ".5f")):
        cells.append(format(p["trim"]["jsbsim"][key], fmt))
        cells.extend(format(p["trim_diff"][f"{k}_minus_jsbsim"][key], "+.2e") for k in _TRIMS[:2])
    return cells


def _modes_row(p: dict) -> list[str]:
    cells = [f"{p['xi']:.2f}"]
    for mode in MODES:
        for q in ("omega_rad_s", "zeta"):
            cells.extend(format(p["modes"][plant][mode][q], ".5f") for plant in ("reduced", "jsbsim"))
            cells.append(format(p["modes_rel_diff"][mode][q], "+.1e"))
    return cells


#: Lateral plants of the report: key in ``point["lateral"]["modes"]`` and label.
_LATERAL_PLANTS = (("jsbsim", "ideal, Nelson's frames (flown)"), ("jsbsim_span_mass", "span + mass, Nelson's frames"),
                   ("jsbsim_legacy", "ideal, legacy frames"))
#: Rows of the book check: key in ``navion_book_check()["modes"]`` and label.
_BOOK_ROWS = (("nelson", "Nelson (book roots)"),
              ("nelson_derivatives", "book's dimensional derivatives, assembled here"),
              ("navion_stability_axes", "Navion coefficients, book's model (stability axes)"),
              ("navion_as_flown", "Navion coefficients as the aircraft applies them"),
              ("jsbsim", "JSBSim FGLinearization, Nelson's frames (flown)"),
              ("jsbsim_legacy", "JSBSim, legacy frames (lateral_frames: legacy)"))
_LATERAL_HEAD = ["DR ω [rad/s]", "DR ζ", "DR period [s]", "roll λ [1/s]", "roll τ [s]",
                 "spiral λ [1/s]", "spiral t½ / t2 [s]"]


def _lateral_cells(m: dict) -> list[str]:
    """The :data:`_LATERAL_HEAD` cells of one set of lateral modes."""
    dr, roll, sp = (m[k] for k in LATERAL_MODES)
    t2 = f"{'t½' if sp['stable'] else 't2'} {sp['time_to_half_or_double_s']:.4g}"
    return [f"{dr['omega_rad_s']:.4f}", f"{dr['zeta']:.4f}", f"{dr['period_s']:.3f}",
            f"{roll['eigenvalue']:.4f}", f"{roll['time_constant_s']:.4f}",
            f"{sp['eigenvalue']:+.5f}", t2]


def lateral_table(points: Sequence[dict], navion: dict | None = None) -> list[str]:
    """Markdown lines: the lateral modes per xi (both lateral plants) and the book check."""
    rows = [[f"{p['xi']:.2f}", label, *_lateral_cells(p["lateral"]["modes"][key])]
            for p in points for key, label in _LATERAL_PLANTS]
    worst = max(p["lateral"]["hand_max_abs_diff"] for p in points)
    lines = [
        "## Lateral-directional modes (eigenvalues of the (beta, p, r, phi) block)",
        "",
        "JSBSim's FGLinearization at its own trim. ideal: the Navion derivatives on b0, constant "
        "inertia, in Nelson's frames (aero/mfv/stability-axes-on = 1), the plant every run flies "
        "(flown); span + mass: the realism span rules and telescoping panel mass on; ideal, legacy "
        "frames: the earlier body-axis application (= 0; a scenario's lateral_frames: legacy). DR Dutch roll; t½ time to half amplitude (stable), t2 time to "
        "double (unstable). Hand-assembled Navion matrix vs FGLinearization (ideal): "
        f"max |ΔA| = {worst:.2e} over xi.",
        "",
        *markdown_table(["xi", "plant", *_LATERAL_HEAD], rows, numeric=True),
    ]
    if navion is not None:
        c = navion["condition"]
        lines += [
            "",
            f"## Navion check at the book's condition (V = {c['V']:.3f} m/s = 176 ft/s, "
            f"h = {c['h']:g} m, xi = {c['xi']:g}; JSBSim trims at alpha = {c['alpha_deg']:.3f} deg)",
            "",
            "Nelson, Flight Stability and Automatic Control, 2nd ed., Ch. 5, the Navion's lateral "
            "roots (stick fixed, Ixz = 0). Legacy frames: C_Y_beta on JSBSim's wind-axis SIDE force "
            "(which adds -C_D to the body-axis C_Y_beta) and the stability-axis derivatives applied "
            "in body axes.",
            "",
            *markdown_table(["source", *_LATERAL_HEAD],
                            [[label, *_lateral_cells(navion["modes"][key])] for key, label in _BOOK_ROWS],
                            numeric=True),
        ]
    return lines


def modes_table(points: Sequence[dict], navion: dict | None = None) -> str:
    """Markdown: the trims (JSBSim's and the reduced model's differences), the longitudinal modes
    of both plants, the lateral-directional modes and (given ``navion``, the result of
    :func:`navion_book_check`) the comparison with the book."""
    V, h = points[0]["V"], points[0]["h"]
    g_eff = ", ".join(f"{p['g_eff']:.5f}" for p in points)
    trim_head = ["xi"] + [f"{q} {c}" for q in ("alpha [deg]", "elevator [deg]", "throttle")
                          for c in ("JSBSim", "Δ red. g=9.8", "Δ red. g_eff")]
    mode_head = ["xi"] + [f"{m} {q} {c}" for m in ("SP", "PH") for q in ("ω [rad/s]", "ζ")
                          for c in ("red.", "JSBSim", "rel.")]
    lines = [
        f"## Trims at V = {V:g} m/s, h = {h:g} m (level flight; theta = alpha)",
        "",
        f"Reduced model with the paper's g = {G_PAPER} and with JSBSim's effective gravity "
        f"g_eff = {g_eff} m/s^2 (per xi); Δ = reduced minus JSBSim.",
        "",
        *markdown_table(trim_head, [_trim_row(p) for p in points], numeric=True),
        "",
        "## Longitudinal modes (eigenvalues of the (V, alpha, theta, q) block)",
        "",
        "Reduced model linearised at its g_eff trim (central differences); JSBSim by its own "
        "FGLinearization at its own trim. SP short period, PH phugoid; rel. = JSBSim / reduced - 1.",
        "",
        *markdown_table(mode_head, [_modes_row(p) for p in points], numeric=True),
        "",
        *lateral_table(points, navion),
    ]
    return "\n".join(lines) + "\n"


def modes_json(points: Sequence[dict], navion: dict | None = None) -> dict:
    """The operating points as one JSON-ready document (with the maximum relative mode
    differences, the largest lateral hand-vs-JSBSim difference, and ``navion_check`` if given)."""
    worst = {m: {q: max(abs(p["modes_rel_diff"][m][q]) for p in points) for q in ("omega_rad_s", "zeta")}
             for m in MODES}
    doc = {"V": points[0]["V"], "h": points[0]["h"], "xis": [p["xi"] for p in points],
           "max_abs_modes_rel_diff": worst,
           "lateral_hand_max_abs_diff": max(p["lateral"]["hand_max_abs_diff"] for p in points),
           "points": list(points)}
    if navion is not None:
        doc["navion_check"] = navion
    return doc


def _mode_series(points: Sequence[dict], plant: str, mode: str, q: str) -> list[float]:
    return [p["modes"][plant][mode][q] for p in points]


def modes_figure(points: Sequence[dict], path: Path | str) -> Path:
    """PNG (and its PDF beside it): short-period and phugoid frequency and damping vs xi for
    both plants (atomic writes, :func:`mfv_jsb.results.plots.write_figure`); returns the PNG."""
    fig = new_figure(9.0, 6.5)
    xi = [p["xi"] for p in points]
    axes = fig.subplots(2, 2, sharex=True)
    labels = {"omega_rad_s": "ω_n [rad/s]", "zeta": "ζ"}
    for col, mode in enumerate(MODES):
        for row, q in enumerate(("omega_rad_s", "zeta")):
            ax = axes[row][col]
            ax.plot(xi, _mode_series(points, "reduced", mode, q), "o-", label="reduced (Eq. 1, g_eff)")
            ax.plot(xi, _mode_series(points, "jsbsim", mode, q), "x--", label="JSBSim FGLinearization")
            ax.set_title(f"{mode.replace('_', ' ')}: {labels[q]}")
            ax.set_ylabel(labels[q])
            ax.grid(True, alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("span deformation ξ")
    axes[0][0].legend(fontsize="small")
    return write_figure(fig, path, dpi=120).png


def _lateral_series(points: Sequence[dict], plant: str, mode: str, q: str) -> list[float]:
    return [p["lateral"]["modes"][plant][mode][q] for p in points]


def lateral_modes_figure(points: Sequence[dict], path: Path | str) -> Path:
    """PNG (and its PDF beside it): Dutch roll frequency and damping, roll time constant and
    spiral eigenvalue vs xi, ideal plant and span rules + panel mass; returns the PNG."""
    fig = new_figure(9.0, 6.5)
    xi = [p["xi"] for p in points]
    panels = (("dutch_roll", "omega_rad_s", "Dutch roll ω_n [rad/s]"),
              ("dutch_roll", "zeta", "Dutch roll ζ"),
              ("roll_subsidence", "time_constant_s", "roll subsidence τ [s]"),
              ("spiral", "eigenvalue", "spiral λ [1/s] (> 0 diverges)"))
    axes = fig.subplots(2, 2, sharex=True)
    for ax, (mode, q, label) in zip(axes.flat, panels):
        for (plant, name), style in zip(_LATERAL_PLANTS, ("o-", "x--")):
            ax.plot(xi, _lateral_series(points, plant, mode, q), style, label=f"JSBSim, {name}")
        if mode == "spiral":
            ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set_title(label)
        ax.grid(True, alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("span deformation ξ")
    axes[0][0].legend(fontsize="small")
    return write_figure(fig, path, dpi=120).png


def modes_main(out_dir: Path, xis: Sequence[float] = DEFAULT_XIS, V: float = 50.0,
               h: float = 3000.0) -> int:
    """Compute the operating points and the book check, write ``modes.md``, ``modes.json``,
    ``modes.png``, ``modes-lateral.png`` (PDFs beside), print the table.

    Returns
    -------
    int
        Exit status: 0, or 2 if a plant has no trim at an operating point (bad input: the
        reason goes to stderr, nothing is written).
    """
    try:
        points = operating_points(xis, V, h)
    except TrimError as exc:
        print(f"mfv-jsb modes: {exc}", file=sys.stderr)
        return 2
    navion = navion_book_check()
    out_dir = Path(out_dir)
    table = modes_table(points, navion)
    atomic_write_text(out_dir / "modes.md", table)
    atomic_write_text(out_dir / "modes.json", json.dumps(modes_json(points, navion), indent=2) + "\n")
    modes_figure(points, out_dir / "modes.png")
    lateral_modes_figure(points, out_dir / "modes-lateral.png")
    print(table, end="")
    return 0
