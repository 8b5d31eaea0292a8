"""Field checks for the frozen dataclasses' ``__post_init__`` (one ValueError naming the field),
documented value ranges (:class:`Range`, read by the YAML loaders too), and the command line's
whole-number option type."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass


def _require(obj: object, names: tuple[str, ...], ok: Callable[[float], bool], what: str) -> None:
    for name in names:
        value = getattr(obj, name)
        if not isinstance(value, (int, float)) or not math.isfinite(value) or not ok(value):
            raise ValueError(f"{type(obj).__name__}.{name} must be {what}, got {value!r}")


def require_finite(obj: object, *names: str) -> None:
    """Raise ``ValueError`` naming the first of ``names`` whose attribute is not a finite number."""
    _require(obj, names, lambda v: True, "a finite number")


def require_positive(obj: object, *names: str) -> None:
    """Raise ``ValueError`` naming the first of ``names`` whose attribute is not a finite number > 0."""
    _require(obj, names, lambda v: v > 0.0, "a finite number > 0")


def require_non_negative(obj: object, *names: str) -> None:
    """Raise ``ValueError`` naming the first of ``names`` whose attribute is not a finite number >= 0."""
    _require(obj, names, lambda v: v >= 0.0, "a finite number >= 0")


@dataclass(frozen=True, slots=True)
class Range:
    """A documented range of a physical value, in SI units, with the reason for its ends.

    The same object checks a dataclass field (:func:`require_range`), a YAML value (a
    :class:`~mfv_jsb.studies.schema.Number` converter's ``check``: it unpacks like a
    ``(predicate, problem)`` check) and documents the value (docs/realism.md, a JSON Schema's
    ``minimum`` / ``maximum``).

    Parameters
    ----------
    low, high : float
        The ends (finite), ``low < high``.
    reason : str
        Why these ends (one short clause).
    unit : str
        The SI unit, for messages ("s", "m/s", "rad").
    low_open, high_open : bool
        The end itself is outside (``x > low`` rather than ``x >= low``).
    """

    low: float
    high: float
    reason: str
    unit: str = ""
    low_open: bool = False
    high_open: bool = False

    def contains(self, x: float) -> bool:
        """True when ``x`` (SI) is a finite number inside the range."""
        if not math.isfinite(x):
            return False
        above = x > self.low if self.low_open else x >= self.low
        below = x < self.high if self.high_open else x <= self.high
        return above and below

    def text(self, deg: bool = False) -> str:
        """The range as written, e.g. ``[0, 1] s``; in degrees (``deg``) for an angle in rad."""
        lo, hi = (math.degrees(self.low), math.degrees(self.high)) if deg else (self.low, self.high)
        unit = _deg_unit(self.unit) if deg else self.unit
        return (f"{'(' if self.low_open else '['}{lo:g}, {hi:g}{')' if self.high_open else ']'}"
                + (f" {unit}" if unit else ""))

    def problem(self, deg: bool = False) -> str:
        """What a value outside must be, for a one-line error."""
        return f"must be in {self.text(deg)} ({self.reason})"

    def __iter__(self) -> Iterator[object]:
        """``(predicate, problem)``: a Range is also a plain range check."""
        return iter((self.contains, self.problem()))

    def __getitem__(self, i: int) -> object:
        return (self.contains, self.problem())[i]


def _deg_unit(unit: str) -> str:
    return unit.replace("rad", "deg")


def require_range(obj: object, name: str, span: Range) -> None:
    """Raise ``ValueError`` naming ``name`` if its attribute is not a finite number in ``span``."""
    value = getattr(obj, name)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not span.contains(value):
        raise ValueError(f"{type(obj).__name__}.{name} {span.problem()}, got {value!r}")


def require_choice(obj: object, name: str, choices: tuple[str, ...]) -> None:
    """Raise ``ValueError`` naming ``name`` if its attribute is not one of ``choices``."""
    value = getattr(obj, name)
    if value not in choices:
        raise ValueError(f"{type(obj).__name__}.{name} must be one of {choices}, got {value!r}")


def positive_int(text: str, most: int | None = None) -> int:
    """An argparse type: a whole number >= 1 (and <= ``most``)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1 or (most is not None and value > most):
        raise argparse.ArgumentTypeError(f"must be a whole number from 1{f' to {most}' if most else ''}, got {text}")
    return value
