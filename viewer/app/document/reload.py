"""Shader hot reload for the viewer: watch, recompile, swap in, or keep the last good program.

The variants in use (the feature sets drawn in the latest frame) are recompiled when any
of their files changes, includes too. On success the new program replaces the old one,
whose VAOs and GL program are released at once (so hundreds of edits leave the GL
object count flat). On failure the old program keeps drawing and the errors, already
mapped to ``FILE:LINE`` of the edited file, go to the panel and to stderr.

A variant that has never compiled (the user changed a control while the shader was
broken) falls back to the uber shader's last good program, which draws any feature
set through its uniforms.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass

from ...errors import ShaderError
from ...features import Features
from ...renderer.programs import SHADER_SUFFIXES
from .watch import FileWatcher


def _key(features: Features) -> tuple:
    return tuple(features.defines().items())


@dataclass
class ReloadEvent:
    """One reload attempt, for the panel and the latency benchmark."""

    at: float  # time.perf_counter() when the attempt finished
    files: list[str]
    seconds: float  # re-read + compile + link
    swapped: int  # programs replaced
    errors: list[tuple[str, int, str]]


class ShaderReloader:
    def __init__(self, renderer, log=None):
        self.renderer = renderer
        self.cache = renderer.programs
        self.shader_dir = os.path.abspath(self.cache.shader_dir)
        self.log = log if log is not None else sys.stderr
        self.watcher = FileWatcher()
        self.errors: list[tuple[str, int, str]] = []  # of the variants in use; [] when all compile
        self.generation = 0  # bumps whenever a new program is swapped in
        self.file_version = 0  # bumps whenever a watched file changes
        self.history: list[ReloadEvent] = []  # the latest attempts (at most 50)
        self.attempts = 0  # reload attempts so far
        self.in_use: dict[tuple, Features] = {}
        self._failed: dict[tuple, int] = {}  # variant -> file_version at which it failed
        self._uber: Features | None = None
        self._fallback_stale = False
        self.on_reload = None  # on_reload(ReloadEvent) after every attempt, failed ones too

    # -- choosing what to draw with ------------------------------------------------

    def warm_fallback(self, uber: Features) -> None:
        """Compile the uber shader now, so a broken edit can fall back to it later."""
        self._uber = uber
        try:
            self.cache.get(uber)
        except ShaderError:
            pass  # the shaders are broken already; resolve() reports it

    def resolve(self, requested: Features, uber_equivalent: Features | None = None) -> Features | None:
        """The features to draw ``requested`` with: itself if its program compiles (or is
        cached), else the uber shader's last good program, else None (nothing compiles)."""
        key = _key(requested)
        if self.cache.cached(requested) is not None:
            return requested
        if self._failed.get(key) != self.file_version:
            try:
                self.cache.get(requested)
                self._failed.pop(key, None)
                if not any(k in self._failed for k in self.in_use):
                    self.errors = []
                return requested
            except ShaderError as exc:
                self._failed[key] = self.file_version
                self._report(exc)
        if uber_equivalent is not None and self.cache.cached(uber_equivalent) is not None:
            return uber_equivalent
        return None

    def set_in_use(self, variants) -> None:
        """The variants the latest frame asked for (hot reload recompiles exactly these)."""
        self.in_use = {_key(f): f for f in variants}
        self.cache.pin("in use", [*self.in_use.values(), *([self._uber] if self._uber is not None else [])])

    # -- watching -----------------------------------------------------------------

    def _wanted_files(self) -> dict[str, str | None]:
        wanted: dict[str, str | None] = {}
        try:
            for name in os.listdir(self.shader_dir):
                if name.endswith(SHADER_SUFFIXES):
                    wanted[os.path.join(self.shader_dir, name)] = None
        except OSError:
            pass
        for features in list(self.in_use.values()) + ([self._uber] if self._uber else []):
            sources = self.cache.sources_of(features)
            if sources is None:
                continue
            for source in sources:
                for path in source.files:
                    wanted[path] = source.contents.get(path)  # the text it was compiled from
        return wanted

    def poll(self) -> bool:
        """Check the files; reload if one changed. True when a new program was swapped in.

        The uber fallback is recompiled on the poll after a reload, not before the first
        frame with the edit: it is not drawn, so it need not delay that frame.
        """
        wanted = self._wanted_files()
        for path in self.watcher.paths - set(wanted):
            self.watcher.unwatch(path)
        for path, content in wanted.items():
            self.watcher.watch(path, content)
        changed = self.watcher.poll()
        if changed:
            return self.reload(changed)
        if self._fallback_stale:
            self._refresh_fallback()
        return False

    def _refresh_fallback(self) -> None:
        self._fallback_stale = False
        if self._uber is None or _key(self._uber) in self.in_use:
            return
        try:
            self.cache.refresh(self._uber)
            self._failed.pop(_key(self._uber), None)
        except ShaderError:
            self._failed[_key(self._uber)] = self.file_version  # keeps its last good program
        self.renderer.retain_programs(list(self.in_use.values()) + [self._uber])

    # -- reloading ----------------------------------------------------------------

    def reload(self, changed=()) -> bool:
        """Recompile the variants in use (and the uber fallback) from the files on disk."""
        self.file_version += 1
        self.attempts += 1
        start = time.perf_counter()
        variants = list(self.in_use.values())
        self.cache.rescan()
        before = {_key(f): self.cache.cached(f) for f in variants}
        errors: list[tuple[str, int, str]] = []
        for features in variants:
            try:
                self.cache.refresh(features)
                self._failed.pop(_key(features), None)
            except ShaderError as exc:
                self._failed[_key(features)] = self.file_version
                if _key(features) in self.in_use:  # the fallback's own errors stay quiet
                    errors += [e for e in exc.errors if e not in errors] or [(exc.stage, 0, str(exc))]
        swapped = sum(1 for f in variants if self.cache.cached(f) is not before[_key(f)])
        # Other variants read old files: forget them (they recompile when next asked for),
        # and release every program no kept variant uses, with its VAOs. The uber fallback
        # keeps its last good program until _refresh_fallback.
        self.renderer.retain_programs(variants + ([self._uber] if self._uber is not None else []))
        self._fallback_stale = self._uber is not None
        seconds = time.perf_counter() - start
        self.errors = errors
        if errors:
            self._print(errors)
        if swapped:
            self.generation += 1
        event = ReloadEvent(time.perf_counter(), [os.path.basename(p) for p in changed], seconds, swapped, errors)
        self.history.append(event)
        del self.history[:-50]
        if self.on_reload is not None:
            self.on_reload(event)
        return swapped > 0

    def _report(self, exc: ShaderError) -> None:
        new = [e for e in exc.errors if e not in self.errors] or [(exc.stage, 0, str(exc))]
        self.errors = self.errors + new
        self._print(new)

    def _print(self, errors) -> None:
        for path, line, message in errors:
            print(f"{path}:{line}: {message}", file=self.log)
        try:
            self.log.flush()
        except (AttributeError, OSError):
            pass
