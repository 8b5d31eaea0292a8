"""Field checks for the frozen dataclasses' ``__post_init__`` (one ValueError naming the field),
and the command line's whole-number option type."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable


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
