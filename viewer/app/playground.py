"""The shader writer's side of the viewer: the user uniforms' values between reloads, the
built-ins (``u_time``, ``u_frame``, ``u_mouse``), what a custom shader folder turns off,
and the notices about them. GL-free; the panel section is :mod:`viewer.app.ui.uniform_panel`.

Values live in ``scene.uniforms`` (so undo, redo, the title's ``*`` and save cover them);
after a relink a value whose declaration changed type, or went away, leaves the scene and
waits in a stash: it comes back if the declaration does, with its type.
"""

from __future__ import annotations

import os
import time

from ..renderer.user_uniforms import gl_value

FRAME_INTERVAL_S = 1.0 / 60.0  # u_time animates at most at this rate (no vsync under Xvfb)


def disabled_paths(renderer, program) -> list[tuple[str, str, str]]:
    """(what, why in a few words, why) of each fast path the renderer turns off for this program."""
    out = []
    changed = renderer.programs.changed_in(None, program=program)
    if changed and renderer.policy.deferred:
        out.append(
            (
                "deferred shading",
                f"{', '.join(changed)} edited",
                f"{', '.join(changed)} {'is' if len(changed) == 1 else 'are'} not the shipped file (the "
                "G-buffer pass and deferred.frag light with the shipped ones)",
            )
        )
    if renderer.policy.filter_triangles and not renderer.programs.transforms_plainly(program):
        sources = renderer.programs.program_sources(program)
        vertex_files = {os.path.basename(f) for f in sources[0].files} if sources else set()
        edited = ", ".join(f for f in renderer.programs.changed if f in vertex_files) or "mesh.vert"
        out.append(
            (
                "the covering filter",
                f"{edited} edited",
                f"the vertex stage ({edited}) is not a shipped one: it may move triangles the filter would drop",
            )
        )
    return out


class Playground:
    """A part of :class:`~viewer.app.app.App` (``app.playground``). Given the renderer (whose
    uniform values and new programs it takes over), the reloader (its history of swaps), the
    document (``scene.uniforms`` holds the values), the frame clock, ``message(text, level)``,
    the log and ``features()``: the features of the view drawn."""

    def __init__(self, renderer, reloader, document, clock, message, log, features):
        self.renderer, self.reloader, self.document, self.clock = renderer, reloader, document, clock
        self._message, self._log, self._features = message, log, features
        values = renderer.uniform_values
        values.strict = False  # a bad value is a notice, never a closed window
        values.notice = self._notice
        renderer.on_new_program = self.on_new_program
        self.started = time.perf_counter()
        self.mouse = (0.0, 0.0)  # u_mouse: the last drag position, view pixels from the top left
        self.declared: dict = {}  # of the program drawn last
        self.program = None  # that program (the frame's first)
        self._frame_program = None  # the frame's features' program, as refresh last saw it
        self._stash: dict = {}  # name -> (type, value) of values whose declaration went away
        self.notes: list[str] = []  # what a custom folder turns off, and why (the panel's)
        self.short_note: str | None = None  # the same, in a few words (the status bar's)
        self.custom = False  # the program drawn reads an edited file (the error view says so)
        self.reloaded_at: float | None = None  # perf_counter of the last reload that swapped a program
        self.control_latency_s: float | None = None  # that reload -> the frame showing its new controls
        self._seen_reload: float | None = None
        self._printed: set[str] = set()
        self._shape = None

    def _notice(self, text: str) -> None:
        print(text, file=self._log)
        self._message(text)

    @property
    def own_folder(self) -> bool:
        """The viewer draws with a --shader-dir (not the shipped folder)."""
        from .. import resources

        return os.path.realpath(self.renderer.programs.shader_dir) != os.path.realpath(resources.shader_dir())

    @property
    def animating(self) -> bool:
        """The program reads u_time: the view redraws on its own."""
        return "u_time" in self.declared

    def wants_frame(self) -> bool:
        return self.animating and time.perf_counter() - self.clock.last_draw_at >= FRAME_INTERVAL_S

    def key(self, drag_at: tuple[float, float] | None) -> tuple:
        """The built-ins now, as far as they change the picture (a part of the App's render
        signature, taken once a frame before the view is drawn). ``drag_at``: the cursor in
        view pixels while a drag is under way (u_mouse follows it), else None."""
        self.before_frame(drag_at)
        b = self.renderer.uniform_values.builtins
        return (
            b["u_time"] if self.animating else None,
            b["u_frame"] if "u_frame" in self.declared else None,
            b["u_mouse"] if "u_mouse" in self.declared else None,
        )

    def before_frame(self, drag_at: tuple[float, float] | None) -> None:
        history = self.reloader.history
        if history and history[-1].swapped and history[-1].at != self._seen_reload:
            self._seen_reload = self.reloaded_at = history[-1].at
        if drag_at is not None:
            self.mouse = tuple(float(x) for x in drag_at)
        self.renderer.uniform_values.builtins.update(
            u_time=time.perf_counter() - self.started, u_frame=self.clock.frames, u_mouse=self.mouse
        )

    def refresh(self) -> Playground:
        """Before the panel is laid out: a program compiled by this frame's reload is taken up
        now (its controls in this frame, not the next), though it is first drawn after."""
        renderer = self.renderer
        program = renderer.programs.cached(self._features())
        if program is not None and program is not self._frame_program:  # a new one: taken once
            self._frame_program = program
            if program is not self.program:
                renderer.declared_uniforms = renderer.programs.user_uniforms(program)
                self.on_new_program(program)  # the next draw adds the objects' own variants' (their union)
        return self

    def on_new_program(self, program, declared=None) -> None:
        """A draw with other programs than the last (a reload, another variant): carry the
        values over and say what it turns off. ``declared``: the user uniforms of the frame's
        programs (every object's variant; default ``program``'s own)."""
        renderer = self.renderer
        self.program = program
        if declared is None:
            declared = renderer.programs.user_uniforms(program)
        before, self.declared = self.declared, declared
        declared = self.declared
        if self.reloaded_at is not None:
            self.control_latency_s = time.perf_counter() - self.reloaded_at
            self.reloaded_at = None
        uniforms = self.document.scene.uniforms
        for name, old in before.items():  # only what the previous program declared: a file's others stay
            if name in uniforms and (name not in declared or declared[name].type != old.type):
                self._stash[name] = (old.type, uniforms.pop(name))
        for name, decl in declared.items():
            kept = self._stash.get(name)
            if kept is not None and kept[0] == decl.type and name not in uniforms:
                uniforms[name] = self._stash.pop(name)[1]
        self.custom = bool(renderer.programs.changed_in(None, program=program))
        paths = disabled_paths(renderer, program)
        self.notes = [f"{what} off: {why}" for what, _, why in paths]
        self.short_note = "; ".join(f"{what} off ({brief})" for what, brief, _ in paths) or None
        for note in self.notes:
            if note not in self._printed:
                self._printed.add(note)
                print(f"note: {note}", file=self._log)
        shape = (tuple((n, d.type, d.hints) for n, d in declared.items()), tuple(self.notes))
        if shape != self._shape:  # another variant of the same files (split view, prewarming) changes nothing
            self._shape = shape
            self.clock.dirty = True  # the panel shows the new controls on the next frame

    def set_value(self, name: str, value) -> bool:
        """A control's new value (as a scene file writes it) into the scene."""
        decl = self.declared.get(name)
        if decl is None:
            return False
        try:
            gl_value(decl, value)
        except ValueError as exc:
            self._message(f"{name} {exc}", "error")
            return False
        self.document.scene.uniforms[name] = value
        self.clock.dirty = True
        return True

    def value(self, name: str, view_size: tuple[int, int]):
        """The value the shader gets now (the scene's, else the built-in's, else the default;
        u_resolution: ``view_size``)."""
        from ..renderer.user_uniforms import as_written

        decl = self.declared[name]
        uniforms = self.document.scene.uniforms
        if name in uniforms:
            return uniforms[name]
        builtins = self.renderer.uniform_values.builtins
        if name in builtins:
            return builtins[name]
        if name == "u_resolution":
            return [float(x) for x in view_size]
        return as_written(decl, decl.default)

    def shader_files(self) -> list[str]:
        """The files of the program drawn last (the editor pane offers them, and opens the
        first): the user's first; among them the fragment stage, the vertex stage, then the
        includes in the order they are pulled in (an ejected copy opens on mesh.frag)."""
        programs = self.renderer.programs
        sources = programs.program_sources(self.program)
        if not sources:
            return []
        stages = [source.path for source in reversed(sources)]  # (vertex, fragment): the fragment first
        files = list(dict.fromkeys([*stages, *(f for source in sources for f in source.files)]))
        own = os.path.realpath(programs.shader_dir)
        return sorted(files, key=lambda f: os.path.dirname(os.path.realpath(f)) != own)  # stable
