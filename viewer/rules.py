"""The rulebook for values: one function per kind of field, shared by the scene loader
(:mod:`viewer.scene`) and the viewer's controls (:mod:`viewer.app.controls`), so both accept
and refuse the same values with the same words and limits.

A rule returns the value as the scene stores it (floats, tuples) or raises
:class:`RuleError` with a message that names no field: the caller adds it (the loader as
``FILE: FIELD: message``, the panel as ``LABEL: message``).
"""

from __future__ import annotations

import math

MAX_SHININESS = 1e7            # beyond it max(c, 0)^shininess is 0 for every c < 1 in float32 anyway


class RuleError(ValueError):
    """A value a rule refuses; ``str(err)`` is the message, without the field."""


def typename(value) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
            list: "an array", tuple: "an array", dict: "a table"}.get(type(value), type(value).__name__)


def describe(value) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def number(value, minimum=None, exclusive_min=None, maximum=None) -> float:
    """A finite number within the given bounds."""
    if not _is_number(value):
        raise RuleError(f"must be a number, got {typename(value)}")
    value = float(value)
    if not math.isfinite(value):
        raise RuleError(f"must be finite, got {value}")
    if minimum is not None and value < minimum:
        raise RuleError(f"must be >= {minimum:g}, got {value:g}")
    if exclusive_min is not None and value <= exclusive_min:
        raise RuleError(f"must be > {exclusive_min:g}, got {value:g}")
    if maximum is not None and value > maximum:
        raise RuleError(f"must be <= {maximum:g}, got {value:g}")
    return value


def integer(value, allowed=None, minimum=None, maximum=None) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise RuleError(f"must be an integer, got {typename(value)}")
    if allowed is not None and value not in allowed:
        raise RuleError(f"must be one of {', '.join(map(str, allowed))}, got {value}")
    if minimum is not None and value < minimum:
        raise RuleError(f"must be >= {minimum}, got {value}")
    if maximum is not None and value > maximum:
        raise RuleError(f"must be <= {maximum}, got {value}")
    return value


def vector(value, length: int = 3, minimum=None, nonzero: bool = False) -> tuple:
    """``length`` finite numbers (each >= ``minimum``); ``nonzero``: not all zero."""
    if not isinstance(value, (list, tuple)) or len(value) != length:
        raise RuleError(f"must be an array of {length} numbers, got {describe(value)}")
    out = []
    for i, x in enumerate(value):
        try:
            out.append(number(x, minimum))
        except RuleError as exc:
            raise RuleError(f"element {i} {exc}") from None
    if nonzero and not any(out):
        raise RuleError("must not be the zero vector")
    return tuple(out)


def color(value) -> tuple[float, float, float]:
    """A colour: a number (monochrome, r = g = b) or [r, g, b]; finite and >= 0."""
    if _is_number(value):
        v = number(value, minimum=0.0)
        return (v, v, v)
    if isinstance(value, (list, tuple)):
        return vector(value, 3, minimum=0.0)
    raise RuleError(f"must be a number or an array [r, g, b], got {typename(value)}")


def choice(value, options) -> str:
    if not isinstance(value, str) or value not in options:
        raise RuleError(f"must be one of {', '.join(repr(o) for o in options)}, got {describe(value)}")
    return value


def boolean(value) -> bool:
    if not isinstance(value, bool):
        raise RuleError(f"must be true or false, got {typename(value)}")
    return value


def coefficients(value, model: str) -> tuple[float, float, float]:
    """F0, F1, F2 of 1/(F0 + F1 d + F2 d^2): each >= 0; under "plausible" not all zero."""
    f = vector(value, 3, minimum=0.0)
    if model == "plausible" and not any(f):
        raise RuleError("F0, F1, F2 must not all be zero (1/(F0 + F1 d + F2 d^2) would be infinite)")
    return f


def shininess(value) -> float:
    return number(value, minimum=0.0, maximum=MAX_SHININESS)


def intensity(value) -> float:
    return number(value, minimum=0.0)


def direction(value) -> tuple[float, float, float]:
    return vector(value, 3, nonzero=True)
