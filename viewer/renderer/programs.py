"""The program table and the cache of compiled programs.

Every program the renderer draws with is named in :data:`PROGRAMS`; its sources are
built by :func:`program_sources` from the scene's feature defines, so what
``python -m viewer shaders`` prints is exactly what :class:`ProgramCache` compiles.
"""

from __future__ import annotations

import os
from collections import OrderedDict

from .. import resources
from ..features import Features
from ..io.textures import MAP_NAMES
from .coverage import PLAIN_VERTEX_STAGES, vertex_stage_digest
from .glsl import ShaderSource, compile_program
from .uniforms import capacity_defines
from .user_uniforms import reflect

SHADER_SUFFIXES = (".vert", ".frag", ".glsl", ".geom", ".tesc", ".tese", ".comp", ".inc")

FRAME_BINDING = 0
OBJECT_BINDING = 1
MATERIALS_BINDING = 2
# Texture units of the material maps (shaders/material.glsl), in features.maps order: the
# maps a scene uses take the first units after the G-buffer's two.
MAP_UNITS = (2, 3, 4)
# name -> (vertex stage, fragment stage, defines added to the features' own in both stages)
PROGRAMS = {
    "mesh": ("mesh.vert", "mesh.frag", {}),
    "flat": ("flat.vert", "flat.frag", {}),
    "gbuffer": ("mesh.vert", "mesh.frag", {"DEFERRED_GBUFFER": "1"}),
    "deferred": ("fullscreen.vert", "deferred.frag", {"FULLSCREEN_DEPTH": "1.0", **capacity_defines()}),
}


def program_sources(
    features: Features, name: str = "mesh", shader_dir: str | None = None
) -> tuple[ShaderSource, ShaderSource]:
    """(vertex, fragment) :class:`ShaderSource` of program ``name`` (:data:`PROGRAMS`) for
    ``features``: the features' defines, plus the program's own."""
    vert_name, frag_name, extra = PROGRAMS[name]
    defines = {**features.defines(), **extra}
    shipped = resources.shader_dir()
    d = shader_dir or shipped
    if os.path.realpath(d) == os.path.realpath(shipped):
        return (
            ShaderSource(os.path.join(d, vert_name), defines, [d]),
            ShaderSource(os.path.join(d, frag_name), defines, [d]),
        )
    # A --shader-dir holds only the files it changes: each file (stages and includes) is the
    # folder's where it has one, else the shipped one.
    return tuple(
        ShaderSource(overlaid_path(d, stage), defines, [d, shipped], overlay=True) for stage in (vert_name, frag_name)
    )


def overlaid_path(shader_dir: str, name: str) -> str:
    """``shader_dir``/``name`` where that file exists, else the shipped shader of that name."""
    own = os.path.join(shader_dir, name)
    return own if os.path.isfile(own) else os.path.join(resources.shader_dir(), name)


def changed_files(shader_dir: str | None) -> list[str]:
    """Names of the shader files in ``shader_dir`` whose text differs from the shipped file
    of that name (or that have no shipped namesake), sorted; [] for the shipped folder."""
    shipped = resources.shader_dir()
    if shader_dir is None or os.path.realpath(shader_dir) == os.path.realpath(shipped):
        return []
    changed = []
    try:
        names = sorted(os.listdir(shader_dir))
    except OSError:
        return []
    for name in names:
        if not name.endswith(SHADER_SUFFIXES):
            continue
        try:
            with open(os.path.join(shader_dir, name), "rb") as own, open(os.path.join(shipped, name), "rb") as stock:
                if own.read() == stock.read():
                    continue
        except OSError:
            pass
        changed.append(name)
    return changed


# Compiled programs a cache keeps at most; past it the least recently used one that is not
# pinned is released (with its VAOs: ``on_release``). The variants grow without end as a
# user goes through lights (1..9), term views, Phong / Blinn and Gouraud, and each costs the
# driver memory: 2.8 MiB on llvmpipe, 0.8 s to compile and first draw (30 ms when Mesa's disk
# cache has it; scripts/measure_program_memory.py). 32 holds every term view of a two-light
# scene under both specular and both shading models (24), the pre-warmed neighbours, the uber
# fallback and deferred shading's pair: a lesson's toggling compiles each variant once, in
# about 90 MiB at most.
MAX_PROGRAMS = 32


class ProgramCache:
    """Compiled programs, cached by (preprocessed sources, defines), at most ``capacity``
    of them (least recently used released first, :data:`MAX_PROGRAMS`).

    What must stay compiled is pinned (:meth:`pin`: the viewer's variants in use and the
    uber fallback, the pre-warmed ones) and never evicted; the programs of the frame being
    drawn are the most recently used, so they go last.

    ``get`` is cheap once a feature set has been seen (one dict lookup, no file reads);
    :meth:`invalidate` (hot reload) re-reads the files on the next ``get`` and
    recompiles only the sources whose text changed. ``name`` picks the program
    (:data:`PROGRAMS`): ``mesh`` (the lighting), ``flat`` (a constant colour, the
    benchmarks' floor), ``gbuffer`` and ``deferred`` (the two passes of deferred shading).
    """

    def __init__(self, ctx, shader_dir: str | None = None, capacity: int = MAX_PROGRAMS, on_release=None):
        self.ctx = ctx
        self.capacity = capacity
        self.on_release = on_release  # on_release(program) before an evicted program is released (its VAOs)
        self._recent: OrderedDict[int, tuple] = OrderedDict()  # id(program) -> text key, least recent first
        self._pins: dict[str, set[tuple]] = {}  # owner -> cache keys whose programs are never evicted
        self.evicted = 0  # programs released to stay within capacity
        self.shader_dir = shader_dir or resources.shader_dir()
        self._by_features: dict[tuple, object] = {}  # (Features, name) -> program: the per-frame path
        self._by_defines: dict[tuple, tuple] = {}
        self._by_text: dict[tuple[str, str], object] = {}
        self._plain: dict[int, bool] = {}  # id(program) -> its vertex stage is in PLAIN_VERTEX_STAGES
        self._user: dict[int, dict] = {}  # id(program) -> its user uniforms (viewer/renderer/user_uniforms.py)
        self._sources: dict[int, tuple] = {}  # id(program) -> (vertex, fragment) ShaderSource it was built from
        self.changed = changed_files(self.shader_dir)  # the folder's files that differ from the shipped ones
        self.generation = 0  # counts the times the files were read again (rescan) or variants dropped

    def sources(self, features: Features, name: str = "mesh") -> tuple[ShaderSource, ShaderSource]:
        return program_sources(features, name, self.shader_dir)

    @staticmethod
    def _key(features: Features, name: str) -> tuple:
        return (name,) + tuple(features.defines().items())

    def get(self, features: Features, name: str = "mesh"):
        program = self._by_features.get((features, name))
        if program is not None:
            self._recent.move_to_end(id(program))
            return program
        key = self._key(features, name)
        hit = self._by_defines.get(key)
        if hit is not None:
            self._by_features[(features, name)] = hit[0]
            self._recent.move_to_end(id(hit[0]))
            return hit[0]
        return self._load(key, features, name)

    def pin(self, owner: str, variants, name: str = "mesh") -> None:
        """Keep the programs of ``variants`` (Features of program ``name``) compiled while
        ``owner`` says so: each call replaces ``owner``'s pins; ``()`` lifts them."""
        self._pins[owner] = {self._key(f, name) for f in variants}

    def _load(self, key: tuple, features: Features, name: str = "mesh"):
        vert, frag = self.sources(features, name)
        text_key = (vert.text, frag.text)
        program = self._by_text.get(text_key)
        if program is None:
            program = compile_program(self.ctx, vert, frag)
            for block, binding in (
                ("Frame", FRAME_BINDING),
                ("Object", OBJECT_BINDING),
                ("Materials", MATERIALS_BINDING),
            ):
                if block in program:  # a block the compiler dropped is simply not bound
                    program[block].binding = binding
            for unit, sampler in enumerate(("g_position_map", "g_normal_map")):
                if sampler in program:
                    program[sampler].value = unit
            used_maps = [name for name in MAP_NAMES if name in features.maps]
            for unit, name in zip(MAP_UNITS, used_maps):
                if f"{name}_map" in program:
                    program[f"{name}_map"].value = unit
            self._by_text[text_key] = program
            self._plain[id(program)] = vertex_stage_digest(vert) in PLAIN_VERTEX_STAGES
            self._user[id(program)] = reflect(program, (vert, frag))
            self._sources[id(program)] = (vert, frag)
        self._recent[id(program)] = text_key
        self._recent.move_to_end(id(program))
        self._by_defines[key] = (program, vert, frag)
        self._by_features[(features, name)] = program
        self._evict(keep=program)
        return program

    def _evict(self, keep) -> None:
        """Release least recently used programs past ``capacity``, never a pinned one or ``keep``."""
        excess = len(self._by_text) - self.capacity
        if excess <= 0:
            return
        pinned = {key for keys in self._pins.values() for key in keys}
        held = {id(keep)} | {id(hit[0]) for key, hit in self._by_defines.items() if key in pinned}
        for victim in [i for i in self._recent if i not in held][:excess]:
            program = self._by_text[self._recent[victim]]
            for key in [k for k, hit in self._by_defines.items() if hit[0] is program]:
                del self._by_defines[key]
            for key in [k for k, p in self._by_features.items() if p is program]:
                del self._by_features[key]
            self._release(program, self.on_release)
            self.evicted += 1

    def _release(self, program, on_release=None) -> None:
        """Release one cached program (after ``on_release(program)``) and forget it."""
        if on_release is not None:
            on_release(program)
        del self._by_text[self._recent.pop(id(program))]
        program.release()
        self._plain.pop(id(program), None)
        self._user.pop(id(program), None)
        self._sources.pop(id(program), None)

    def transforms_plainly(self, program) -> bool:
        """Whether ``program``'s vertex stage is a shipped one, gl_Position = MVP (q, 1)
        (viewer/renderer/coverage.py filters only its frames)."""
        return self._plain.get(id(program), False)

    def user_uniforms(self, program) -> dict:
        """name -> :class:`~viewer.renderer.user_uniforms.Declared` of ``program``'s user uniforms."""
        return self._user.get(id(program), {})

    def cached(self, features: Features, name: str = "mesh"):
        """The program cached for ``features``, or None; never reads files or compiles."""
        hit = self._by_defines.get(self._key(features, name))
        return hit[0] if hit is not None else None

    def refresh(self, features: Features, name: str = "mesh"):
        """Re-read the files of variant ``features`` and recompile it if their text changed
        (hot reload). On failure :class:`ShaderError` propagates and the cached program,
        the last good one, stays in place."""
        return self._load(self._key(features, name), features, name)

    def sources_of(self, features: Features, name: str = "mesh"):
        """(vertex, fragment) :class:`ShaderSource` the cached ``features`` program was built from."""
        hit = self._by_defines.get(self._key(features, name))
        return (hit[1], hit[2]) if hit is not None else None

    def retain(self, keep, on_release=None) -> int:
        """Forget every variant but those in ``keep`` (any program name) and release the
        programs no kept variant uses (after calling ``on_release(program)``, e.g. to drop its
        VAOs first). Returns how many programs were released. Long hot-reload sessions stay
        flat in GL objects this way."""
        self.generation += 1
        keep_defines = {tuple(f.defines().items()) for f in keep}
        for key in [k for k in self._by_defines if k[1:] not in keep_defines]:
            del self._by_defines[key]
        used = {id(program) for program, _, _ in self._by_defines.values()}
        for key in [k for k, program in self._by_features.items() if id(program) not in used]:
            del self._by_features[key]
        released = 0
        for program in list(self._by_text.values()):
            if id(program) not in used:
                self._release(program, on_release)
                released += 1
        return released

    def watched_files(self) -> set[str]:
        """Every shader file (includes too) of the programs in use."""
        return {f for _, v, fr in self._by_defines.values() for f in v.files + fr.files}

    def program_sources(self, program) -> tuple:
        """The (vertex, fragment) :class:`ShaderSource` ``program`` was compiled from, or ()."""
        return self._sources.get(id(program), ())

    def changed_in(self, features: Features, name: str = "mesh", program=None) -> list[str]:
        """The folder's changed files (:func:`changed_files`) that program ``name`` of ``features``
        (or the compiled ``program``) reads, or that deferred shading's own passes read; [] with
        the shipped shaders."""
        if not self.changed:
            return []
        sources = (
            self.program_sources(program)
            if program is not None
            else self.sources_of(features, name) or self.sources(features, name)
        )
        used = {os.path.basename(f) for source in sources for f in source.files}
        used.update(PROGRAMS["deferred"][:2])
        return [f for f in self.changed if f in used]

    def rescan(self) -> None:
        """Read the folder's files again for :attr:`changed` (after an edit)."""
        self.generation += 1
        self.changed = changed_files(self.shader_dir)

    def invalidate(self) -> None:
        self._by_features.clear()
        self._by_defines.clear()
        self.rescan()

    def release(self) -> None:
        for program in self._by_text.values():
            program.release()
        self._by_text.clear()
        self._recent.clear()
        self._plain.clear()
        self._user.clear()
        self._sources.clear()
        self._by_defines.clear()
        self._by_features.clear()
