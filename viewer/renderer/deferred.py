"""Deferred shading: the surfaces into a G-buffer, then one full-screen lighting pass.

Both passes are compiled for the frame's features (the scene union): the lighting pass
shades every covered pixel of every object in one draw, reading each pixel's material and
shading frame from the Materials block by its slot, so it cannot drop a lobe per object
without a pass per variant. A pixel of an object with k_s = 0 gets a lobe times zero: the
same image (docs/specialisation.md).
"""

from __future__ import annotations

from ..features import Features
from ..scene import Scene
from .gl_helpers import FullscreenPass, float_texture, release_framebuffers
from .programs import MATERIALS_BINDING
from .uniforms import DEFERRED_MAX_OBJECTS, materials_dtype


class DeferredShading:
    """The G-buffers (one per target and size) and full-screen passes of deferred shading."""

    def __init__(self, ctx):
        self.ctx = ctx
        self.max_block_bytes = int(ctx.info.get("GL_MAX_UNIFORM_BLOCK_SIZE", 16384))  # 16384: GL's minimum
        self._gbuffers: dict[tuple, tuple] = {}
        self._fullscreen: dict[int, object] = {}

    def deferrable(self, policy, programs, scene: Scene, features: Features, size: tuple[int, int]) -> bool:
        """See :meth:`viewer.renderer.draw.Renderer.deferrable`."""
        deferred = policy.deferred
        if (
            not deferred
            or programs.changed_in(features)
            or features.uber
            or features.shading != "fragment"
            or features.material_inputs
            or len(scene.drawables()) > DEFERRED_MAX_OBJECTS
            or materials_dtype(features.point_lights).itemsize > self.max_block_bytes
        ):
            return False
        lights = features.point_lights + features.directional_lights
        if deferred != "auto":
            return lights > 0
        faces = sum(mesh.face_count for _, mesh, _ in scene.drawables())
        return policy.deferred_pays(lights, faces / float(size[0] * size[1]))

    def gbuffer(self, target, size):
        """(framebuffer, position texture, normal texture) for ``target``, made once: two
        float32 RGBA textures of ``size`` and the target's own depth buffer."""
        key = (id(target), tuple(size))
        hit = self._gbuffers.get(key)
        if hit is None:
            ctx = self.ctx
            position_map, normal_map = float_texture(ctx, size), float_texture(ctx, size)
            fbo = ctx.framebuffer([position_map, normal_map], target.depth_attachment)
            hit = self._gbuffers[key] = (fbo, position_map, normal_map, target)
        return hit[:3]

    def light(self, lighting, target, ubo, plan, position_map, normal_map) -> None:
        """The full-screen pass of program ``lighting`` into ``target`` over the G-buffer's maps."""
        ctx = self.ctx
        target.use()
        # The full-screen triangle lies at depth 1: the test "1 > stored depth" passes exactly
        # on covered pixels, and llvmpipe skips whole background blocks before shading. The
        # G-buffer's colours are therefore never cleared: only covered texels are read.
        ctx.enable_only(ctx.DEPTH_TEST)
        ctx.depth_func = ">"
        ctx.depth_mask = False
        position_map.use(0)
        normal_map.use(1)
        ubo.bind_to_uniform_block(MATERIALS_BINDING, offset=plan.materials_offset, size=plan.materials_bytes)
        full_screen = self._fullscreen.get(id(lighting))
        if full_screen is None:
            full_screen = self._fullscreen[id(lighting)] = FullscreenPass(self.ctx, lighting)
        full_screen.render()
        ctx.depth_func = "<"
        ctx.depth_mask = True

    def forget_program(self, program) -> None:
        """Release the full-screen pass made for ``program`` (a released program's id may be reused)."""
        full_screen = self._fullscreen.pop(id(program), None)
        if full_screen is not None:
            full_screen.release()

    def release(self) -> None:
        for fbo, position_map, normal_map, _ in self._gbuffers.values():
            release_framebuffers(self.ctx, [fbo], attachments=False)  # the depth buffer is the target's
            position_map.release()
            normal_map.release()
        self._gbuffers.clear()
        for full_screen in self._fullscreen.values():
            full_screen.release()
        self._fullscreen.clear()
