"""Small GL chores written once: the full-screen triangle, float32 targets, safe release.

Used by the renderer, the headless renderer, the desktop app's view target and present
pass, and the benchmarks' supersampling.
"""

from __future__ import annotations

import os

import numpy as np

from .. import resources
from .glsl import ShaderSource

FULLSCREEN_VERTEX = "fullscreen.vert"


def fullscreen_vertex_source(depth: float = 0.0, shader_dir: str | None = None) -> str:
    """shaders/fullscreen.vert as compiled: one triangle over the viewport at NDC ``depth``,
    with ``out vec2 uv`` running over [0, 1] across the viewport."""
    d = shader_dir or resources.shader_dir()
    return ShaderSource(os.path.join(d, FULLSCREEN_VERTEX), {"FULLSCREEN_DEPTH": repr(float(depth))}, [d]).text


class FullscreenPass:
    """``program``'s fragment stage run once per pixel of the viewport (its vertex stage is
    shaders/fullscreen.vert): a vertex array with no buffers, drawn as 3 vertices."""

    def __init__(self, ctx, program):
        self.program = program
        self.vao = ctx.vertex_array(program, [])

    def render(self) -> None:
        self.vao.render(vertices=3)

    def release(self) -> None:
        self.vao.release()


def float_texture(ctx, size):
    """A float32 RGBA texture read texel by texel (nearest filtering)."""
    texture = ctx.texture(tuple(size), 4, dtype="f4")
    texture.filter = (ctx.NEAREST, ctx.NEAREST)
    return texture


class FloatTarget:
    """A float32 RGBA colour buffer (a texture when ``texture``) and a depth buffer of one size.

    With ``samples`` > 1, ``draw`` is multisampled and ``resolve`` (the colour buffer alone)
    receives the resolved picture; with one sample, ``resolve`` is None and ``draw`` holds it.
    """

    def __init__(self, ctx, size, samples: int = 1, texture: bool = False, depth: bool = True):
        self.ctx = ctx
        self.size = (int(size[0]), int(size[1]))
        self.samples = samples
        self.color = float_texture(ctx, self.size) if texture else ctx.renderbuffer(self.size, 4, dtype="f4")
        if samples > 1:
            multisampled = ctx.renderbuffer(self.size, 4, samples=samples, dtype="f4")
            depth_buffer = ctx.depth_renderbuffer(self.size, samples=samples) if depth else None
            self.draw = ctx.framebuffer([multisampled], depth_buffer)
            self.resolve = ctx.framebuffer([self.color])
        else:
            self.draw = ctx.framebuffer([self.color], ctx.depth_renderbuffer(self.size) if depth else None)
            self.resolve = None

    @property
    def result(self):
        """The framebuffer holding the finished single-sample picture."""
        return self.resolve if self.resolve is not None else self.draw

    def finish(self) -> None:
        """Resolve the multisampled picture (nothing to do with one sample)."""
        if self.resolve is not None:
            self.ctx.copy_framebuffer(self.resolve, self.draw)

    def read(self, out: np.ndarray | None = None) -> np.ndarray:
        """(H, W, 4) float32 of the finished picture, in the GL's row order (bottom row first)."""
        width, height = self.size
        if out is None:
            out = np.empty((height, width, 4), dtype="f4")
        self.result.read_into(out, components=4, dtype="f4")
        return out

    def release(self) -> None:
        release_framebuffers(self.ctx, [self.draw, self.resolve])


def release_framebuffers(ctx, framebuffers, attachments: bool = True) -> None:
    """Release ``framebuffers`` (None entries skipped) and, with ``attachments``, their colour
    and depth buffers. A bound one is unbound first: moderngl re-binds "the current
    framebuffer" after creating the next one, and binding a deleted name is
    GL_INVALID_OPERATION, which would fail that creation."""
    framebuffers = [fbo for fbo in framebuffers if fbo is not None]
    if any(ctx.fbo is fbo for fbo in framebuffers):
        (ctx.screen or ctx.detect_framebuffer(0)).use()
    for fbo in framebuffers:
        if attachments:
            for attachment in list(fbo.color_attachments) + [fbo.depth_attachment]:
                if attachment is not None:
                    attachment.release()
        fbo.release()
