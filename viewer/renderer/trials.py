"""Measuring whether the covering pass pays, on this GL, for this mesh and frame size.

Under a policy whose ``filter_triangles`` is "measure" (the hardware one), the first exact
draws of a big mesh into a frame of a new size alternate between the whole mesh and the
covering triangles (viewer/renderer/coverage.py: the same pixels either way), each timed:
GPU time by a timer query (``ctx.query(time=True)``) on a hardware renderer, wall clock
around ``ctx.finish()`` on a CPU rasteriser, whose "GPU" time is the CPU's. The filtered
way costs its pass (CPU) plus its draw; it is switched on only where that is less than the
whole draw, so it pays even when the camera moves between exact frames. A resize measures
again (the key is the frame size). Under True / False nothing is timed.
"""

from __future__ import annotations

import time
import weakref

from ..mesh.analysis import COVERING_MAX_FRAME
from .coverage import drawn_triangles
from .policy import is_software_renderer

TRIAL_DRAWS = 2  # draws each way; the fastest of each counts (the first may compile the GL's state)
# Frames under this many pixels (the viewer's 1 x 1 warm-up draws) are drawn whole, untimed.
TRIAL_MIN_PIXELS = 64 * 64


class Trial:
    """The timed draws of one mesh into frames of one size, and the decision once made.
    It holds no reference to the mesh: a trial never keeps a replaced mesh's buffers alive."""

    __slots__ = ("faces", "size", "whole_s", "filtered_s", "pass_s", "pays")

    def __init__(self, faces: int, size):
        self.faces, self.size = faces, tuple(size)
        self.whole_s: list[float] = []
        self.filtered_s: list[float] = []  # the filtered draws (the GL's time only)
        self.pass_s: list[float] = []  # the covering passes run for them (CPU)
        self.pays: bool | None = None  # None: still measuring

    def next_way(self) -> bool:
        """Whether the next trial draw is the filtered one: whole first, then alternating."""
        return len(self.filtered_s) < len(self.whole_s)

    def record(self, filtered: bool, draw_s: float, pass_s: float | None) -> None:
        (self.filtered_s if filtered else self.whole_s).append(draw_s)
        if pass_s is not None:
            self.pass_s.append(pass_s)
        if len(self.whole_s) >= TRIAL_DRAWS and len(self.filtered_s) >= TRIAL_DRAWS:
            self.pays = self.filtered_cost_s < min(self.whole_s)

    @property
    def filtered_cost_s(self) -> float:
        """A filtered frame from a new camera: the fastest pass plus the fastest filtered draw."""
        return (min(self.pass_s) if self.pass_s else 0.0) + min(self.filtered_s)

    def summary(self) -> dict:
        return {
            "faces": self.faces,
            "size": list(self.size),
            "whole_ms": min(self.whole_s) * 1e3,
            "filtered_ms": min(self.filtered_s) * 1e3,
            "pass_ms": min(self.pass_s) * 1e3 if self.pass_s else None,
            "pays": self.pays,
        }


class FilterTrials:
    """Draws each object's triangles as the policy says, timing the trials of "measure"."""

    def __init__(self, ctx):
        self.ctx = ctx
        self.timer_queries = not is_software_renderer(ctx.info.get("GL_RENDERER", ""))
        self._query = None
        # GpuMesh -> {frame size: Trial}, weakly: a mesh the renderer drops or replaces (its
        # analysed upload swapped in, another scene loaded) takes its trials with it.
        self._trials: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()

    def draw(self, gpu, program, model_view_projection, size, front: str, cull: bool, policy, plain: bool) -> None:
        """Draw ``gpu``'s triangles with ``program`` into the bound framebuffer as ``policy`` says:
        the covering triangles (:func:`viewer.renderer.coverage.drawn_triangles`, where the pass
        applies and ``plain``: the program's vertex stage is a shipped one) or the whole mesh."""

        def triangles(filtered: bool):
            return drawn_triangles(
                self.ctx, gpu, program, model_view_projection, size, front, cull, policy, filtered and plain
            )

        mode = policy.filter_triangles
        if mode != "measure":
            _render(*triangles(bool(mode)))
            return
        samples = getattr(self.ctx.fbo, "samples", 0)
        if (
            not plain
            or policy.expected_frames == 1
            or size[0] * size[1] < TRIAL_MIN_PIXELS
            or not policy.may_filter(gpu.index_count // 3, samples, size, COVERING_MAX_FRAME)
        ):
            _render(*triangles(False))  # an edited vertex stage, one frame, or nothing to gain: whole
            return
        by_size = self._trials.get(gpu)
        if by_size is None:
            by_size = self._trials[gpu] = {}
        trial = by_size.get(tuple(size))
        if trial is None:
            trial = by_size[tuple(size)] = Trial(gpu.index_count // 3, size)
        if trial.pays is not None:
            _render(*triangles(trial.pays))
            return
        filtered = trial.next_way()
        passes = _passes(gpu)
        vao, count = triangles(filtered)
        pass_s = gpu.covering.last_pass_s if filtered and _passes(gpu) > passes else None
        trial.record(filtered, self._timed(vao, count), pass_s)

    def _timed(self, vao, count) -> float:
        """Seconds the GL took to draw: a timer query's, or the wall clock's around finish()."""
        if self.timer_queries:
            if self._query is None:
                self._query = self.ctx.query(time=True)
            with self._query:
                _render(vao, count)
            return self._query.elapsed / 1e9
        self.ctx.finish()
        start = time.perf_counter()
        _render(vao, count)
        self.ctx.finish()
        return time.perf_counter() - start

    def results(self) -> list[dict]:
        """The trials decided so far (for gpu_check and the docs)."""
        return [t.summary() for by_size in self._trials.values() for t in by_size.values() if t.pays is not None]

    def forget(self) -> None:
        self._trials.clear()

    def release(self) -> None:
        self._trials.clear()
        if self._query is not None:  # moderngl 5.13's Query has no public release
            release = getattr(self._query, "release", None) or getattr(self._query.mglo, "release", None)
            if release is not None:
                release()
            self._query = None


def _passes(gpu) -> int:
    return gpu.covering.passes if gpu.covering is not None else 0


def _render(vao, count) -> None:
    if count:
        vao.render(vertices=count)
