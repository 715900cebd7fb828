"""Timed GPU frames: one sample, MSAA, or supersampling (k x k the size, box-filtered on the GPU).

Three times per variant, each the median over many frames after warm-up (the study takes
them in interleaved rounds, see :mod:`viewer.bench.accuracy.study`):

- ``gpu_ms``: the GPU's own time from a timer query (GL_TIME_ELAPSED) around clear + draw
  (+ MSAA resolve or downsampling pass);
- ``frame_ms``: wall-clock time of the same work followed by glFinish, so everything the
  driver does counts (on a software rasteriser such as llvmpipe, vertex processing and
  binning run inside the draw call, outside what its timer query measures);
- ``wall_ms``: the whole frame as a user gets it, readback into a NumPy array included
  (:meth:`viewer.renderer.HeadlessRenderer.render` for one sample and MSAA).
"""

from __future__ import annotations

import os
import time

import numpy as np

from ... import resources
from ...errors import ViewerError
from ...features import Features
from ...renderer import HeadlessRenderer
from ...renderer.gl_helpers import FloatTarget, FullscreenPass, fullscreen_vertex_source
from ...renderer.glsl import ShaderSource
from ...scene import Scene


class Unavailable(Exception):
    """This GL cannot render the variant (e.g. more MSAA samples than GL_MAX_SAMPLES)."""


class GpuBench:
    """An EGL context, a HeadlessRenderer on it, a timer query, and supersampling targets."""

    def __init__(self, ctx=None):
        self.headless = HeadlessRenderer(ctx=ctx)
        self.ctx = self.headless.ctx
        self.query = self.ctx.query(time=True)
        self._downsample = None
        self._supersample_targets: dict[tuple, tuple] = {}

    @property
    def max_samples(self) -> int:
        return self.headless.max_samples

    def renderer_name(self) -> str:
        info = self.ctx.info
        return f"{info.get('GL_RENDERER', '?')}; {info.get('GL_VERSION', '?')}"

    def frame(self, scene: Scene, size, features: Features, samples: int = 1, supersample: int = 1) -> GpuFrame:
        if samples > 1 and samples > self.max_samples:
            raise Unavailable(f"{samples}x MSAA: this OpenGL allows at most {self.max_samples} samples")
        return GpuFrame(self, scene, tuple(size), features, samples, supersample)

    def supersample_target(self, size, factor: int):
        """(the k x k size target, drawn into; the size's own, which the box filter writes)."""
        key = (tuple(size), factor)
        hit = self._supersample_targets.get(key)
        if hit is None:
            width, height = size
            hit = self._supersample_targets[key] = (
                FloatTarget(self.ctx, (width * factor, height * factor), texture=True),
                FloatTarget(self.ctx, size, depth=False),
            )
        return hit

    def downsample_program(self) -> FullscreenPass:
        if self._downsample is None:
            frag = ShaderSource(os.path.join(resources.shader_dir(), "downsample.frag"))
            program = self.ctx.program(vertex_shader=fullscreen_vertex_source(), fragment_shader=frag.text)
            self._downsample = FullscreenPass(self.ctx, program)
        return self._downsample

    def release(self) -> None:
        for big, out in self._supersample_targets.values():
            big.release()
            out.release()
        self._supersample_targets.clear()
        if self._downsample is not None:
            self._downsample.release()
            self._downsample.program.release()
        # moderngl's Query has no release(); its GL object goes with the context.
        self.headless.release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


class GpuFrame:
    """One variant's frame: :meth:`render` (no readback), :meth:`read`, :meth:`time_frames`."""

    def __init__(self, bench: GpuBench, scene, size, features, samples, supersample):
        self.bench, self.scene, self.size = bench, scene, size
        self.features, self.samples, self.supersample = features, samples, supersample
        self.ctx = bench.ctx
        try:
            if supersample > 1:
                big, out = bench.supersample_target(size, supersample)
                self.draw_fbo, self.big, self.out_fbo = big.draw, big.color, out.draw
            else:
                self.draw_fbo, self.out_fbo = bench.headless.target(size, samples)
        except ViewerError as exc:  # e.g. the driver refuses a sample count
            raise Unavailable(str(exc)) from None

    def render(self) -> None:
        """Clear, draw, then resolve (MSAA) or box-filter (supersampling); no readback."""
        ctx, (width, height) = self.ctx, self.size
        k = self.supersample
        bg = self.scene.render.background
        self.draw_fbo.use()
        self.draw_fbo.clear(bg[0], bg[1], bg[2], 0.0, depth=1.0)
        self.bench.headless.renderer.draw(self.scene, (width * k, height * k), self.features, flip_y=True)
        if k > 1:
            downsample = self.bench.downsample_program()
            self.out_fbo.use()
            ctx.viewport = (0, 0, width, height)
            ctx.disable(ctx.DEPTH_TEST)
            self.big.use(0)
            downsample.program["supersampled"].value = 0
            downsample.program["factor"].value = k
            downsample.render()
        elif self.out_fbo is not None:
            ctx.copy_framebuffer(self.out_fbo, self.draw_fbo)

    def read(self) -> np.ndarray:
        fbo = self.out_fbo if self.out_fbo is not None else self.draw_fbo
        width, height = self.size
        out = np.empty((height, width, 4), dtype="f4")
        fbo.read_into(out, components=4, dtype="f4")
        return out

    def whole_frame(self) -> np.ndarray:
        """The frame as a user gets it: rendered and read back."""
        if self.supersample > 1:
            self.render()
            return self.read()
        return self.bench.headless.render(self.scene, size=self.size, features=self.features, samples=self.samples)

    def warm_up(self, frames: int) -> None:
        """Compile (llvmpipe JITs on the first draw) and fill caches; a fresh timer query's first
        result can be garbage (2^32 ns), so the query is exercised here too."""
        query = self.bench.query
        for _ in range(frames):
            with query:
                self.render()
            _ = query.elapsed  # reading it waits for the frame

    def time_frames(self, frames: int) -> dict[str, list[float]]:
        """Seconds per frame, ``frames`` of each: gpu (timer query), frame (to glFinish), wall (readback)."""
        query = self.bench.query
        samples: dict[str, list[float]] = {"gpu": [], "frame": [], "wall": []}
        for _ in range(frames):
            with query:
                self.render()
            samples["gpu"].append(query.elapsed * 1e-9)
        for _ in range(frames):
            start = time.perf_counter()
            self.render()
            self.ctx.finish()
            samples["frame"].append(time.perf_counter() - start)
        for _ in range(frames):
            start = time.perf_counter()
            self.whole_frame()
            samples["wall"].append(time.perf_counter() - start)
        return samples
