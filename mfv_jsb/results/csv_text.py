"""A numeric table as CSV text, each value as ``"%.9g" % value`` writes it, compiled.

Python's ``%``-format of a run's table (14 000 rows of 32 values) took 0.19 s of a 0.6 s run's
worker on the 2-core machine, a third of what a study's run costs beyond its flight
(2026-12-21). :func:`csv_rows` writes the same bytes in about a quarter of that; on the Python
tier, or for a table it cannot write for certain, it returns Python's own.

The rounding [choice]: ``%.9g`` keeps the nine significant digits of the value's exact binary
rounded half to even. :func:`_nine_digits` computes ``round(|v| x 10^k)`` for ``k = 8 - e``
(``e`` the decimal exponent):

- ``0 <= k <= 22`` (``1e-14 <= |v| < 1e9``, nearly every logged value): ``10^k`` is a double,
  the product and its rounding error (Dekker's two-product) are exact, so the rounding is
  decided exactly, ties included;
- ``|v|`` a whole number below ``2^52``: the quotient by the exact ``10^-k`` and its
  remainder are exact in doubles, ties included;
- otherwise ``10^k`` as two doubles (within ``2^-106`` of it); a value whose rounding that
  leaves in doubt (within ``2^-40`` of a tie; none in the shipped studies) sends the whole
  table to Python's format. So are values beyond ``1e+-290``.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from mfv_jsb import jit
from mfv_jsb.jit import kernel

#: The decimal powers held as two doubles, ``10^k`` for ``|k| <=`` this.
KMAX = 300
#: Beyond these magnitudes the table is left to Python's format.
LIMIT = 1e290
#: The most bytes one value takes: "-1.23456789e-100".
WIDTH = 16
_COMMA, _NEWLINE, _MINUS, _POINT, _ZERO, _E, _PLUS = (ord(c) for c in ",\n-.0e+")


@functools.cache
def _powers() -> tuple[np.ndarray, np.ndarray]:
    """``10^k`` for ``k`` in ``[-KMAX, KMAX]`` as (nearest double, nearest double to the rest),
    built on first use (12 ms: not on the start-up of every command that imports the writer)."""
    from fractions import Fraction

    hi, lo = np.empty(2 * KMAX + 1), np.empty(2 * KMAX + 1)
    for k in range(-KMAX, KMAX + 1):
        exact = Fraction(10) ** k
        hi[k + KMAX] = float(exact)
        lo[k + KMAX] = float(exact - Fraction(hi[k + KMAX]))
    return hi, lo



@kernel(inline=True)
def _split(a: float) -> tuple[float, float]:
    """Dekker's split of ``a`` into two 26-bit halves, ``a = h + l`` exactly."""
    c = 134217729.0 * a
    h = c - (c - a)
    return h, a - h


@kernel(inline=True)
def _product_error(a: float, b: float, p: float) -> float:
    """``a b - p`` for ``p = a * b`` rounded, exactly (Dekker's two-product, no overflow here)."""
    ah, al = _split(a)
    bh, bl = _split(b)
    return ((ah * bh - p) + ah * bl + al * bh) + al * bl


@kernel(inline=True)
def _half_even(n: float, above: float) -> float:
    """``n`` rounded by the sign of ``above`` (the exact fraction less one half): up, down,
    or on a tie (0) to the even one."""
    if above > 0.0 or (above == 0.0 and n % 2.0 == 1.0):
        return n + 1.0
    return n


@kernel(inline=True)
def _nine_digits(a: float, e10: int, hi: np.ndarray, lo: np.ndarray) -> float:
    """``a x 10^(8 - e10)`` rounded half to even, for ``a > 0``; -1.0 if that is in doubt."""
    k = 8 - e10
    if 0 <= k <= 22:                            # 10^k exact: so are the product and its error
        b = hi[k + KMAX]
        p = a * b
        err = _product_error(a, b, p)
        n = math.floor(p)
        d = (p - n) - 0.5                       # exact, a multiple of p's ulp > 2 |err|
        return _half_even(n, d if d != 0.0 else err)
    if k < 0 and a < 4503599627370496.0 and a == math.floor(a):   # whole, below 2^52: exact
        b = hi[-k + KMAX]
        n = math.floor(a / b)
        r = a - n * b
        if r < 0.0:
            n, r = n - 1.0, r + b
        elif r >= b:
            n, r = n + 1.0, r - b
        return _half_even(n, 2.0 * r - b)
    b = hi[k + KMAX]
    p = a * b
    err = _product_error(a, b, p) + a * lo[k + KMAX]
    n = math.floor(p)
    f = (p - n) + err
    if abs(f - 0.5) < 2.0 ** -40:
        return -1.0
    return n + 1.0 if f > 0.5 else (n - 1.0 if f < -0.5 else n)


@kernel(inline=True)
def _put_digits(buf: np.ndarray, at: int, value: int, width: int) -> None:
    """The last ``width`` decimal digits of ``value`` (>= 0), as ASCII, into ``buf[at:at + width]``."""
    for i in range(width - 1, -1, -1):
        buf[at + i] = _ZERO + value % 10
        value //= 10


@kernel(inline=True)
def _put_copy(out: np.ndarray, at: int, digits: np.ndarray, start: int, stop: int) -> int:
    """``digits[start:stop]`` into ``out`` from ``at``; where it ended."""
    for i in range(start, stop):
        out[at] = digits[i]
        at += 1
    return at


@kernel(inline=True)
def _put_zeros(out: np.ndarray, at: int, count: int) -> int:
    """``count`` (none if <= 0) ASCII zeros into ``out`` from ``at``; where they ended."""
    for _ in range(count):
        out[at] = _ZERO
        at += 1
    return at


@kernel
def _rows_kernel(table: np.ndarray, hi: np.ndarray, lo: np.ndarray, digits: np.ndarray,
                 out: np.ndarray) -> int:
    """``table``'s rows into ``out`` as ``"%.9g"`` values, "," between them, "\\n" after each
    row; the bytes written, or -1 if a value is left to Python (``digits``: 9 bytes of room)."""
    rows, cols = table.shape
    at = 0
    for r in range(rows):
        for c in range(cols):
            if c:
                out[at] = _COMMA
                at += 1
            v = table[r, c]
            if v != v:
                out[at], out[at + 1], out[at + 2] = 110, 97, 110          # nan
                at += 3
                continue
            if v < 0.0 or (v == 0.0 and math.copysign(1.0, v) < 0.0):
                out[at] = _MINUS
                at += 1
                v = -v
            if v == 0.0:
                out[at] = _ZERO
                at += 1
                continue
            if v == math.inf:
                out[at], out[at + 1], out[at + 2] = 105, 110, 102         # inf
                at += 3
                continue
            if v > LIMIT or v < 1.0 / LIMIT:
                return -1
            e10 = int(math.floor(math.log10(v)))
            n = _nine_digits(v, e10, hi, lo)
            for _ in range(2):                  # the log's exponent can be one off
                if n < 0.0:
                    return -1
                if n < 1e8:
                    e10 -= 1
                elif n >= 1e9:                  # too small, or rounded up to the next power
                    e10 += 1
                else:
                    break
                n = _nine_digits(v, e10, hi, lo)
            if not 1e8 <= n < 1e9:
                return -1
            _put_digits(digits, 0, int(n), 9)
            kept = 9                            # significant digits once trailing zeros go
            while kept > 1 and digits[kept - 1] == _ZERO:
                kept -= 1
            if e10 < -4 or e10 >= 9:            # d.dddde+XX
                out[at] = digits[0]
                at += 1
                if kept > 1:
                    out[at] = _POINT
                    at = _put_copy(out, at + 1, digits, 1, kept)
                out[at] = _E
                out[at + 1] = _MINUS if e10 < 0 else _PLUS
                x = -e10 if e10 < 0 else e10
                width = 3 if x >= 100 else 2
                _put_digits(out, at + 2, x, width)
                at += 2 + width
            elif e10 >= 0:                      # ddd.ddd
                whole = e10 + 1                 # digits before the point
                at = _put_copy(out, at, digits, 0, min(kept, whole))
                at = _put_zeros(out, at, whole - kept)
                if kept > whole:
                    out[at] = _POINT
                    at = _put_copy(out, at + 1, digits, whole, kept)
            else:                               # 0.000ddd
                out[at], out[at + 1] = _ZERO, _POINT
                at = _put_zeros(out, at + 2, -e10 - 1)
                at = _put_copy(out, at, digits, 0, kept)
        out[at] = _NEWLINE
        at += 1
    return at


def python_rows(table: np.ndarray) -> str:
    """``table``'s rows in Python's own ``"%.9g"`` format (one ``%`` over the whole table: the
    bytes ``np.savetxt(fmt="%.9g", delimiter=",")`` writes, in half its time)."""
    rows, cols = table.shape
    line = ",".join(["%.9g"] * cols) + "\n"
    return (line * rows) % tuple(table.ravel().tolist())


def csv_rows(table: np.ndarray) -> str:
    """The rows of a 2-D float table as CSV text, every value as ``"%.9g" % value`` writes it,
    "," between values and "\\n" after each row.

    Parameters
    ----------
    table : ndarray, shape (rows, columns)
        The values (converted to float64).

    Returns
    -------
    str
        Exactly :func:`python_rows` ``(table)``: compiled on the compiled tier, by Python on
        the Python tier or when a value's rounding is in doubt (see the module's note).
    """
    table = np.ascontiguousarray(table, dtype=np.float64)
    if jit.python_tier() or not table.size:
        return python_rows(table)
    out = np.empty(table.size * (WIDTH + 1) + len(table), dtype=np.uint8)
    n = _rows_kernel(table, *_powers(), np.empty(9, dtype=np.uint8), out)
    return python_rows(table) if n < 0 else out[:n].tobytes().decode("ascii")


def load_writer() -> None:
    """On the compiled tier, compile :func:`csv_rows`'s kernel or load it from the cache into
    this process (before forking workers: 5-8 ms each spared); on the Python tier, nothing."""
    if not jit.python_tier():
        csv_rows(np.zeros((1, 1)))
