"""Reading one table of a scene file, field by field, through the shared rules
(:mod:`viewer.rules`); a refusal is one SceneError naming the file and the field's path."""

from __future__ import annotations

from . import rules
from .errors import SceneError

RGB = tuple[float, float, float]


class TableReader:
    """Reads one TOML table, tracking the field path for error messages."""

    def __init__(self, file: str | None, table: dict, where: str):
        self.file, self.table, self.where = file, table, where
        if not isinstance(table, dict):
            self.fail(None, f"must be a table, got {rules.typename(table)}")

    def name(self, key: str | None) -> str:
        if key is None:
            return self.where or "scene"
        if not (isinstance(key, str) and key.isidentifier()):
            return f"{self.where}[{key!r}]"  # a key no TOML bare key could be, quoted
        return f"{self.where}.{key}" if self.where else key

    def fail(self, key: str | None, message: str):
        raise SceneError(self.file, self.name(key), message)

    def check_keys(self, allowed) -> None:
        for key in self.table:
            if key not in allowed:
                self.fail(key, "unknown field; expected one of " + ", ".join(sorted(allowed)))

    def rule(self, key, rule, default, *args):
        """``rule(value, *args)`` (:mod:`viewer.rules`) on the field; a refusal fails naming it."""
        try:
            return rule(self.table.get(key, default), *args)
        except rules.RuleError as exc:
            self.fail(key, str(exc))

    def field(self, cls, key, default, rule_name: str | None = None):
        """The field read by the rule ``cls`` (a checked scene dataclass, viewer/rules.py) has
        for it (``rule_name``: the class's name for a field the file calls ``key``)."""
        return self.rule(key, cls.FIELD_RULES[rule_name or key], default)

    def make(self, cls, renamed=None, **values):
        """``cls(**values)``; a refusal by the rules between its fields names the file and field."""

        try:
            return cls(**values)
        except SceneError as exc:
            if exc.file is not None:
                raise
            name, message = rules.field_error(exc, cls)
            self.fail((renamed or {}).get(name, name), message)

    def number(self, key, default, minimum=None, exclusive_min=None, maximum=None) -> float:
        return self.rule(key, rules.number, default, minimum, exclusive_min, maximum)

    def integer(self, key, default, allowed=None, minimum=None, maximum=None) -> int:
        return self.rule(key, rules.integer, default, allowed, minimum, maximum)

    def vector(self, key, default, length=3, minimum=None, nonzero=False) -> tuple:
        return self.rule(key, rules.vector, default, length, minimum, nonzero)

    def color(self, key, default) -> RGB:
        return self.rule(key, rules.color, default)

    def choice(self, key, default, options) -> str:
        return self.rule(key, rules.choice, default, options)

    def boolean(self, key, default) -> bool:
        return self.rule(key, rules.boolean, default)

    def string(self, key) -> str:
        if key not in self.table:
            self.fail(key, "is required")
        value = self.table[key]
        if not isinstance(value, str) or not value.strip():
            self.fail(key, f"must be a non-empty string, got {rules.describe(value)}")
        return value

    def sub(self, key) -> "TableReader":
        return TableReader(self.file, self.table.get(key, {}), self.name(key))
