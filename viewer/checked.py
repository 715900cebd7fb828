"""Scene dataclasses that check themselves by the scene file's rules.

A class lists its fields' rules once (``FIELD_RULES``: field -> a rule of
:mod:`viewer.rules`, returning the value as stored); the loader (viewer/scene.py) reads a
file's fields through the same table, so an object made in code and one read from TOML
are accepted, refused and normalised alike (``scale = 2.0`` becomes (2.0, 2.0, 2.0) in both).
Setting a field runs its rule; rules that tie fields together (``far > near``) run in
``check_together`` when the object is made and after each later change, and a refused
change leaves the object as it was. A refusal is a :class:`SceneError` naming the field
(``FIELD_PREFIX`` + its name: ``scale``, ``kd``, ``camera.far``).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from . import rules
from .errors import SceneError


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
            raise rules.RuleError(f"must be {what}, got {rules.typename(value)}")
        return value
    return rule


def list_of(cls, what: str, most: int | None = None):
    """A rule: a list (or tuple) of ``cls``, at most ``most`` long; stored as a list."""
    def rule(value):
        if not isinstance(value, (list, tuple)):
            raise rules.RuleError(f"must be a list of {what}, got {rules.typename(value)}")
        for i, item in enumerate(value):
            if not isinstance(item, cls):
                raise rules.RuleError(f"element {i} must be {what[:-1] if what.endswith('s') else what}, "
                                      f"got {rules.typename(item)}")
        if most is not None and len(value) > most:
            raise rules.RuleError(f"at most {most} {what} are supported, got {len(value)}")
        return list(value)
    return rule


class FieldError(SceneError, ValueError):
    """A value refused by a field's rules in code: a SceneError (one line naming the field)
    and a ValueError, as Python code expects of a bad value."""


class Checked:
    """Mixed into a scene dataclass: its fields are checked when set (see the module docstring)."""

    FIELD_RULES: ClassVar[dict] = {}
    FIELD_PREFIX: ClassVar[str] = ""
    CROSS_FIELDS: ClassVar[frozenset] = frozenset()   # the fields check_together reads

    def check_together(self) -> None:
        """Rules between fields: raise :meth:`refuse` naming the field at fault."""

    def refuse(self, name: str, message: str) -> FieldError:
        return FieldError(None, self.FIELD_PREFIX + name, message)

    def __setattr__(self, name, value):
        rule = self.FIELD_RULES.get(name)
        if rule is not None:
            try:
                value = rule(plain(value))
            except rules.RuleError as exc:
                raise self.refuse(name, str(exc)) from None
        if name in self.CROSS_FIELDS and self.__dict__.get("_made"):
            missing = object()
            old = self.__dict__.get(name, missing)
            object.__setattr__(self, name, value)
            try:
                self.check_together()
            except SceneError:
                object.__setattr__(self, name, old)  # a refused change keeps the last good state
                raise
            return
        object.__setattr__(self, name, value)

    def __post_init__(self):
        self.check_together()
        object.__setattr__(self, "_made", True)


def field_error(exc: SceneError, cls) -> tuple[str, str]:
    """(the field's name within its table, message) of a refusal by ``cls``'s rules."""
    field = exc.field or ""
    prefix = cls.FIELD_PREFIX
    return (field[len(prefix):] if prefix and field.startswith(prefix) else field), exc.message
