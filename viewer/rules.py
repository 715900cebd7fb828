"""The rulebook for values: one function per kind of field, shared by the scene loader
(:mod:`viewer.scene`) and the viewer's controls (:mod:`viewer.app.controls`), so both accept
and refuse the same values with the same words and limits.

A rule returns the value as the scene stores it (floats, tuples) or raises
:class:`RuleError` with a message that names no field: the caller adds it (the loader as
``FILE: FIELD: message``, the panel as ``LABEL: message``).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from .errors import SceneError

MAX_SHININESS = 1e7  # beyond it max(c, 0)^shininess is 0 for every c < 1 in float32 anyway


class RuleError(ValueError):
    """A value a rule refuses; ``str(err)`` is the message, without the field."""


def typename(value) -> str:
    return {
        bool: "a boolean",
        int: "an integer",
        float: "a number",
        str: "a string",
        list: "an array",
        tuple: "an array",
        dict: "a table",
    }.get(type(value), type(value).__name__)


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


def scale(value) -> tuple[float, float, float]:
    """A scale: a number (uniform, s = sx = sy = sz) or [sx, sy, sz]; finite and non-zero on
    every axis (a flat object has no normal matrix)."""
    if _is_number(value):
        s = number(value)
        value = (s, s, s)
    elif isinstance(value, (list, tuple)):
        value = vector(value, 3)
    else:
        raise RuleError(f"must be a number or an array [sx, sy, sz], got {typename(value)}")
    if any(abs(s) < 1e-30 for s in value):
        raise RuleError("must be non-zero on every axis (a flat object has no normal matrix)")
    return value


def image_size(value, largest: int) -> tuple[int, int]:
    """[width, height] in whole pixels, each 1 to ``largest``."""
    if (
        not isinstance(value, (list, tuple))
        or len(value) != 2
        or any(isinstance(s, bool) or not isinstance(s, int) for s in value)
    ):
        raise RuleError(f"must be [width, height] in whole pixels, got {describe(value)}")
    if not all(1 <= s <= largest for s in value):
        raise RuleError(f"each side must be between 1 and {largest}, got {list(value)}")
    return (int(value[0]), int(value[1]))


def text(value) -> str:
    """A non-empty string."""
    if not isinstance(value, str) or not value.strip():
        raise RuleError(f"must be a non-empty string, got {describe(value)}")
    return value


# --- objects that check themselves --------------------------------------------------------
# Scene dataclasses that check themselves by the scene file's rules.
# Scene dataclasses that check themselves by the scene file's rules.
#
# A class lists its fields' rules once (``FIELD_RULES``: field -> a rule of
# :mod:`viewer.rules`, returning the value as stored); the loader (viewer/scene.py) reads a
# file's fields through the same table, so an object made in code and one read from TOML
# are accepted, refused and normalised alike (``scale = 2.0`` becomes (2.0, 2.0, 2.0) in both).
# Setting a field runs its rule; rules that tie fields together (``far > near``) run in
# ``check_together`` when the object is made and after each later change, and a refused
# change leaves the object as it was. A refusal is a :class:`SceneError` naming the field
# (``FIELD_PREFIX`` + its name: ``scale``, ``kd``, ``camera.far``).


def plain(value):
    """NumPy arrays and scalars as the lists and numbers the rules (and TOML) take."""
    if isinstance(value, np.ndarray):
        return [plain(x) for x in value.tolist()] if value.ndim else value.item()
    if isinstance(value, np.generic):
        return value.item()
    return value


def instance_of(cls, what: str):
    """A rule: the value must be a ``cls`` (``what`` names it in the message)."""

    def rule(value):
        if not isinstance(value, cls):
            raise RuleError(f"must be {what}, got {typename(value)}")
        return value

    return rule


def list_of(cls, what: str, most: int | None = None):
    """A rule: a list (or tuple) of ``cls``, at most ``most`` long; stored as a list."""

    def rule(value):
        if not isinstance(value, (list, tuple)):
            raise RuleError(f"must be a list of {what}, got {typename(value)}")
        for i, item in enumerate(value):
            if not isinstance(item, cls):
                raise RuleError(
                    f"element {i} must be {what[:-1] if what.endswith('s') else what}, got {typename(item)}"
                )
        if most is not None and len(value) > most:
            raise RuleError(f"at most {most} {what} are supported, got {len(value)}")
        return value if isinstance(value, list) else list(value)  # a list given is kept (not copied)

    return rule


class FieldError(SceneError, ValueError):
    """A value refused by a field's rules in code: a SceneError (one line naming the field)
    and a ValueError, as Python code expects of a bad value."""


class Checked:
    """Mixed into a scene dataclass: its fields are checked when set (see the module docstring)."""

    FIELD_RULES: ClassVar[dict] = {}
    FIELD_PREFIX: ClassVar[str] = ""
    CROSS_FIELDS: ClassVar[frozenset] = frozenset()  # the fields check_together reads

    def check_together(self) -> None:
        """Rules between fields: raise :meth:`refuse` naming the field at fault."""

    def refusal_for(self, name: str, exc: SceneError) -> SceneError:
        """The refusal of a change to ``name`` that broke a rule between fields (``exc``): by
        default ``exc``; a class may name the field edited instead (Camera: near above far)."""
        return exc

    def refuse(self, name: str, message: str) -> FieldError:
        return FieldError(None, self.FIELD_PREFIX + name, message)

    def __setattr__(self, name, value):
        rule = self.FIELD_RULES.get(name)
        if rule is not None:
            try:
                value = rule(plain(value))
            except RuleError as exc:
                raise self.refuse(name, str(exc)) from None
        if name in self.CROSS_FIELDS and self.__dict__.get("_made"):
            missing = object()
            old = self.__dict__.get(name, missing)
            object.__setattr__(self, name, value)
            try:
                self.check_together()
            except SceneError as exc:
                refusal = self.refusal_for(name, exc)
                object.__setattr__(self, name, old)  # a refused change keeps the last good state
                raise refusal from None
            return
        object.__setattr__(self, name, value)

    def __post_init__(self):
        self.check_together()
        object.__setattr__(self, "_made", True)


def field_error(exc: SceneError, cls) -> tuple[str, str]:
    """(the field's name within its table, message) of a refusal by ``cls``'s rules."""
    field = exc.field or ""
    prefix = cls.FIELD_PREFIX
    return (field[len(prefix) :] if prefix and field.startswith(prefix) else field), exc.message


MAX_UNIFORM_COMPONENTS = 16  # a mat4: the longest list a [uniforms] value may be


def uniform_name(name) -> str:
    """A user uniform's name ([uniforms], --uniform): a GLSL identifier not starting gl_."""
    if not (isinstance(name, str) and name.isidentifier() and name.isascii()) or name.startswith("gl_"):
        raise RuleError("is not a GLSL uniform name (letters, digits and _, not starting gl_)")
    return name


def uniform_value(value):
    """A user uniform's value as written: a finite number, true/false, or a list of 2 to 16
    numbers (a vector, a matrix) or booleans; which of them the shader needs is checked
    against its declaration when it draws (viewer/renderer/user_uniforms.py)."""
    if isinstance(value, bool) or (_is_number(value) and math.isfinite(value)):
        return value
    if isinstance(value, (list, tuple)) and 2 <= len(value) <= MAX_UNIFORM_COMPONENTS:
        if all(_is_number(x) and math.isfinite(x) for x in value) or all(isinstance(x, bool) for x in value):
            return list(value)
    raise RuleError(
        "must be a finite number, true/false, or a list of 2 to "
        f"{MAX_UNIFORM_COMPONENTS} numbers (a vector), got {describe(value)}"
    )


def uniforms_table(value) -> dict:
    """A scene's [uniforms] made in code: name -> value, each by :func:`uniform_name` and
    :func:`uniform_value` (the loader reads the table key by key with the same two rules)."""
    if not isinstance(value, dict):
        raise RuleError(f"must be a table of uniform names to values, got {typename(value)}")
    checked = {}
    for name, item in value.items():
        try:
            checked[uniform_name(name)] = uniform_value(plain(item))
        except RuleError as exc:
            raise RuleError(f"{name}: {exc}") from None
    return checked
