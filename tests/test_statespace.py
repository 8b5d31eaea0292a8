"""mfv_jsb.linearize (issue 24, item 2): both plants as python-control StateSpace models with
named states, inputs and outputs, the eigenvalues mfv-jsb modes computes, JSBSim's B by its own
accelerations, and a one-line error without python-control."""

import sys

import numpy as np
import pytest

import mfv_jsb
from mfv_jsb.studies import modes
from mfv_jsb.studies.statespace import INPUTS, STATES, matrices

control = pytest.importorskip("control")


def _sorted(ev):
    return np.array(sorted(np.asarray(ev, dtype=complex), key=lambda e: (round(e.real, 9), e.imag)))


@pytest.fixture(scope="module")
def point():
    """What mfv-jsb modes computes at xi = 0.5 (V = 50 m/s, h = 3000 m)."""
    return modes.operating_point(0.5)


def test_named_states_inputs_and_outputs_in_si():
    sys_ = mfv_jsb.linearize("reduced", V=50.0, h=3000.0, xi=0.5)
    assert isinstance(sys_, control.StateSpace)
    assert sys_.state_labels == ["V_m_s", "alpha_rad", "theta_rad", "q_rad_s", "h_m"]
    assert sys_.input_labels == ["delta_e_rad", "throttle"] and sys_.output_labels == sys_.state_labels
    np.testing.assert_array_equal(sys_.C, np.eye(5))
    np.testing.assert_array_equal(sys_.D, np.zeros((5, 2)))
    # the elevator pitches the nose down (positive trailing edge down), throttle accelerates
    assert sys_.B[3, 0] < 0.0 and sys_.B[0, 1] > 0.0


def test_eigenvalues_are_those_mfv_jsb_modes_computes(point):
    """The same linearisations: the reduced model at JSBSim's effective gravity (as modes
    linearises it) and JSBSim's FGLinearization, longitudinal and lateral. Identical matrices,
    so identical eigenvalues (the tolerance only absorbs the order of a conjugate pair)."""
    cases = (("reduced", "longitudinal", point["g_eff"], point["A"]["reduced"]),
             ("jsbsim", "longitudinal", None, point["A"]["jsbsim"]),
             ("jsbsim", "lateral", None, point["lateral"]["A"]["jsbsim"]))
    for plant, axes, g, A in cases:
        sys_ = mfv_jsb.linearize(plant, V=50.0, h=3000.0, xi=0.5, axes=axes, g=g)
        assert sys_.state_labels == list(STATES[axes]) and sys_.input_labels == list(INPUTS[axes])
        np.testing.assert_allclose(_sorted(sys_.poles()), _sorted(np.linalg.eigvals(A)), rtol=1e-12,
                                   err_msg=f"{plant} {axes}")
    sp = modes.longitudinal_modes(mfv_jsb.linearize("jsbsim", xi=0.5).A)["short_period"]
    assert sp == point["modes"]["jsbsim"]["short_period"]


def test_jsbsim_input_matrix_agrees_with_the_reduced_models(point):
    """JSBSim's B (central differences of its accelerations) against Eq. 1's at matched gravity:
    the plants' accelerations agree to 1e-5 (docs/architecture.md, Plants), their trims to
    3e-4 deg; 1 % on every entry above 1e-3 and 1e-5 absolute below is what that allows."""
    A_j, B_j, _ = matrices("jsbsim", xi=0.5)
    _, B_r, _ = matrices("reduced", xi=0.5, g=point["g_eff"])
    big = np.abs(B_r) > 1e-3
    np.testing.assert_allclose(B_j[big], B_r[big], rtol=1e-2)
    np.testing.assert_allclose(B_j[~big], B_r[~big], atol=1e-5)
    _, B_lat, _ = matrices("jsbsim", xi=0.5, axes="lateral")
    assert B_lat[1, 0] < -1.0 and B_lat[2, 1] < -1.0      # aileron rolls, rudder yaws (Navion signs)
    np.testing.assert_array_equal(B_lat[3], 0.0)


def test_the_field_s_tools_take_it():
    """An LQR on it stabilises the short-period and phugoid (the h mode is left out)."""
    sys_ = mfv_jsb.linearize("reduced", xi=0.0)
    sub = control.ss(sys_.A[:4, :4], sys_.B[:4], np.eye(4), np.zeros((4, 2)))
    K, _, poles = control.lqr(sub, np.diag([1.0, 10.0, 10.0, 1.0]), np.diag([10.0, 1.0]))
    assert K.shape == (2, 4) and (np.real(poles) < 0.0).all()


def test_without_python_control_one_line_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "control", None)          # hidden: import control fails
    with pytest.raises(ImportError) as info:
        mfv_jsb.linearize("reduced")
    assert "pip install 'mfv-jsb[control]'" in str(info.value) and "\n" not in str(info.value)
    assert matrices("reduced")[0].shape == (5, 5)               # the arrays need nothing


@pytest.mark.parametrize("kw, fragment", [
    ({"plant": "x"}, "plant must be"), ({"axes": "roll"}, "axes must be"),
    ({"axes": "lateral"}, "the reduced model is longitudinal"), ({"V": -1.0}, "V must be"),
    ({"xi": 2.0}, "xi must lie"), ({"plant": "jsbsim", "g": 9.8}, "JSBSim has its own")])
def test_bad_arguments(kw, fragment):
    with pytest.raises(ValueError, match=fragment):
        mfv_jsb.linearize(**kw)


def test_readme_python_control_snippet_runs():
    import re
    from pathlib import Path
    text = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    section = text.split("## python-control models", 1)[1].split("\n## ", 1)[0]
    snippet = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    scope: dict = {}
    exec(compile(snippet, "README.md", "exec"), scope)      # noqa: S102 - the README's own code
    assert scope["P"].state_labels[0] == "V_m_s" and np.isfinite(scope["pm"])
