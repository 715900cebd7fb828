"""The renderer: a Scene into any framebuffer of a moderngl context, forward or deferred.

:class:`Renderer` takes a context and a target and never creates a window; the headless
form (an EGL context, arrays back) is :mod:`viewer.renderer.headless`.
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import replace

import numpy as np

from ..features import DEFAULT_SPECIALISE, Features, derive_features
from ..scene import Camera, Scene
from ..transforms import translation
from .deferred import DeferredShading
from .frame_plan import FramePlan, draw_plan, plan_frame
from .gpu_mesh import BackgroundAnalysis, GpuMesh
from .policy import RenderPolicy, choose_policy
from .programs import ProgramCache
from .trials import FilterTrials
from .user_uniforms import UniformValues, union
from .variants import VariantChooser

Y_FLIP = np.diag([1.0, -1.0, 1.0, 1.0])
WHITE_TEXEL = np.ones((1, 1, 4), dtype="f4")  # a part without a map the program samples: factor x 1


class Renderer:
    """Draws scenes into framebuffers of ``ctx``, each object with its specialised program.

    Per frame: one lookup of each part's compiled program (its own variant under
    ``specialise="object"``, :mod:`viewer.renderer.variants`), the matrices and the lights
    packed into one persistent std140 staging array (Frame block, then one Object block per
    object), one buffer write, and a draw per object (:mod:`viewer.renderer.frame_plan`). Back faces of closed meshes that lie wholly
    beyond the near plane are culled (``cull_closed_back_faces``): they are hidden by the
    mesh's own front faces, so the image is the same and the GL rasterises half the triangles.
    Of a big mesh dense in the frame only the triangles that can cover a sample are drawn
    (:mod:`viewer.renderer.coverage`): the same pixels again. What pays is ``policy``'s
    (:class:`~viewer.renderer.policy.RenderPolicy`); :meth:`using` draws under a variant.
    """

    def __init__(
        self,
        ctx,
        shader_dir: str | None = None,
        policy: RenderPolicy | str | None = None,
        specialise: str = DEFAULT_SPECIALISE,
    ):
        """``specialise``: "object" (each part drawn with its own variant) or "scene"
        (every part with the frame's features; :mod:`viewer.renderer.variants`)."""
        self.ctx = ctx
        # Every speed decision (viewer/renderer/policy.py): given, named, or chosen from the GL renderer.
        self.policy = policy if isinstance(policy, RenderPolicy) else choose_policy(ctx, policy)
        self.trials = FilterTrials(ctx)  # the covering pass's timed trials, under filter_triangles="measure"
        self.programs = ProgramCache(ctx, shader_dir, on_release=self.forget_program)
        self.variants = VariantChooser(self.programs, specialise)  # which program draws each part
        self.deferred = DeferredShading(ctx)
        # The values of the programs' user uniforms (the scene's [uniforms], built-ins); the
        # viewer makes it lenient and feeds u_time, u_frame and u_mouse.
        self.uniform_values = UniformValues(strict=True)
        self.declared_uniforms: dict = {}  # the user uniforms of the latest lighting frame (its programs' union)
        self.on_new_program = None  # on_new_program(program, declared): another set of lighting programs drawn
        self._unions: dict[tuple, tuple] = {}  # ids of declarations -> (them, their union)
        self._meshes: dict[int, GpuMesh] = {}
        self._textures: dict[int, tuple] = {}  # id(Texture) -> (GL texture, Texture)
        self._analyses: dict[int, BackgroundAnalysis] = {}
        self._ubo = None
        self._ubo_alignment = max(16, int(ctx.info.get("GL_UNIFORM_BUFFER_OFFSET_ALIGNMENT", 256)))
        self._staging = np.zeros(0, np.uint8)
        # Matrices cached by the values they are made of (scene vectors are tuples), so an
        # unchanged camera or object costs a dict lookup instead of a look-at or five products.
        self._models: dict[tuple, np.ndarray] = {}  # (GpuMesh, translate, rotate, scale) -> model @ T(centre)
        self._cameras: dict[tuple, tuple] = {}  # (camera values, aspect, flip_y) -> (view, projection)

    # -- resources ---------------------------------------------------------------

    def gpu_mesh(self, mesh, pixels: int | None = None, stepped: bool = False) -> GpuMesh:
        """The GpuMesh of ``mesh``, made on first sight for frames of ``pixels`` pixels (None:
        any; see :meth:`culling_pays`); ``stepped``: its buffers made empty, for
        :meth:`upload_step` to fill (a draw completes whatever is left first)."""
        entry = self._meshes.get(id(mesh))
        if entry is None or entry.mesh is not mesh:
            policy = self.policy
            reorder = policy.reorder_meshes and self.reorder_pays(mesh)
            analyse = policy.analyse_meshes is True or (
                policy.analyse_meshes == "auto" and (reorder or self.culling_pays(mesh, pixels))
            )
            if reorder and policy.background_analyses and policy.analysed_in_background(mesh.face_count):
                # Drawn at once as it is; the analysed upload replaces it when its thread is done.
                entry = GpuMesh(self.ctx, mesh, analyse=False, stepped=stepped)
                self._analyses[id(mesh)] = BackgroundAnalysis(mesh, reorder)
            else:
                entry = GpuMesh(self.ctx, mesh, reorder, analyse, stepped=stepped)
            self._meshes[id(mesh)] = entry
        elif not entry.analysed and id(mesh) in self._analyses:
            job = self._analyses[id(mesh)]
            if job.mesh is mesh and self._swappable(job):
                del self._analyses[id(mesh)]
                if job.result is not None:
                    if job.upload is None:
                        job.upload = GpuMesh(self.ctx, mesh, self.policy.reorder_meshes, analysis=job.result)
                    job.upload.upload()
                    entry.release()
                    self._models.clear()  # its keys hold the replaced GpuMesh
                    entry = self._meshes[id(mesh)] = job.upload
        if not stepped:
            entry.upload()  # the rest of a stepped upload: a draw never sees a partly filled buffer
        return entry

    def upload_step(self, meshes=(), max_bytes: int | None = None) -> float:
        """One step of the uploads in progress (the viewer calls it once a frame): about
        ``max_bytes`` (None: the policy's upload_step_bytes) of ``meshes``' buffers (made empty
        on first sight, in order), then of the analysed uploads that replace big meshes
        (``stepped_uploads``). The share of ``meshes``' bytes uploaded, 1.0 when all are complete."""
        budget, done, total = self.policy.upload_step_bytes if max_bytes is None else max_bytes, 0, 0
        for mesh in meshes:
            entry = self.gpu_mesh(mesh, stepped=True)
            budget -= entry.upload(budget) if budget > 0 else 0
            done, total = done + entry.uploaded_bytes, total + entry.total_bytes
        for job in list(self._analyses.values()) if self.policy.stepped_uploads else ():
            if budget > 0 and job.done.is_set() and job.result is not None:
                try:
                    if job.upload is None:
                        job.upload = GpuMesh(
                            self.ctx, job.mesh, self.policy.reorder_meshes, analysis=job.result, stepped=True
                        )
                    budget -= job.upload.upload(budget)
                except Exception:  # no room for a second copy: it stays drawn as it is (exact, slower)
                    job.release()
                    job.result = None
        return done / total if total else 1.0

    def uploads_pending(self) -> bool:
        """Whether :meth:`upload_step` has an analysed upload left to fill."""
        return any(
            job.done.is_set() and job.result is not None and not (job.upload and job.upload.complete)
            for job in self._analyses.values()
        )

    def analyses_ready(self) -> bool:
        """Whether a background analysis finished since the last draw (a redraw swaps it in;
        under ``stepped_uploads`` once upload_step has filled its buffers)."""
        return any(self._swappable(job) for job in self._analyses.values())

    def _swappable(self, job) -> bool:
        return job.done.is_set() and (
            not self.policy.stepped_uploads or job.result is None or (job.upload is not None and job.upload.complete)
        )

    def culling_pays(self, mesh, pixels: int | None) -> bool:
        """Whether a mesh kept in its own order is worth its closed-mesh test
        (:meth:`viewer.renderer.policy.RenderPolicy.culling_pays`)."""
        return self.policy.culling_pays(mesh.face_count, pixels)

    def reorder_pays(self, mesh) -> bool:
        """Whether ``mesh`` is uploaded in the coherent order, as the policy's
        ``analyse_meshes`` and ``expected_frames`` say (RenderPolicy.reorder_pays)."""
        return self.policy.reorder_pays(mesh.face_count)

    @contextmanager
    def using(self, policy: RenderPolicy | None = None, **changes):
        """Draw under ``policy`` (default: this one) with ``changes`` (RenderPolicy fields)
        for the ``with`` block, then under the policy before it (tests, benchmarks)."""
        before = self.policy
        self.use_policy(replace(policy or before, **changes))
        try:
            yield self.policy
        finally:
            self.use_policy(before)

    def use_policy(self, policy: RenderPolicy) -> None:
        """Draw under ``policy`` from now on; meshes already uploaded keep their analyses."""
        self.policy = policy

    def forget_meshes(self, keep=()) -> None:
        """Release GPU buffers of meshes not in ``keep`` (after loading another scene), and
        every texture (they are made again on first sight)."""
        keep_ids = {id(m) for m in keep}
        for key in [k for k in self._meshes if k not in keep_ids]:
            self._meshes.pop(key).release()
        for key in [k for k in self._analyses if k not in keep_ids]:
            self._analyses.pop(key).release()
        self._models.clear()
        self.trials.forget()
        self._release_textures()

    def gl_texture(self, texture):
        """The RGBA32F GL texture of a :class:`~viewer.io.textures.Texture` (None: one white
        texel), made once. shaders/texture.glsl reads it with texelFetch: no GL filtering."""
        key = id(texture)
        hit = self._textures.get(key)
        if hit is None or hit[1] is not texture:
            texels = WHITE_TEXEL if texture is None else texture.texels
            gl = self.ctx.texture((texels.shape[1], texels.shape[0]), 4, np.ascontiguousarray(texels, "f4"), dtype="f4")
            gl.filter = (self.ctx.NEAREST, self.ctx.NEAREST)
            hit = self._textures[key] = (gl, texture)
        return hit[0]

    def _release_textures(self) -> None:
        for gl, _ in self._textures.values():
            gl.release()
        self._textures.clear()

    def forget_program(self, program) -> None:
        """Release what was made for ``program`` (its VAOs, its full-screen pass) before it goes."""
        for entry in self._meshes.values():
            entry.forget_program(program)
        self.deferred.forget_program(program)

    def retain_programs(self, keep) -> int:
        """Keep only the variants in ``keep``; release other programs and their VAOs."""
        return self.programs.retain(keep, on_release=self.forget_program)

    def _upload(self, data: np.ndarray):
        nbytes = data.nbytes
        if self._ubo is None or self._ubo.size < nbytes:
            if self._ubo is not None:
                self._ubo.release()
            self._ubo = self.ctx.buffer(reserve=max(nbytes, 4096) * 2, dynamic=True)
        self._ubo.write(data)
        return self._ubo

    def _staging_bytes(self, count: int) -> np.ndarray:
        """The first ``count`` bytes of the persistent staging array, zeroed."""
        if self._staging.size < count:
            self._staging = np.zeros(max(count, 4096), np.uint8)
        data = self._staging[:count]
        data.fill(0)
        return data

    def _model(self, obj, gpu: GpuMesh) -> np.ndarray:
        """M T(centre), float64 (SceneObject.model_matrix reads translate, rotate and scale:
        the cache key)."""
        return _cached(
            self._models,
            (gpu, obj.translate, obj.rotate, obj.scale),
            lambda: obj.model_matrix() @ translation(gpu.center),
        )

    def _camera(self, camera: Camera, aspect: float, flip_y: bool) -> tuple[np.ndarray, np.ndarray]:
        """(view, projection), float64; the projection flipped in y when asked."""

        def make():
            projection = camera.projection_matrix(aspect)
            return camera.view_matrix(), (Y_FLIP @ projection if flip_y else projection)

        return _cached(self._cameras, (*vars(camera).values(), aspect, flip_y), make)  # every field: new ones too

    # -- drawing -----------------------------------------------------------------

    def prepare(
        self,
        scene: Scene,
        size: tuple[int, int],
        features: Features | None = None,
        camera: Camera | None = None,
        flip_y: bool = False,
        program: str = "mesh",
    ) -> FramePlan:
        """The CPU side of a frame (no GL calls but mesh uploads on first sight): each part's
        program (its own variant, :mod:`viewer.renderer.variants`), the lights, and per object
        its matrices and shading frame, packed as the std140 blocks (:func:`plan_frame`)."""
        return plan_frame(self, scene, size, features or derive_features(scene), camera, flip_y, program)

    def deferrable(self, scene: Scene, features: Features, size: tuple[int, int]) -> bool:
        """Whether this frame is shaded deferred: it gives the same image where the lighting
        is per fragment and specialised (not uber), the objects' materials and shading frames
        fit one block, and the shader files it reads are the shipped ones (a --shader-dir's
        changed files: ProgramCache.changed_in; an edited mesh.frag is drawn forward);
        under ``deferred = "auto"`` only where it pays (the policy's ``deferred_rules``, llvmpipe's):
        many lights, and triangles small enough that forward shading wastes lanes.
        Both passes are compiled for ``features`` (:mod:`viewer.renderer.deferred`)."""
        return self.deferred.deferrable(self.policy, self.programs, scene, features, size)

    def draw(
        self,
        scene: Scene,
        size: tuple[int, int],
        features: Features | None = None,
        camera: Camera | None = None,
        flip_y: bool = False,
        program: str = "mesh",
        target=None,
    ) -> None:
        """Draw ``scene`` into the bound framebuffer (viewport ``size``), depth-tested.

        ``features``: the frame's (default: the scene's, :func:`~viewer.features.derive_features`);
        under :attr:`specialise` "object" each part is drawn with them narrowed to its material.
        ``flip_y`` renders upside down so a readback's row 0 is the image's top row.
        ``program``: ``mesh`` (the lighting) or ``flat`` (constant k_d, the benchmarks' floor).
        ``target``: the bound framebuffer, cleared, single-sampled; given, a scene with many
        lights is shaded deferred (:meth:`deferrable`): its surfaces first go to a G-buffer
        (view-space position and slot, renormalised two-sided normal, as mesh.frag computes
        them), then one full-screen pass lights each covered pixel once. Forward shading runs
        the lighting for every fragment of every triangle llvmpipe touches, in 4x4 blocks,
        and small triangles leave most of a block's lanes wasted.
        """
        self.programs.begin_draw()  # the programs this draw gets are not evicted while it runs
        features = features or derive_features(scene)
        if target is not None and program == "mesh" and self.deferrable(scene, features, size):
            self._draw_deferred(scene, size, features, camera, flip_y, target)
            return
        plan = self.prepare(scene, size, features, camera, flip_y, program)
        self._set_user_uniforms(plan, scene, size, program != "flat")
        draw_plan(self, plan, size)

    @property
    def specialise(self) -> str:
        """ "object" (each part drawn with its own variant) or "scene" (every part with the frame's)."""
        return self.variants.specialise

    @specialise.setter
    def specialise(self, mode: str) -> None:
        self.variants.specialise = mode

    def _set_user_uniforms(self, plan: FramePlan, scene: Scene, size, lighting: bool) -> None:
        """Each program's user uniforms from the scene's [uniforms] and the built-ins
        (:class:`~viewer.renderer.user_uniforms.UniformValues`); nothing to do for the shipped ones.
        :attr:`declared_uniforms` is the union over the frame's programs (every object's variant);
        ``on_new_program(first program, that union)`` hears when it is another than the last."""
        programs = list(dict.fromkeys(plan.programs or [plan.program]))
        each = [(program, self.programs.user_uniforms(program)) for program in programs]
        declared = self._declared_union([d for _, d in each])
        if declared or scene.uniforms:
            self.uniform_values.apply_frame(each, declared, scene, size)
        if lighting and declared is not self.declared_uniforms:
            self.declared_uniforms = declared
            if self.on_new_program is not None:
                self.on_new_program(programs[0], declared)

    def _declared_union(self, declared_each: list[dict]) -> dict:
        """The union of the programs' declarations, the same dict while they are the same (one
        program: its own), so :meth:`_set_user_uniforms` tells only of a change."""
        if len(declared_each) == 1 or not any(declared_each):
            return declared_each[0] if declared_each else {}
        key = tuple(id(d) for d in declared_each)
        hit = self._unions.get(key)
        if hit is None or any(a is not b for a, b in zip(hit[0], declared_each)):
            if len(self._unions) > 64:
                self._unions.clear()
            hit = self._unions[key] = (declared_each, union(declared_each))
        return hit[1]

    def _draw_deferred(self, scene, size, features, camera, flip_y, target) -> None:
        plan = self.prepare(scene, size, features, camera, flip_y, "gbuffer")
        self._set_user_uniforms(plan, scene, size, True)
        gbuffer, position_map, normal_map = self.deferred.gbuffer(target, size)
        gbuffer.use()  # shares the target's depth buffer, which the caller cleared
        draw_plan(self, plan, size)
        lighting = self.programs.get(features, "deferred")
        self.deferred.light(lighting, target, self._ubo, plan, position_map, normal_map)

    def release(self) -> None:
        self.deferred.release()
        for entry in self._meshes.values():
            entry.release()
        self._meshes.clear()
        self._release_textures()
        for job in self._analyses.values():
            job.release()
        self._analyses.clear()
        self._models.clear()
        self._cameras.clear()
        self.trials.release()
        self.programs.release()
        if self._ubo is not None:
            self._ubo.release()
            self._ubo = None


def _cached(cache: dict, key: tuple, make):
    """cache[key], made on a miss; a key holding a list or array (unhashable) is not cached."""
    try:
        hit = cache.get(key)
    except TypeError:
        return make()
    if hit is None:
        if len(cache) > 4096:  # a camera flying about: keep memory bounded
            cache.clear()
        hit = cache[key] = make()
    return hit
