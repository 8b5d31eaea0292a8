"""Field checks for the frozen dataclasses' ``__post_init__``: one ValueError naming the field."""

from __future__ import annotations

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
