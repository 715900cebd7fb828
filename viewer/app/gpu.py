"""The app's own GL pieces: the float view target, the present pass, lines, a GPU timer.

The 3D view is drawn by :class:`viewer.renderer.Renderer` into a float32 RGBA target
exactly as :class:`~viewer.renderer.HeadlessRenderer` draws (same formats, y flipped so
row 0 is the top), so a screenshot of the window is the headless render bit for bit.
The present pass then shows it on the window: sRGB of clamp(L_e, 0, 1), as the PNG.
"""

from __future__ import annotations

import numpy as np

from ..resources import shader_dir
from ..shaders import program_sources

_FULLSCREEN_VERTEX = """
#version 330 core
out vec2 uv;
void main() {
    vec2 corner = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));  // one triangle over the screen
    uv = corner;
    gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);
}
"""

_PRESENT_FRAGMENT = """
#version 330 core
uniform sampler2D image;   // row 0 = top of the picture
uniform int mode;          // 0: linear radiance -> sRGB; 1: already 8-bit sRGB colours (heat map)
in vec2 uv;
out vec4 color;

// Same as viewer.imageio.srgb_encode: NaN -> 0, clamp to [0, 1], then the sRGB curve.
vec3 srgb_encode(vec3 c) {
    c = vec3(isnan(c.r) ? 0.0 : c.r, isnan(c.g) ? 0.0 : c.g, isnan(c.b) ? 0.0 : c.b);
    c = clamp(c, 0.0, 1.0);
    vec3 low = 12.92 * c;
    vec3 high = 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055;
    return vec3(c.r <= 0.0031308 ? low.r : high.r, c.g <= 0.0031308 ? low.g : high.g,
                c.b <= 0.0031308 ? low.b : high.b);
}

void main() {
    vec4 texel = texture(image, vec2(uv.x, 1.0 - uv.y));
    color = vec4(mode == 0 ? srgb_encode(texel.rgb) : texel.rgb, 1.0);
}
"""

class ViewTarget:
    """A float32 RGBA colour texture and a depth buffer of one size (MSAA: plus a resolve)."""

    def __init__(self, ctx, size: tuple[int, int], samples: int = 1):
        self.ctx = ctx
        self.size = (int(size[0]), int(size[1]))
        self.samples = samples
        self.color = ctx.texture(self.size, 4, dtype="f4")
        self.color.filter = (ctx.NEAREST, ctx.NEAREST)
        self._objects = [self.color]
        if samples > 1:
            color_ms = ctx.renderbuffer(self.size, 4, samples=samples, dtype="f4")
            depth = ctx.depth_renderbuffer(self.size, samples=samples)
            self.draw_fbo = ctx.framebuffer([color_ms], depth)
            self.resolve_fbo = ctx.framebuffer([self.color])
            self._objects += [color_ms, depth, self.draw_fbo, self.resolve_fbo]
        else:
            depth = ctx.depth_renderbuffer(self.size)
            self.draw_fbo = ctx.framebuffer([self.color], depth)
            self.resolve_fbo = None
            self._objects += [depth, self.draw_fbo]

    def begin(self, background) -> None:
        self.draw_fbo.use()
        self.ctx.scissor = None
        self.draw_fbo.clear(background[0], background[1], background[2], 0.0, depth=1.0)

    def finish(self) -> None:
        if self.resolve_fbo is not None:
            self.ctx.copy_framebuffer(self.resolve_fbo, self.draw_fbo)

    def read(self, out: np.ndarray | None = None) -> np.ndarray:
        """(H, W, 4) float32, row 0 = top (the picture was drawn y-flipped)."""
        width, height = self.size
        if out is None:
            out = np.empty((height, width, 4), dtype="f4")
        (self.resolve_fbo or self.draw_fbo).read_into(out, components=4, dtype="f4")
        return out

    def release(self) -> None:
        # Unbind first: moderngl re-binds "the current framebuffer" after creating the next
        # one, and binding a deleted name is GL_INVALID_OPERATION.
        if self.ctx.fbo is self.draw_fbo or self.ctx.fbo is self.resolve_fbo:
            self.ctx.screen.use()
        for obj in reversed(self._objects):
            obj.release()
        self._objects.clear()


class Presenter:
    """Draws a picture texture over the whole bound framebuffer."""

    def __init__(self, ctx):
        self.ctx = ctx
        self.program = ctx.program(vertex_shader=_FULLSCREEN_VERTEX, fragment_shader=_PRESENT_FRAGMENT)
        self.vao = ctx.vertex_array(self.program, [])
        self.heat = None  # RGBA8 texture of the error view, replaced per result

    def draw(self, texture, mode: int = 0) -> None:
        self.ctx.disable(self.ctx.DEPTH_TEST | self.ctx.BLEND | self.ctx.CULL_FACE)
        texture.use(location=0)
        self.program["image"].value = 0
        self.program["mode"].value = mode
        self.vao.render(self.ctx.TRIANGLES, vertices=3)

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
        for obj in (self.heat, self.vao, self.program):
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
        vert, frag = program_sources(shader_dir(), {}, "overlay")  # shaders/overlay.vert + .frag
        self.program = ctx.program(vertex_shader=vert.text, fragment_shader=frag.text)
        self.buffer = ctx.buffer(reserve=self.MAX_VERTICES * self.FLOATS * 4, dynamic=True)
        self.vao = ctx.vertex_array(self.program, [(self.buffer, "3f 4f", "in_position", "in_color")])

    def draw(self, vertices: np.ndarray, mvp: np.ndarray) -> None:
        """``vertices``: (N, 7) pairs of segment ends; ``mvp``: 4x4 (column vectors)."""
        count = min(len(vertices), self.MAX_VERTICES) // 2 * 2
        if count == 0:
            return
        self.buffer.write(np.ascontiguousarray(vertices[:count], dtype="f4").tobytes())
        self.program["mvp"].write(np.asarray(mvp, dtype="f4").T.tobytes())
        self.ctx.enable_only(self.ctx.BLEND)
        self.ctx.blend_func = self.ctx.SRC_ALPHA, self.ctx.ONE_MINUS_SRC_ALPHA
        self.vao.render(self.ctx.LINES, vertices=count)
        self.ctx.disable(self.ctx.BLEND)

    def release(self) -> None:
        for obj in (self.vao, self.buffer, self.program):
            obj.release()


class GpuTimer:
    """GPU time of a block of work from GL timer queries, read one frame late so the
    read does not wait for the GPU (a ring of queries)."""

    RING = 3

    def __init__(self, ctx):
        self.queries = [ctx.query(time=True) for _ in range(self.RING)]
        self.used = [False] * self.RING
        self.index = 0
        self.last_ms: float | None = None

    def __enter__(self):
        self.queries[self.index].__enter__()
        return self

    def __exit__(self, *exc):
        self.queries[self.index].__exit__(None, None, None)
        self.used[self.index] = True
        latest = self.index
        self.index = (self.index + 1) % self.RING
        oldest = self.index  # the query written RING - 1 frames ago
        if self.used[oldest]:
            self.last_ms = self.queries[oldest].elapsed / 1e6
        elif self.last_ms is None:  # the first draws: wait for this one, so a figure shows at once
            self.last_ms = self.queries[latest].elapsed / 1e6

    def release(self) -> None:
        for q in self.queries:
            release = getattr(q, "release", None) or getattr(q.mglo, "release", None)
            if release is not None:  # moderngl 5.13's Query has no public release
                release()
        self.queries.clear()
