"""The compiled CSV writer (mfv_jsb/results/csv_text.py) writes Python's "%.9g" bytes: every value
kind it takes itself (so a writer that always fell back to Python would fail here too), ties and
powers of ten included; what it leaves to Python; and the Python tier."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from mfv_jsb import jit
from mfv_jsb.results import csv_text

needs_jit = pytest.mark.skipif(not jit.ENABLED, reason="MFV_JSB_NO_JIT: no compiled writer")


def _compiled(table: np.ndarray) -> str | None:
    """The kernel's own text of ``table``, None where it leaves the table to Python."""
    table = np.ascontiguousarray(table, dtype=np.float64)
    out = np.empty(table.size * (csv_text.WIDTH + 1) + len(table), dtype=np.uint8)
    n = csv_text._rows_kernel(table, *csv_text._powers(), np.empty(9, dtype=np.uint8), out)
    return None if n < 0 else out[:n].tobytes().decode("ascii")


def _python(table: np.ndarray) -> str:
    return "".join(",".join("%.9g" % v for v in row) + "\n" for row in np.atleast_2d(table))


POWERS = 10.0 ** np.arange(-289, 290)
#: Exact ties at the ninth digit (half to even), near-ties, roundings that carry to the next power
#: of ten, each notation's boundary (1e-05 / 0.0001, 123456789 / 1e+09), whole numbers at and
#: beyond 2^52, and signed zero.
EDGES = np.array([
    1000000.125, 1000000.375, 999999999.5, 123456789.5, 123456788.5, 1234567895.0, 1234567885.0,
    12345678950.0, 2.0 ** 52 + 1.0, 2.0 ** 53 + 2.0, 9007199254740993.0 * 4, 999999999.4999999,
    9.9999999949999e-5, 9.999999995e-5, 99999999.95, 999999999.0, 1e9, 1e8, 1e-4, 1e-5,
    0.0001234567891, 123456789.0, 1.5, 2.5, 0.5, 0.01 * 7, 3000.0, -0.0, 0.0, 1e-290, 1e290])


@needs_jit
@pytest.mark.parametrize("values", [
    EDGES, POWERS, np.nextafter(POWERS, 0.0), np.nextafter(POWERS, np.inf),
    np.arange(14001) * 0.01,                                        # a run's clock
    np.array([np.nan, np.inf, -np.inf, -np.nan])],
    ids=["edges", "powers", "below-powers", "above-powers", "clock", "non-finite"])
def test_the_kernel_writes_pythons_bytes_itself(values):
    table = np.concatenate([values, -values]).reshape(-1, 2)
    assert _compiled(table) == _python(table)


@needs_jit
@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(st.lists(st.floats(allow_nan=False, allow_infinity=False, min_value=-1e290, max_value=1e290)
                .filter(lambda v: v == 0.0 or abs(v) >= 1e-290), min_size=1, max_size=24))
def test_any_value_in_its_range_is_written_as_python_writes_it(values):
    for table in (np.array([values]), np.array(values).reshape(-1, 1)):    # one row, one column
        assert _compiled(table) == _python(table)


@needs_jit
def test_random_doubles_of_every_exponent_are_written_as_python_writes_them():
    rng = np.random.default_rng(23)
    v = rng.integers(0, 2 ** 63, size=60000, dtype=np.int64).view(np.float64)
    v = v[np.isfinite(v) & (np.abs(v) <= 1e290) & (np.abs(v) >= 1e-290)]
    table = v[: len(v) // 6 * 6].reshape(-1, 6)
    assert _compiled(table) == _python(table)


@pytest.mark.parametrize("beyond", [1e291, -1e300, 1e-291, 5e-324, 1.7e308])
def test_values_beyond_its_range_are_left_to_python(beyond):
    table = np.array([[1.0, beyond]])
    if jit.ENABLED:
        assert _compiled(table) is None
    assert csv_text.csv_rows(table) == _python(table)


def test_on_the_python_tier_it_is_pythons_format(monkeypatch):
    table = np.array([[1.0, 2.5e-7, np.nan]])
    monkeypatch.setattr(csv_text, "_rows_kernel", None)       # must not be reached
    with jit.python_path():
        assert csv_text.csv_rows(table) == "1,2.5e-07,nan\n"
    assert csv_text.csv_rows(np.empty((0, 3))) == ""


@needs_jit
def test_each_new_loop_marker_brings_the_writer_into_the_cache(tmp_path, monkeypatch):
    """A cache that holds a loop holds the writer (loop/compiled_marks.py): a warm command after
    a campaign (which writes no time series) must not wait 3 s for the writer's compile."""
    from mfv_jsb.loop import compiled_marks
    from mfv_jsb.loop.simulate import layout_of
    from mfv_jsb.studies.scenario import load_study
    from mfv_jsb.vehicle.paths import project_root

    loaded = []
    monkeypatch.setattr(jit, "CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(csv_text, "load_writer", lambda: loaded.append(jit.python_tier()))
    layout = layout_of(load_study(project_root() / "scenarios" / "scenario2.yaml").runs[0])
    compiled_marks.mark_compiled(layout, "jsbsim")
    assert loaded == [False] and compiled_marks.is_cached(layout, "jsbsim")
    compiled_marks.mark_compiled(layout, "jsbsim")          # marked already: nothing to load
    assert loaded == [False]
