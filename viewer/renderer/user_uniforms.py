"""User uniforms: the plain uniforms a shader declares that the renderer does not set itself.

A value comes from ``--uniform NAME=VALUE``, else the scene file's ``[uniforms]`` table, else
the GLSL initializer (what the program holds after linking). Built-ins with the usual
names (glslViewer, ShaderToy) are filled in by whoever draws: ``u_time`` (float seconds),
``u_frame`` (int), ``u_resolution`` (vec2, the target's size in pixels), ``u_mouse``
(vec2, pixels); headless they are 0 unless given, but ``u_resolution``, the target size.

Declarations are reflected from the linked program (moderngl's members: only active
uniforms, so one the compiler dropped has no control), and read from the sources for
their initializer and hints: ``uniform float u_gain = 1.0; // range 0 4``, ``// log``,
``// color``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from .. import rules
from ..errors import SceneError, ViewerError

# GL type enum -> (GLSL type, scalar kind, components). Samplers and images are absent: the
# renderer binds those itself (material maps, G-buffer).
GL_TYPES = {
    0x1406: ("float", "float", 1),
    0x8B50: ("vec2", "float", 2),
    0x8B51: ("vec3", "float", 3),
    0x8B52: ("vec4", "float", 4),
    0x1404: ("int", "int", 1),
    0x8B53: ("ivec2", "int", 2),
    0x8B54: ("ivec3", "int", 3),
    0x8B55: ("ivec4", "int", 4),
    0x1405: ("uint", "uint", 1),
    0x8DC6: ("uvec2", "uint", 2),
    0x8DC7: ("uvec3", "uint", 3),
    0x8DC8: ("uvec4", "uint", 4),
    0x8B56: ("bool", "bool", 1),
    0x8B57: ("bvec2", "bool", 2),
    0x8B58: ("bvec3", "bool", 3),
    0x8B59: ("bvec4", "bool", 4),
    0x8B5A: ("mat2", "mat", 4),
    0x8B5B: ("mat3", "mat", 9),
    0x8B5C: ("mat4", "mat", 16),
}
BUILTINS = {"u_time": "float", "u_frame": "int", "u_resolution": "vec2", "u_mouse": "vec2"}

_DECLARATION = re.compile(r"^\s*uniform\s+(?:(?:lowp|mediump|highp)\s+)?(\w+)\s+([^;]*);(.*)$")
_DECLARED_NAME = re.compile(r"^\s*(\w+)\s*(\[[^\]]*\])?\s*(=.*)?$")
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_RANGE_HINT = re.compile(rf"\brange\s+({_NUMBER})\s+({_NUMBER})")


class UniformError(ViewerError):
    """A --uniform option that cannot be read (one line naming it)."""


@dataclass(frozen=True)
class Hints:
    """What a comment on the declaration line asks of its control."""

    range: tuple[float, float] | None = None  # // range A B: a slider from A to B
    log: bool = False  # // log: the slider moves in ratios
    color: bool = False  # // color (or a name saying colour): a colour picker


@dataclass(frozen=True)
class Declared:
    """One user uniform of a linked program."""

    name: str
    type: str  # GLSL type: float, vec3, int, bool, mat4, ...
    kind: str  # float | int | uint | bool | mat
    components: int
    array_length: int
    default: object  # its value after linking: the initializer, else 0
    initialized: bool  # the source gives it an initializer
    hints: Hints

    @property
    def count(self) -> int:
        return self.components * self.array_length

    @property
    def builtin(self) -> bool:
        return self.name in BUILTINS


def _parse_hints(comment: str, name: str, components: int) -> Hints:
    text = comment.lower()
    match = _RANGE_HINT.search(text)
    low_high = (float(match.group(1)), float(match.group(2))) if match else None
    if low_high is not None and not low_high[0] < low_high[1]:
        low_high = None
    colourish = "colo" in name.lower() or re.search(r"\bcolou?r\b", text) is not None
    return Hints(range=low_high, log=re.search(r"\blog\b", text) is not None, color=colourish and components in (3, 4))


def source_declarations(sources) -> dict[str, tuple[bool, str]]:
    """name -> (has an initializer, the comment after it) of every ``uniform`` declaration
    in the files of ``sources`` (ShaderSource objects)."""
    found: dict[str, tuple[bool, str]] = {}
    for source in sources:
        for text in source.contents.values():
            for line in text.splitlines():
                match = _DECLARATION.match(line)
                if not match:
                    continue
                comment = match.group(3).split("//", 1)[1] if "//" in match.group(3) else ""
                for part in _split_names(match.group(2)):
                    named = _DECLARED_NAME.match(part)
                    if named and named.group(1) not in found:
                        found[named.group(1)] = (named.group(3) is not None, comment)
    return found


def _split_names(text: str) -> list[str]:
    """``a = vec2(1, 2), b`` -> ['a = vec2(1, 2)', 'b']: commas outside parentheses."""
    parts, depth, current = [], 0, ""
    for ch in text:
        depth += ch == "("
        depth -= ch == ")"
        if ch == "," and depth == 0:
            parts.append(current)
            current = ""
        else:
            current += ch
    return parts + [current]


def reflect(program, sources) -> dict[str, Declared]:
    """The user uniforms of ``program`` (active, not samplers), in the order the files declare
    them (the main file's first: its controls read as the shader does)."""
    import moderngl

    declarations = source_declarations(sources)
    order = {name: i for i, name in enumerate(declarations)}
    out = {}
    for name in sorted(program, key=lambda n: (order.get(n, len(order)), n)):
        member = program[name]
        if not isinstance(member, moderngl.Uniform) or member.gl_type not in GL_TYPES or name.startswith("gl_"):
            continue
        glsl, kind, components = GL_TYPES[member.gl_type]
        initialized, comment = declarations.get(name, (False, ""))
        out[name] = Declared(
            name,
            glsl,
            kind,
            components,
            member.array_length,
            member.value,
            initialized,
            _parse_hints(comment, name, components),
        )
    return out


# --- values -----------------------------------------------------------------------------


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def parse_option(text: str) -> tuple[str, object]:
    """``--uniform NAME=VALUE``: VALUE a number, a comma list (a vector) or true/false."""
    name, sep, raw = text.partition("=")
    name = name.strip()
    if not sep or not name.isidentifier() or not name.isascii() or name.startswith("gl_"):
        raise UniformError(f"--uniform {text}: must be NAME=VALUE, e.g. u_gain=1.5 or u_tint=1,0.8,0.6")
    items = [item.strip() for item in raw.split(",")]
    values = []
    for item in items:
        if item.lower() in ("true", "false"):
            values.append(item.lower() == "true")
            continue
        try:
            number = int(item) if re.fullmatch(r"[-+]?\d+", item) else float(item)
        except ValueError:
            raise UniformError(f"--uniform {name}: {item!r} is not a number or true/false") from None
        values.append(number)
    try:
        value = rules.uniform_value(values[0] if len(values) == 1 else values)
    except rules.RuleError as exc:
        raise UniformError(f"--uniform {name}: {exc}") from None
    return name, value


def apply_overrides(scene, options) -> dict:
    """Put the ``--uniform`` values into ``scene.uniforms`` (they win over the file's);
    returns them, name -> value."""
    given = dict(parse_option(text) for text in options)
    scene.uniforms.update(given)
    return given


def gl_value(declared: Declared, value):
    """``value`` (as written) in the form moderngl takes for ``declared``, or a ValueError
    naming the type it needed."""
    want = f"a {declared.type}" if declared.array_length == 1 else f"{declared.type}[{declared.array_length}]"
    items = value if isinstance(value, (list, tuple)) else [value]
    if len(items) != declared.count:
        noun = "value" if declared.count == 1 else f"{declared.count} values"
        raise ValueError(f"is {want} (needs {noun}), got {_described(value)}")
    kind = declared.kind
    if kind == "bool":
        if not all(isinstance(x, bool) for x in items):
            raise ValueError(f"is {want}: give true or false, got {_described(value)}")
        items = [int(x) for x in items]
    elif kind in ("int", "uint"):
        if not all(_is_number(x) and float(x).is_integer() and (kind == "int" or x >= 0) for x in items):
            raise ValueError(f"is {want}: give whole numbers, got {_described(value)}")
        items = [int(x) for x in items]
    else:
        if not all(_is_number(x) for x in items):
            raise ValueError(f"is {want}: give numbers, got {_described(value)}")
        items = [float(x) for x in items]
    if declared.array_length > 1:
        n = declared.components
        return items if n == 1 else [tuple(items[i : i + n]) for i in range(0, len(items), n)]
    return items[0] if declared.count == 1 else tuple(items)


def _described(value) -> str:
    if isinstance(value, (list, tuple)):
        return f"{len(value)} values"
    return repr(value).lower() if isinstance(value, bool) else repr(value)


def as_written(declared: Declared, gl) -> object:
    """A value read back from GL (moderngl's form) as a scene file writes it."""
    if isinstance(gl, (list, tuple)):
        flat = [x for item in gl for x in (item if isinstance(item, (list, tuple)) else [item])]
    else:
        flat = [gl]
    if declared.kind == "bool":
        flat = [bool(x) for x in flat]
    elif declared.kind in ("int", "uint"):
        flat = [int(x) for x in flat]
    else:
        flat = [float(x) for x in flat]
    return flat[0] if len(flat) == 1 else flat


class UniformValues:
    """Sets the user uniforms of the programs a renderer draws with, before each draw.

    ``strict`` (headless): a name in ``scene.uniforms`` the program does not declare, or a
    value of the wrong type, raises a SceneError naming it (exit 2); the viewer instead
    reports it through ``notice`` and draws on. A declared uniform that nothing sets is
    named once through ``notice`` ("u_tint is 0: no value set").
    """

    def __init__(self, strict: bool = True, notice=None):
        self.strict = strict
        self.notice = notice  # notice(message); None: print on stderr
        self.builtins = {"u_time": 0.0, "u_frame": 0, "u_mouse": (0.0, 0.0)}
        self.option_names: set[str] = set()  # names given as --uniform (their errors name the option)
        self._told: set[str] = set()
        self.problems: list[str] = []  # of the latest apply (the viewer's status bar)

    def tell(self, message: str) -> None:
        if message in self._told:
            return
        self._told.add(message)
        if self.notice is not None:
            self.notice(message)
        else:
            import sys

            print(message, file=sys.stderr)

    def apply(self, program, declared: dict[str, Declared], scene, size) -> None:
        """Set ``program``'s user uniforms (``declared``) for a frame drawn with it alone."""
        self.apply_frame([(program, declared)], declared, scene, size)

    def apply_frame(self, programs, declared: dict[str, Declared], scene, size) -> None:
        """Set the user uniforms of each (program, its declared) of a frame; ``declared``: their
        union (:func:`union`), which a name in ``scene.uniforms`` must be in (a uniform one
        variant declares, e.g. under ``#if SPECULAR_MODEL != 0``, is set where declared)."""
        values = scene.uniforms
        self.problems = []
        for name in values:
            if name not in declared:
                listed = ", ".join(declared) or "none"
                self._problem(scene, name, f"the shader declares no such uniform (its uniforms: {listed})")
        for program, own in programs:
            self._set(program, own, scene, size)

    def _set(self, program, declared: dict[str, Declared], scene, size) -> None:
        values = scene.uniforms
        for name, decl in declared.items():
            if name in values:
                try:
                    program[name].value = gl_value(decl, values[name])
                    continue
                except ValueError as exc:
                    self._problem(scene, name, f"{name} {exc}")
            if name == "u_resolution" and decl.count == 2:
                program[name].value = (float(size[0]), float(size[1]))
            elif name in self.builtins and BUILTINS[name] == decl.type:
                program[name].value = self.builtins[name]
            else:
                program[name].value = decl.default
                if not decl.initialized and not decl.builtin:
                    self.tell(f"{name} is 0: no value set")

    def _problem(self, scene, name: str, message: str) -> None:
        if self.strict:
            if name in self.option_names:
                raise UniformError(f"--uniform {name}: {message}")
            raise SceneError(scene.path, f"uniforms.{name}", message)
        text = f"uniforms.{name}: {message}"
        if text not in self.problems:  # each program of a frame that declares it
            self.problems.append(text)
        self.tell(text)


def union(declared_each) -> dict[str, Declared]:
    """The user uniforms of several programs (a frame's variants): each name once, its first
    declaration's, in the order the programs come."""
    out: dict[str, Declared] = {}
    for declared in declared_each:
        for name, decl in declared.items():
            out.setdefault(name, decl)
    return out
