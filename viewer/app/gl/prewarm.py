"""Warming shader variants beside hot reload: compile the variants one click away and
draw each once off screen while the user is idle, so switching to one does not wait.

Warming blocks the loop for the driver's first-draw compile (a fraction of a second on
llvmpipe: ``bench --study reload``, docs/viewer.md), so
it waits for a still user and for a pause in shader edits.
"""

from __future__ import annotations

import time

from ...errors import ShaderError
from ...features import derive_features
from .pieces import ViewTarget

PREWARM_AFTER_INPUT_S = 1.0
PREWARM_AFTER_RELOAD_S = 5.0


def likely_variants(scene, uber: bool):
    """The variants one click away: the other specular model, the other shading mode, the
    uber shader. Switching to one of them from the panel should not wait for a compile."""
    r = scene.render
    other_specular = "phong" if r.specular == "blinn" else "blinn"
    other_shading = "vertex" if r.shading == "fragment" else "fragment"
    return [
        derive_features(scene, specular=other_specular, uber=uber),
        derive_features(scene, shading=other_shading, uber=uber),
        derive_features(scene, uber=True),
    ]


class Prewarmer:
    def __init__(self, ctx, renderer, reloader):
        self.ctx, self.renderer, self.reloader = ctx, renderer, reloader
        self._target: ViewTarget | None = None
        self._warmed: dict = {}  # defines -> (features, program) drawn once off screen

    def may_run(self, last_input: float) -> bool:
        now = time.perf_counter()
        history = self.reloader.history
        last_reload = history[-1].at if history else 0.0
        return now - last_input > PREWARM_AFTER_INPUT_S and now - last_reload > PREWARM_AFTER_RELOAD_S

    def step(self, scene, camera, uber: bool, samples: int) -> bool:
        """Compile one likely next variant and draw it once into a 1x1 target of the view's
        formats, so the driver's own first-draw work (llvmpipe JIT-compiles a program at its
        first draw) is done before the user asks for it. True if it did work."""
        if self.reloader.errors:
            return False
        cache = self.renderer.programs
        # forget warm-ups of programs since replaced (hot reload) or released
        self._warmed = {k: (f, p) for k, (f, p) in self._warmed.items() if cache.cached(f) is p}
        variants = likely_variants(scene, uber)
        cache.pin("prewarm", variants)  # the cache keeps them while they are one click away
        for features in variants:
            key = tuple(features.defines().items())
            if key in self._warmed:
                continue
            try:
                program = cache.get(features)
            except ShaderError:
                continue
            if self._target is None or self._target.samples != samples:
                self.release()
                self._target = ViewTarget(self.ctx, (1, 1), samples)
            self._target.begin(scene.render.background)
            try:
                self.renderer.draw(scene, (1, 1), features, camera, flip_y=True)
            except Exception:  # a variant that cannot draw is simply not warmed
                pass
            self._target.finish()
            self._warmed[key] = (features, program)
            return True
        return False

    def release(self) -> None:
        if self._target is not None:
            self._target.release()
            self._target = None
