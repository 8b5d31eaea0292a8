"""The compiled CSV formatter (mfv_jsb.results.csv_text) writes the bytes of Python's "%.9g" for
every double: random bit patterns, every magnitude, rounding ties, decades and their neighbours."""

import numpy as np
import pytest

from mfv_jsb import jit
from mfv_jsb.results.csv_text import POW10, csv_rows, mark_for_python

#: Values per family (the pure-Python kernels of MFV_JSB_NO_JIT=1 are slow).
N = 40000 if jit.ENABLED else 2000


def _python(table: np.ndarray) -> str:
    return "".join(",".join("%.9g" % x for x in row) + "\n" for row in table.tolist())


def _neighbours(base: np.ndarray, ulps: int = 3) -> np.ndarray:
    out = [base]
    for direction in (np.inf, -np.inf):
        v = base
        for _ in range(ulps):
            v = np.nextafter(v, direction)
            out.append(v)
    return np.concatenate(out)


def _families(rng) -> dict[str, np.ndarray]:
    n9 = rng.integers(10**8, 10**9, N).astype(float)
    exp = rng.integers(-14, 8, N).astype(float)
    decades = 10.0 ** np.arange(-30, 31).astype(float)
    return {
        "bit patterns": rng.integers(0, 2**64, N, dtype=np.uint64).view(np.float64),
        "log-uniform": 10.0 ** rng.uniform(-30, 30, N) * rng.choice([-1.0, 1.0], N),
        "short decimals": np.round(rng.uniform(-1000, 1000, N), 3),
        "ties": (n9 + 0.5) * 10.0 ** exp,
        "near ties": _neighbours((n9[:N // 8] + 0.5) * 10.0 ** exp[:N // 8]),
        "near decades": _neighbours(np.concatenate([decades, (1e9 - 0.5) * decades * 1e-9,
                                                    (1e8 - 0.05) * decades * 1e-8])),
        "specials": np.array([0.0, -0.0, np.nan, -np.nan, np.inf, -np.inf, 5e-324, -5e-324,
                              1.7976931348623157e308, 1e-5, 1e-4, 123456789.0, 1234567890.0,
                              0.5, 1.0, 100.0, 1e22, 1e23, 1e-22, 1e-23, 999999999.5, 99999999.95]),
    }


@pytest.mark.parametrize("family", list(_families(np.random.default_rng(0))))
def test_every_value_is_written_as_python_formats_it(family):
    values = _families(np.random.default_rng(11))[family]
    values = np.concatenate([values, -values])
    table = values[: values.size // 4 * 4].reshape(-1, 4)
    assert csv_rows(table) == _python(table)


def test_only_values_near_a_tie_or_far_out_go_to_python():
    rng = np.random.default_rng(3)
    ordinary = rng.normal(scale=50.0, size=10000)          # what a run logs
    marks = np.empty(ordinary.size, dtype=np.int64)
    assert mark_for_python(ordinary, POW10, marks) == 0
    hard = np.array([123456789.5, 1.234567895, 1e-300, 1e300, 1.5])
    marks = np.empty(hard.size, dtype=np.int64)
    assert mark_for_python(hard, POW10, marks) == 4 and marks.tolist() == [1, 1, 1, 1, 0]
    assert csv_rows(hard.reshape(1, -1)) == _python(hard.reshape(1, -1))


def test_an_empty_table_is_no_text():
    assert csv_rows(np.empty((0, 5))) == ""
