"""GLSL sources: includes, injected defines, and errors mapped back to files.

Layout of a compiled stage (the moderngl-window ShaderSource idea, extended):

    #version 330 core            <- the main file's #version, moved first
    #define NAME VALUE           <- the feature defines
    #line 1 0                    <- back to line 1 of file 0 (the #version line is blanked)
    ...main file...
    #line 100001 1               <- start of included file 1
    ...included file...
    #line K 0                    <- back in file 0, at the line after the #include
    ...

The second number of ``#line`` is GLSL's source-string number; we use it as a file id,
and :attr:`ShaderSource.files` maps ids back to paths. Drivers do not always report it
(Mesa says source string 0 for an undeclared identifier in any file), so the line
numbers carry the file too: file k's line n is numbered k * LINE_STRIDE + n, unique in
the compiled text. A driver message ``0:100042(7): error`` becomes
``.../lighting.glsl:42: error`` whatever string number it names.
"""

from __future__ import annotations

import ctypes
import os
import re

from ..errors import ShaderError

_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"\s*(//.*)?$')
_VERSION = re.compile(r"^\s*#\s*version\b")
# Mesa: "0:12(5): error: ..."; NVIDIA: "0(12) : error C0000: ..."; AMD/others: "ERROR: 0:12: ..."
_LOG_PATTERNS = (
    re.compile(r"^(?P<file>\d+):(?P<line>\d+)\(\d+\):\s*(?P<msg>.*)$"),
    re.compile(r"^(?P<file>\d+)\((?P<line>\d+)\)\s*:\s*(?P<msg>.*)$"),
    re.compile(r"^(?:ERROR|WARNING):\s*(?P<file>\d+):(?P<line>\d+):\s*(?P<msg>.*)$"),
)
MAX_INCLUDE_DEPTH = 16
LINE_STRIDE = 100_000  # file k's lines are numbered from k * LINE_STRIDE + 1


def compiled_line(file_id: int, line: int) -> int:
    """The number the compiled text gives line ``line`` of file ``file_id``."""
    return file_id * LINE_STRIDE + line


def source_line(reported_file: int, reported_line: int) -> tuple[int, int]:
    """(file id, line in that file) of a driver's (source string, line): the line
    alone names the file; the string number only counts for lines below LINE_STRIDE."""
    if reported_line > LINE_STRIDE:
        return reported_line // LINE_STRIDE, reported_line % LINE_STRIDE
    return reported_file, reported_line


class ShaderSource:
    """One shader stage: ``path`` with its includes resolved and ``defines`` injected."""

    def __init__(self, path: str, defines: dict[str, str] | None = None, search_dirs=(), overlay: bool = False):
        self.path = os.path.abspath(path)
        self.defines = dict(defines or {})
        self.search_dirs = [os.path.dirname(self.path)] + [os.path.abspath(d) for d in search_dirs]
        # overlay: ``search_dirs`` come before the including file's own folder, so a one-file
        # --shader-dir's lighting.glsl replaces the shipped one in a shipped mesh.frag too.
        self.overlay = overlay
        self.files: list[str] = []  # file id -> absolute path
        self.contents: dict[str, str] = {}
        body = self._expand(self.path, depth=0, stack=())
        version, body = self._split_version(body)
        file_table = [f"// source {i}: {os.path.basename(f)}" for i, f in enumerate(self.files)]
        lines = [version] + [f"#define {k} {v}" for k, v in self.defines.items()] + file_table + ["#line 1 0"] + body
        self.text = "\n".join(lines) + "\n"

    # -- building --------------------------------------------------------------

    def _read(self, path: str) -> str:
        try:
            with open(path, encoding="utf-8") as fh:
                text = fh.read()
        except OSError as exc:
            raise ShaderError(
                "preprocess", [(path, 0, f"cannot read shader: {exc.strerror or exc}")], str(exc)
            ) from None
        self.contents[path] = text
        return text

    def _resolve(self, name: str, including: str) -> str | None:
        own = [os.path.dirname(including)]
        for d in self.search_dirs[1:] + own if self.overlay else own + self.search_dirs:
            candidate = os.path.join(d, name)
            if os.path.isfile(candidate):
                return os.path.abspath(candidate)
        return None

    def _expand(self, path: str, depth: int, stack: tuple) -> list[str]:
        file_id = len(self.files)
        self.files.append(path)
        out = []
        lines = self._read(path).splitlines()
        if len(lines) >= LINE_STRIDE:
            raise ShaderError("preprocess", [(path, LINE_STRIDE, f"longer than {LINE_STRIDE - 1} lines")], path)
        for number, line in enumerate(lines, start=1):
            m = _INCLUDE.match(line)
            if not m:
                if depth > 0 and _VERSION.match(line):
                    raise ShaderError("preprocess", [(path, number, "#version is only allowed in the main file")], line)
                out.append(line)
                continue
            target = self._resolve(m.group(1), path)
            if target is None:
                raise ShaderError("preprocess", [(path, number, f'#include "{m.group(1)}": file not found')], line)
            if target in stack or target == path or depth + 1 > MAX_INCLUDE_DEPTH:
                raise ShaderError("preprocess", [(path, number, f'#include "{m.group(1)}": circular include')], line)
            if target in self.files:  # each file once per stage (an implicit include guard)
                out.append(f"// {m.group(1)} already included")
                continue
            child_id = len(self.files)
            out.append(f"#line {compiled_line(child_id, 1)} {child_id}")
            out.extend(self._expand(target, depth + 1, stack + (path,)))
            out.append(f"#line {compiled_line(file_id, number + 1)} {file_id}")
        return out

    def _split_version(self, body: list[str]) -> tuple[str, list[str]]:
        for i, line in enumerate(body):
            if line.startswith("#line"):
                break  # an include came first: no #version before it
            if _VERSION.match(line):
                return line.strip(), body[:i] + [""] + body[i + 1 :]
        raise ShaderError("preprocess", [(self.path, 1, "missing #version directive (it must come first)")], "")

    # -- errors ------------------------------------------------------------------

    def map_log(self, log: str) -> list[tuple[str, int, str]]:
        """Driver log lines -> ``(file, line, message)`` in the files the user edits."""
        mapped = []
        for raw in log.splitlines():
            raw = raw.strip()
            if not raw:
                continue
            for pattern in _LOG_PATTERNS:
                m = pattern.match(raw)
                if m:
                    file_id, line = source_line(int(m.group("file")), int(m.group("line")))
                    path = self.files[file_id] if file_id < len(self.files) else self.path
                    mapped.append((path, line, m.group("msg").strip()))
                    break
        return mapped


def stage_sources(
    shader_dir: str, name: str, defines: dict[str, str] | None = None
) -> tuple[ShaderSource, ShaderSource]:
    """``name.vert`` and ``name.frag`` of ``shader_dir`` with ``defines``: a program outside the
    renderer's table (viewer/renderer/programs.py builds those, with their features)."""
    vert = ShaderSource(os.path.join(shader_dir, f"{name}.vert"), defines, [shader_dir])
    frag = ShaderSource(os.path.join(shader_dir, f"{name}.frag"), defines, [shader_dir])
    return vert, frag


def _split_moderngl_log(message: str) -> dict[str, str]:
    """moderngl's error text has sections titled vertex_shader / fragment_shader / Program."""
    sections, current = {}, None
    for line in message.splitlines():
        if line in ("vertex_shader", "fragment_shader", "geometry_shader", "Program"):
            current = line
            sections[current] = ""
        elif current and not set(line) <= {"="}:
            sections[current] += line + "\n"
    return sections


_GL_VERTEX_SHADER = 0x8B31
_GL_FRAGMENT_SHADER = 0x8B30
_GL_COMPILE_STATUS = 0x8B81
_GL_INFO_LOG_LENGTH = 0x8B84


class _StageCompiler:
    """Compiles single shader stages with raw GL calls, deleting every object it makes.

    moderngl's ``ctx.program`` leaks a program and a shader object each time a stage
    fails to compile (measured on Mesa 22.3: +1 program, +1 shader per failure), which a
    hot-reload session full of typos would pile up. Checking each stage first keeps
    failed compiles leak-free; link failures in moderngl do not leak.
    The entry points come from eglGetProcAddress or glXGetProcAddress, whichever API has
    the context current on this thread (libglvnd's stubs dispatch to it).
    """

    _loaded: dict[str, _StageCompiler | None] = {}

    def __init__(self, proc):
        def fn(name, restype, *argtypes):
            address = proc(name.encode())
            if not address:
                raise OSError(f"{name} not found")
            return ctypes.CFUNCTYPE(restype, *argtypes)(address)

        u, i, p = ctypes.c_uint, ctypes.c_int, ctypes.c_void_p
        self.create = fn("glCreateShader", u, u)
        self.source = fn("glShaderSource", None, u, i, ctypes.POINTER(ctypes.c_char_p), p)
        self.compile = fn("glCompileShader", None, u)
        self.get = fn("glGetShaderiv", None, u, u, ctypes.POINTER(i))
        self.log = fn("glGetShaderInfoLog", None, u, i, ctypes.POINTER(i), ctypes.c_char_p)
        self.delete = fn("glDeleteShader", None, u)

    @classmethod
    def current(cls) -> _StageCompiler | None:
        """The compiler for the context current on this thread, or None where raw GL is unavailable."""
        from ..context import egl_library

        for api, library, current, getproc in (
            ("egl", egl_library(), "eglGetCurrentContext", "eglGetProcAddress"),
            ("glx", "libGL.so.1", "glXGetCurrentContext", "glXGetProcAddressARB"),
        ):
            try:
                lib = ctypes.CDLL(library)
                getattr(lib, current).restype = ctypes.c_void_p
                if not getattr(lib, current)():
                    continue
                if api not in cls._loaded:
                    proc = getattr(lib, getproc)
                    proc.restype, proc.argtypes = ctypes.c_void_p, [ctypes.c_char_p]
                    try:
                        cls._loaded[api] = cls(proc)
                    except OSError:
                        cls._loaded[api] = None
                return cls._loaded[api]
            except (OSError, AttributeError):
                continue
        return None

    def check(self, kind: int, text: str) -> str | None:
        """The info log if ``text`` fails to compile as a ``kind`` stage, else None."""
        shader = self.create(kind)
        if not shader:
            return None  # cannot check: let the real compile report
        try:
            self.source(shader, 1, (ctypes.c_char_p * 1)(text.encode()), None)
            self.compile(shader)
            status, length = ctypes.c_int(0), ctypes.c_int(0)
            self.get(shader, _GL_COMPILE_STATUS, ctypes.byref(status))
            if status.value:
                return None
            self.get(shader, _GL_INFO_LOG_LENGTH, ctypes.byref(length))
            buffer = ctypes.create_string_buffer(max(length.value, 1))
            self.log(shader, len(buffer), None, buffer)
            return buffer.value.decode(errors="replace") or "compile failed (no log)"
        finally:
            self.delete(shader)


def _identifier_lines(source: ShaderSource, names) -> list[tuple[str, int]]:
    """Where ``names`` first occur in ``source``'s files, as (file, line), following its #line."""
    found = []
    file_id, line = 0, 0
    pattern = re.compile(r"\b(" + "|".join(re.escape(n) for n in names) + r")\b") if names else None
    for text in source.text.splitlines():
        if text.startswith("#line "):
            _, number, fid = text.split()
            file_id, line = source_line(int(fid), int(number))
            continue
        if line and pattern is not None and pattern.search(text.split("//")[0]):
            found.append((source.files[file_id], line))
            break
        if line:
            line += 1
    return found


def _link_errors(lines: str, vert: ShaderSource, frag: ShaderSource) -> list[tuple[str, int, str]]:
    """Linker messages name no line; point each at the first use of the identifier it quotes."""
    errors = []
    for line in lines.splitlines():
        line = line.strip()
        if not line:
            continue
        names = re.findall(r"[`'\"]([A-Za-z_]\w*)'", line)
        where = []
        for source in (frag, vert):
            where = _identifier_lines(source, names)
            if where:
                break
        path, number = where[0] if where else (frag.path, 0)
        errors.append((path, number, "link: " + line))
    return errors


def _once(errors) -> list[tuple[str, int, str]]:
    """Each error once: a file both stages include reports the same error in each."""
    seen, out = set(), []
    for error in errors:
        if error not in seen:
            seen.add(error)
            out.append(error)
    return out


def compile_program(ctx, vert: ShaderSource, frag: ShaderSource):
    """Compile and link; a failure raises :class:`ShaderError` with errors mapped to files.

    Compile errors give the file and line of the edited file (through includes and the
    injected defines); link errors point at the first line using the identifier they name.
    A failed compile leaves no GL object behind.
    """
    checker = _StageCompiler.current()
    if checker is not None:
        errors, logs = [], []
        for name, kind, source in (
            ("vertex_shader", _GL_VERTEX_SHADER, vert),
            ("fragment_shader", _GL_FRAGMENT_SHADER, frag),
        ):
            log = checker.check(kind, source.text)
            if log is not None:
                logs.append(f"{name}\n{'=' * len(name)}\n{log}")
                errors += source.map_log(log) or [(source.path, 0, log.strip())]
        if errors:
            raise ShaderError("compile", _once(errors), "GLSL Compiler failed\n\n" + "\n".join(logs))
    try:
        return ctx.program(vertex_shader=vert.text, fragment_shader=frag.text)
    except Exception as exc:  # moderngl.Error: compile or link failure
        message = str(exc)
        sections = _split_moderngl_log(message)
        errors: list[tuple[str, int, str]] = []
        for section, source in (("vertex_shader", vert), ("fragment_shader", frag)):
            if section in sections:
                errors += source.map_log(sections[section])
        if "Program" in sections:
            errors += _link_errors(sections["Program"], vert, frag)
        stage = "link" if "Linker" in message else "compile"
        raise ShaderError(stage, _once(errors), message) from None
