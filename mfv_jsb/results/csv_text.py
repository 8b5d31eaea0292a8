"""A float table as CSV text, each value in the bytes of Python's ``"%.9g" % x``, by a compiled kernel.

[choice] ``timeseries.csv`` of a 140 s run is 336 000 values; Python's formatting takes
0.08 s of it (0.25 s of a warm three-run ``mfv-jsb run``), the kernel a tenth of that. The
kernel writes a value only where its digits are certain: x = n 10^(X-8) with n the nine-digit
integer, found from one correctly rounded product x 10^k (k within the powers of ten a double
holds exactly, |k| <= 22), whose error (half an ulp, under 6e-8 here) cannot move n unless the
product lies within 1e-6 of a rounding tie (at a decade, 1e8 or 1e9 either side of it gives
the same digits). Those values, and exponents outside that range, are formatted by Python
instead and copied in. The text is byte for byte the same (tests/test_csv_text.py).
"""

from __future__ import annotations

import math

import numpy as np

from mfv_jsb.jit import kernel

#: 10^k for k = 0..22, each exact in a double (5^22 < 2^53).
POW10 = np.array([float(10 ** k) for k in range(23)])
#: The longest value the kernel writes ("-1.23456789e-100") plus its separator.
MAX_WIDTH = 17
#: How close (in units of the last digit) to a tie or a decade a value is left to Python.
MARGIN = 1e-6


@kernel
def _digits(x: float, P: np.ndarray) -> tuple[int, int, int]:
    """(status, n, X) of a finite non-zero ``x``: |x| ~ n 10^(X - 8), 1e8 <= n < 1e9 its nine
    digits rounded (status 0), or status 1: leave it to Python."""
    a = abs(x)
    E = int(math.floor(math.log10(a)))
    y = 0.0
    for _ in range(3):                    # log10's floor can miss by one at a power of ten
        k = 8 - E
        if k > 22 or k < -22:
            return 1, 0, 0
        y = a * P[k] if k >= 0 else a / P[-k]
        if y < 1e8:
            E -= 1
        elif y >= 1e9:
            E += 1
        else:
            break
    if not 1e8 <= y < 1e9:
        return 1, 0, 0
    f = math.floor(y)
    r = y - f
    if abs(r - 0.5) < MARGIN:
        return 1, 0, 0
    n = int(f) + (1 if r > 0.5 else 0)
    # Rounded up to the next decade (also where the product crossed it: either side gives 1e9).
    return (0, n // 10, E + 1) if n == 1000000000 else (0, n, E)


@kernel
def mark_for_python(values: np.ndarray, P: np.ndarray, marks: np.ndarray) -> int:
    """Set ``marks[i]`` = 1 where ``values[i]`` must be formatted by Python; returns how many."""
    count = 0
    for i in range(values.size):
        x = values[i]
        m = 0
        if x != 0.0 and math.isfinite(x):
            m = _digits(x, P)[0]
        marks[i] = m
        count += m
    return count


@kernel
def _write_value(x: float, P: np.ndarray, out: np.ndarray, at: int) -> int:
    """Write ``"%.9g" % x`` into ``out[at:]`` (``x`` not one for Python); returns where it ends."""
    if x != x:
        out[at], out[at + 1], out[at + 2] = 110, 97, 110                     # nan
        return at + 3
    if x < 0.0 or (x == 0.0 and math.copysign(1.0, x) < 0.0):
        out[at] = 45                                                         # -
        at += 1
    if x == 0.0:
        out[at] = 48
        return at + 1
    if math.isinf(x):
        out[at], out[at + 1], out[at + 2] = 105, 110, 102                    # inf
        return at + 3
    _, n, X = _digits(x, P)
    nd = 9
    while nd > 1 and n % 10 == 0:                 # %g drops trailing zeros
        n //= 10
        nd -= 1
    fixed = -4 <= X < 9                           # the notation %g chooses
    if fixed and X < 0:                           # 0.000ddd
        out[at], out[at + 1] = 48, 46
        at += 2
        for _ in range(-X - 1):
            out[at] = 48
            at += 1
        point = nd                                # no point among the digits
    else:
        point = X + 1 if fixed else 1             # digits before the point
    dot = 1 if point < nd else 0
    for j in range(nd - 1, -1, -1):               # the digits, last first, around the point
        out[at + j + (dot if j >= point else 0)] = 48 + n % 10
        n //= 10
    if dot:
        out[at + point] = 46
    at += nd + dot
    for _ in range(point - nd):                   # integer digits beyond the nine significant
        out[at] = 48
        at += 1
    if not fixed:                                 # e+XX, two digits at least
        ax = abs(X)
        out[at], out[at + 1] = 101, 43 if X >= 0 else 45
        at += 2
        if ax >= 100:
            out[at] = 48 + ax // 100
            at += 1
        out[at], out[at + 1] = 48 + (ax // 10) % 10, 48 + ax % 10
        at += 2
    return at


@kernel
def write_rows(values: np.ndarray, n_cols: int, P: np.ndarray, marks: np.ndarray,
               extra: np.ndarray, extra_at: np.ndarray, out: np.ndarray) -> int:
    """Write ``values`` (row-major, ``n_cols`` a row) as CSV lines into ``out`` (ASCII codes);
    the i-th marked value is the text ``extra[extra_at[i]:extra_at[i + 1]]``. Returns the length."""
    at, e = 0, 0
    for i in range(values.size):
        if marks[i]:
            for j in range(extra_at[e], extra_at[e + 1]):
                out[at] = extra[j]
                at += 1
            e += 1
        else:
            at = _write_value(values[i], P, out, at)
        out[at] = 10 if (i + 1) % n_cols == 0 else 44                        # \n or ,
        at += 1
    return at


def csv_rows(table: np.ndarray) -> str:
    """The rows of a 2-D float table as CSV lines, each value ``"%.9g" % x``, comma-separated,
    each line ending in a newline (no header)."""
    values = np.ascontiguousarray(table, dtype=np.float64).ravel()
    if values.size == 0:
        return ""
    marks = np.empty(values.size, dtype=np.int64)
    mark_for_python(values, POW10, marks)
    texts = [("%.9g" % x).encode("ascii") for x in values[marks.astype(bool)].tolist()]
    extra = np.frombuffer(b"".join(texts) or b" ", dtype=np.uint8)
    extra_at = np.zeros(len(texts) + 1, dtype=np.int64)
    np.cumsum([len(t) for t in texts], out=extra_at[1:])
    out = np.empty(values.size * MAX_WIDTH, dtype=np.uint8)
    length = write_rows(values, table.shape[1], POW10, marks, extra, extra_at, out)
    return out[:length].tobytes().decode("ascii")
