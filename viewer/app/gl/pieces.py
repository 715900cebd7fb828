"""The app's own GL pieces: the float view target, the present pass, lines, a GPU timer.

The 3D view is drawn by :class:`viewer.renderer.Renderer` into a float32 RGBA target
exactly as :class:`~viewer.renderer.HeadlessRenderer` draws (same formats, y flipped so
row 0 is the top), so a screenshot of the window is the headless render bit for bit.
The present pass then shows it on the window through the display transform of the PNGs
(exposure, tone map, sRGB: shaders/present.frag and tonemap.glsl).
"""

from __future__ import annotations

import os

import numpy as np

from ...renderer.gl_helpers import FloatTarget, FullscreenPass, fullscreen_vertex_source
from ...renderer.glsl import ShaderSource, stage_sources
from ...resources import shader_dir
from ...transforms import translation


class ViewTarget:
    """A float32 RGBA colour texture and a depth buffer of one size (MSAA: plus a resolve)."""

    def __init__(self, ctx, size: tuple[int, int], samples: int = 1):
        self.ctx = ctx
        self._target = FloatTarget(ctx, size, samples, texture=True)
        self.size, self.samples = self._target.size, samples
        self.color = self._target.color
        self.draw_fbo, self.resolve_fbo = self._target.draw, self._target.resolve

    def begin(self, background) -> None:
        self.draw_fbo.use()
        self.ctx.scissor = None
        self.draw_fbo.clear(background[0], background[1], background[2], 0.0, depth=1.0)

    def finish(self) -> None:
        self._target.finish()

    def read(self, out: np.ndarray | None = None) -> np.ndarray:
        """(H, W, 4) float32, row 0 = top (the picture was drawn y-flipped)."""
        return self._target.read(out)

    def release(self) -> None:
        self._target.release()


class Presenter:
    """Draws a picture texture over the whole bound framebuffer."""

    def __init__(self, ctx):
        self.ctx = ctx
        fragment = ShaderSource(os.path.join(shader_dir(), "present.frag"), {}, [shader_dir()])  # + tonemap.glsl
        self.program = ctx.program(vertex_shader=fullscreen_vertex_source(), fragment_shader=fragment.text)
        self.full_screen = FullscreenPass(ctx, self.program)
        self.heat = None  # RGBA8 texture of the error view, replaced per result

    def draw(self, texture, mode: int = 0, exposure_stops: float = 0.0, tonemap: str = "clamp") -> None:
        """``mode`` 0: linear radiance through the display transform (shaders/present.frag)."""
        from ...tonemap import TONEMAP_CODES

        self.ctx.disable(self.ctx.DEPTH_TEST | self.ctx.BLEND | self.ctx.CULL_FACE)
        texture.use(location=0)
        self.program["image"].value = 0
        self.program["mode"].value = mode
        self.program["exposure_stops"].value = exposure_stops
        self.program["tonemap_operator"].value = TONEMAP_CODES[tonemap]
        self.full_screen.render()

    def set_heat(self, rgba8: np.ndarray):
        """Upload the heat map (H, W, 4) uint8, row 0 = top; reuses the texture for one size."""
        height, width = rgba8.shape[:2]
        if self.heat is None or self.heat.size != (width, height):
            if self.heat is not None:
                self.heat.release()
            self.heat = self.ctx.texture((width, height), 4, dtype="f1")
            self.heat.filter = (self.ctx.NEAREST, self.ctx.NEAREST)
        # Texture row 0 is the bottom row in GL; the shader flips, so store top row first.
        self.heat.write(np.ascontiguousarray(rgba8).tobytes())
        return self.heat

    def release(self) -> None:
        for obj in (self.heat, self.full_screen, self.program):
            if obj is not None:
                obj.release()
        self.heat = None


class LineOverlay:
    """Coloured line segments (light markers, vectors, the split divider) in one buffer
    that is reused every frame: no per-frame GL allocation."""

    MAX_VERTICES = 8192
    FLOATS = 7  # x y z r g b a

    def __init__(self, ctx):
        self.ctx = ctx
        vert, frag = stage_sources(shader_dir(), "overlay")  # shaders/overlay.vert + .frag
        self.program = ctx.program(vertex_shader=vert.text, fragment_shader=frag.text)
        self.buffer = ctx.buffer(reserve=self.MAX_VERTICES * self.FLOATS * 4, dynamic=True)
        self.vao = ctx.vertex_array(self.program, [(self.buffer, "3f 4f", "in_position", "in_color")])

    def draw(self, vertices: np.ndarray, mvp: np.ndarray) -> None:
        """``vertices``: (N, 7) pairs of segment ends; ``mvp``: 4x4 (column vectors).

        The ends are drawn relative to their mean, with mvp T(mean) composed in float64 and
        rounded once, so segments far from the origin or seen through a telephoto projection
        land where the frame's own surfaces do (float32 would keep only |x| x 6e-8 of them)."""
        count = min(len(vertices), self.MAX_VERTICES) // 2 * 2
        if count == 0:
            return
        ends = np.asarray(vertices[:count, :3], dtype=np.float64)
        origin = ends.mean(axis=0)
        data = np.array(vertices[:count], dtype="f4")
        data[:, :3] = ends - origin
        self.buffer.write(data.tobytes())
        self.program["mvp"].write((np.asarray(mvp, dtype=np.float64) @ translation(origin)).astype("f4").T.tobytes())
        self.ctx.enable_only(self.ctx.BLEND)
        self.ctx.blend_func = self.ctx.SRC_ALPHA, self.ctx.ONE_MINUS_SRC_ALPHA
        self.vao.render(self.ctx.LINES, vertices=count)
        self.ctx.disable(self.ctx.BLEND)

    def release(self) -> None:
        for obj in (self.vao, self.buffer, self.program):
            obj.release()


class GpuTimer:
    """GPU time of a block of work from GL timer queries. While draws follow each other
    (a drag, continuous redraw) a query is read two draws late, so the read does not wait
    for the GPU (a ring of queries); once the view is still, :meth:`collect` reads the
    newest, so a viewer that draws on change and then idles shows its last draw's time."""

    RING = 3

    def __init__(self, ctx):
        self.queries = [ctx.query(time=True) for _ in range(self.RING)]
        self.used = [False] * self.RING
        self.index = 0
        self.last_ms: float | None = None
        self.unread = False  # the newest query's time is not in last_ms yet
        # What the caller says a timed block is (set before it), and that of last_ms's block.
        self.label = self.last_label = None
        self.labels = [None] * self.RING

    def __enter__(self):
        self.queries[self.index].__enter__()
        self.labels[self.index] = self.label
        return self

    def __exit__(self, *exc):
        self.queries[self.index].__exit__(None, None, None)
        self.used[self.index] = True
        latest = self.index
        self.index = (self.index + 1) % self.RING
        oldest = self.index  # the query written RING - 1 frames ago
        if self.used[oldest]:
            self.last_ms, self.last_label = self.queries[oldest].elapsed / 1e6, self.labels[oldest]
            self.unread = True
        elif self.last_ms is None:  # the first draws: wait for this one, so a figure shows at once
            self.last_ms, self.last_label = self.queries[latest].elapsed / 1e6, self.labels[latest]
        else:
            self.unread = True

    def collect(self) -> bool:
        """Read the newest query into last_ms (call it in a later frame: little or no wait).
        True if there was one to read."""
        if not self.unread:
            return False
        newest = (self.index - 1) % self.RING
        self.last_ms, self.last_label = self.queries[newest].elapsed / 1e6, self.labels[newest]
        self.unread = False
        return True

    def release(self) -> None:
        for q in self.queries:
            release = getattr(q, "release", None) or getattr(q.mglo, "release", None)
            if release is not None:  # moderngl 5.13's Query has no public release
                release()
        self.queries.clear()
