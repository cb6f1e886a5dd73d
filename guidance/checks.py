"""The checks of arguments at rosefly.guidance's public entry points: one vocabulary, one message format.

Each check returns the value as the type the entry point computes with, or raises naming the
argument and what is allowed: a :class:`~rosefly.guidance.errors.PlanningTypeError` (a ``TypeError``
and a ``ValueError``) for a value that is not a number at all, a non-finite number or the wrong
type, a ``ValueError`` for a number out of range or arrays of mismatched lengths. The geometry types
(:mod:`rosefly.guidance.geometry`: Point, Pose, Wind) check themselves with these when they are made.

Scalar entry points check everything here; vectorised kernels (``dubins_lengths``, ``look_times``,
``wind_times`` and the like) take arrays as NumPy does, NaN in, NaN out, and say so.
"""

from __future__ import annotations

import math
from collections.abc import Sized

from .errors import PlanningTypeError

__all__ = ["MAX_COORDINATE", "finite", "positive", "non_negative", "coordinate", "integer", "same_length",
           "instance", "place"]

MAX_COORDINATE = 1e7
"""Largest east or north coordinate the planners take, m (10 000 km: beyond it the local plane means
nothing, and squared distances near 1e300 overflow)."""


def finite(value: object, field: str, unit: str) -> float:
    """``value`` as a float, or a :class:`PlanningTypeError` naming ``field`` and its unit."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) and not hasattr(value, "__float__"):
        raise PlanningTypeError(f"{field} must be a finite number ({unit}), got {value!r}", field=field)
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):  # an array of several numbers, say
        raise PlanningTypeError(f"{field} must be a finite number ({unit}), got {value!r}", field=field) from None
    if not math.isfinite(number):
        raise PlanningTypeError(f"{field} must be a finite number ({unit}), got {number!r}", field=field)
    return number


def positive(value: object, field: str, unit: str) -> float:
    """A finite number > 0 (``unit``), or a ValueError naming ``field``."""
    number = _number(value, field, unit, "> 0")
    if not number > 0.0:
        raise ValueError(f"{field} must be finite and > 0 {unit}, got {number!r}")
    return number


def non_negative(value: object, field: str, unit: str) -> float:
    """A finite number >= 0 (``unit``), or a ValueError naming ``field``."""
    number = _number(value, field, unit, ">= 0")
    if not number >= 0.0:
        raise ValueError(f"{field} must be finite and >= 0 {unit}, got {number!r}")
    return number


def coordinate(value: object, field: str) -> float:
    """An east or north coordinate: finite and within +-:data:`MAX_COORDINATE` m."""
    number = finite(value, field, "m")
    if abs(number) > MAX_COORDINATE:
        raise ValueError(f"{field} must lie within +-{MAX_COORDINATE:.0e} m of the origin, got {number!r}")
    return number


def integer(value: object, field: str, *, minimum: int) -> int:
    """An integer >= ``minimum`` (not a bool, not a float), or a ValueError naming ``field``."""
    if isinstance(value, bool) or not hasattr(value, "__index__") or int(value.__index__()) < minimum:  # type: ignore[attr-defined]
        raise ValueError(f"{field} must be an integer >= {minimum}, got {value!r}")
    return int(value.__index__())  # type: ignore[attr-defined]


def same_length(first: tuple[str, Sized], *others: tuple[str, Sized]) -> int:
    """The common length of named sequences, or a ValueError naming the first that differs."""
    name, seq = first
    n = len(seq)
    for other, items in others:
        if len(items) != n:
            raise ValueError(f"{other} has {len(items)} entries for {n} {name}: one per vehicle")
    return n


def instance(value: object, kind: type, field: str) -> object:
    """``value`` if it is a ``kind``, else a PlanningTypeError naming ``field`` and the type wanted."""
    if not isinstance(value, kind):
        raise PlanningTypeError(f"{field} must be a {kind.__name__}, got {value!r}", field=field)
    return value


def place(value: object, kind: type, field: str) -> object:
    """A Point or Pose (``kind``) whose east and north lie within +-:data:`MAX_COORDINATE` m."""
    instance(value, kind, field)
    coordinate(value.east, f"{field} east")  # type: ignore[attr-defined]
    coordinate(value.north, f"{field} north")  # type: ignore[attr-defined]
    return value


def _number(value: object, field: str, unit: str, allowed: str) -> float:
    """``value`` as a float, or a ValueError (a PlanningTypeError for a non-number) saying what is allowed."""
    try:
        return finite(value, field, unit)
    except PlanningTypeError as exc:
        raise PlanningTypeError(f"{field} must be finite and {allowed} {unit}, got {value!r}", field=field) from exc
