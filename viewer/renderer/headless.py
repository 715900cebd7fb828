"""Rendering without a window: an EGL context, float32 targets, arrays back.

:class:`HeadlessRenderer` owns (or borrows) a moderngl context and returns the contract's
(H, W, 4) float32 frames; :func:`render` is the one-shot form.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import ViewerError
from ..features import DEFAULT_SPECIALISE, Features, check_specialise, derive_features
from ..inputs import as_scene
from ..scene import Camera
from .draw import Renderer
from .gl_helpers import FloatTarget
from .policy import RenderPolicy, choose_policy


class HeadlessRenderer:
    """A reusable EGL context with a float32 RGBA target.

    >>> with HeadlessRenderer(size=(256, 256)) as r:
    ...     img = r.render(scene)          # (H, W, 4) float32, row 0 = top
    """

    def __init__(
        self,
        size: tuple[int, int] | None = None,
        shader_dir: str | None = None,
        ctx=None,
        expected_frames: int | None = None,
        policy: RenderPolicy | str | None = None,
        driver: str | None = None,
        specialise: str = DEFAULT_SPECIALISE,
    ):
        """``policy``: the render policy, or its name ("auto", "software", "hardware"; default:
        $VIEWER_POLICY, else chosen from the GL renderer, :func:`viewer.renderer.policy.choose_policy`);
        ``expected_frames`` replaces its own (1: one frame, analyses of big meshes skipped);
        ``driver``: the headless OpenGL (auto | llvmpipe | softpipe, viewer/context.py);
        ``specialise``: "object" (each part drawn with its own variant) or "scene" (every part
        with the scene's union; :data:`viewer.features.SPECIALISE_MODES`)."""
        from ..context import create_headless_context

        check_specialise(specialise)  # before a context is made
        self.size = tuple(size) if size else None
        self._owns_ctx = ctx is None
        self.ctx = ctx or create_headless_context(driver)
        policy = policy if isinstance(policy, RenderPolicy) else choose_policy(self.ctx, policy)
        if expected_frames is not None:
            policy = replace(policy, expected_frames=expected_frames)
        self.renderer = Renderer(self.ctx, shader_dir, policy, specialise)
        self._targets: dict[tuple, FloatTarget] = {}
        self.max_samples = int(self.ctx.info.get("GL_MAX_SAMPLES", 1))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()

    def target(self, size: tuple[int, int], samples: int = 1):
        """(draw framebuffer, resolve framebuffer or None), created once per size and samples."""
        key = (tuple(size), samples)
        hit = self._targets.get(key)
        if hit is None:
            if samples > self.max_samples:
                raise ViewerError(
                    f"render.samples: {samples} MSAA samples requested, this OpenGL allows at most {self.max_samples}"
                )
            hit = self._targets[key] = FloatTarget(self.ctx, size, samples)
        return hit.draw, hit.resolve

    def render(
        self,
        scene,
        size=None,
        specular: str | None = None,
        shading: str | None = None,
        features: Features | None = None,
        camera: Camera | None = None,
        samples: int | None = None,
        out: np.ndarray | None = None,
        program: str = "mesh",
    ) -> np.ndarray:
        """Render ``scene`` and read it back: (H, W, 4) float32 linear L_e, alpha = coverage.

        ``scene``: a Scene, or anything :func:`viewer.inputs.as_scene` accepts (a scene or mesh
        path, a trimesh object, (vertices, faces) arrays: a framing camera and default lights).

        ``out``: a C-contiguous (H, W, 4) float32 array to read into (no allocation per frame).
        The frame is drawn upside down, so the GL's bottom-up readback lands with row 0 on top.
        """
        scene = as_scene(scene, size or self.size)
        size = tuple(size or self.size or scene.render.size)
        samples = samples or scene.render.samples
        features = features or derive_features(scene, specular=specular, shading=shading)
        draw, resolve = self.target(size, samples)
        draw.use()
        bg = scene.render.background
        draw.clear(bg[0], bg[1], bg[2], 0.0, depth=1.0)
        self.renderer.draw(
            scene, size, features, camera, flip_y=True, program=program, target=draw if samples == 1 else None
        )
        if resolve is not None:
            self.ctx.copy_framebuffer(resolve, draw)
            draw = resolve
        width, height = size
        if out is None:
            out = np.empty((height, width, 4), dtype="f4")
        draw.read_into(out, components=4, dtype="f4")
        return out

    def release(self) -> None:
        for target in self._targets.values():
            target.release()
        self._targets.clear()
        self.renderer.release()
        if self._owns_ctx:
            self.ctx.release()


def render(scene, size=None, **options) -> np.ndarray:
    """One-shot headless render (creates and releases a context) of a Scene or anything
    :func:`viewer.inputs.as_scene` accepts."""
    with HeadlessRenderer(size=size, expected_frames=1) as renderer:
        return renderer.render(scene, **options)
