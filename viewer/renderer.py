"""The OpenGL renderer: takes a context and a target, never creates a window.

:class:`Renderer` draws a :class:`~viewer.scene.Scene` into any framebuffer of
a moderngl context. :class:`HeadlessRenderer` owns an EGL context and a float32
RGBA target and returns the contract's (H, W, 4) arrays.
"""

from __future__ import annotations

import numpy as np

from . import resources
from .errors import ViewerError
from .features import SPECULAR_CODES, Features, derive_features
from .scene import MAX_LIGHTS, Camera, Scene
from .shaders import ShaderSource, compile_program, program_sources

FRAME_BINDING = 0
OBJECT_BINDING = 1
# std140 sizes in float32 words
FRAME_HEADER_WORDS = 16 + 4 + 4 + 4   # projection, ambient, eye_attenuation, switches
POINT_LIGHT_WORDS = 12
DIRECTIONAL_LIGHT_WORDS = 8
OBJECT_WORDS = 16 + 16 + 4 * 3        # model_view, normal_matrix, ka, kd, ks(+shininess)
Y_FLIP = np.diag([1.0, -1.0, 1.0, 1.0])


class ProgramCache:
    """Compiled mesh programs, cached by (preprocessed sources, defines).

    ``get`` is cheap once a feature set has been seen (no file reads);
    :meth:`invalidate` (hot reload) re-reads the files on the next ``get`` and
    recompiles only the sources whose text changed.
    """

    def __init__(self, ctx, shader_dir: str | None = None):
        self.ctx = ctx
        self.shader_dir = shader_dir or resources.shader_dir()
        self._by_defines: dict[tuple, tuple] = {}
        self._by_text: dict[tuple[str, str], object] = {}

    def sources(self, features: Features) -> tuple[ShaderSource, ShaderSource]:
        return program_sources(self.shader_dir, features.defines())

    def get(self, features: Features):
        key = tuple(features.defines().items())
        hit = self._by_defines.get(key)
        if hit is not None:
            return hit[0]
        return self._load(key, features)

    def _load(self, key: tuple, features: Features):
        vert, frag = self.sources(features)
        text_key = (vert.text, frag.text)
        program = self._by_text.get(text_key)
        if program is None:
            program = compile_program(self.ctx, vert, frag)
            for name, binding in (("Frame", FRAME_BINDING), ("Object", OBJECT_BINDING)):
                if name in program:  # a block the compiler dropped is simply not bound
                    program[name].binding = binding
            self._by_text[text_key] = program
        self._by_defines[key] = (program, vert, frag)
        return program

    def cached(self, features: Features):
        """The program cached for ``features``, or None; never reads files or compiles."""
        hit = self._by_defines.get(tuple(features.defines().items()))
        return hit[0] if hit is not None else None

    def refresh(self, features: Features):
        """Re-read the files of variant ``features`` and recompile it if their text changed
        (hot reload). On failure :class:`ShaderError` propagates and the cached program,
        the last good one, stays in place."""
        return self._load(tuple(features.defines().items()), features)

    def sources_of(self, features: Features):
        """(vertex, fragment) :class:`ShaderSource` the cached ``features`` program was built from."""
        hit = self._by_defines.get(tuple(features.defines().items()))
        return (hit[1], hit[2]) if hit is not None else None

    def retain(self, keep, on_release=None) -> int:
        """Forget every variant but those in ``keep`` and release the programs no kept variant
        uses (after calling ``on_release(program)``, e.g. to drop its VAOs first). Returns how
        many programs were released. Long hot-reload sessions stay flat in GL objects this way."""
        keep_keys = {tuple(f.defines().items()) for f in keep}
        for key in [k for k in self._by_defines if k not in keep_keys]:
            del self._by_defines[key]
        used = {id(program) for program, _, _ in self._by_defines.values()}
        released = 0
        for text_key, program in list(self._by_text.items()):
            if id(program) not in used:
                if on_release is not None:
                    on_release(program)
                program.release()
                del self._by_text[text_key]
                released += 1
        return released

    def watched_files(self) -> set[str]:
        """Every shader file (includes too) of the programs in use."""
        return {f for _, v, fr in self._by_defines.values() for f in v.files + fr.files}

    def invalidate(self) -> None:
        self._by_defines.clear()

    def release(self) -> None:
        for program in self._by_text.values():
            program.release()
        self._by_text.clear()
        self._by_defines.clear()


class GpuMesh:
    """Vertex and index buffers of one mesh; positions are stored relative to the mesh's
    centre (folded back into the model matrix in float64) so float32 keeps its precision
    for meshes far from the origin."""

    def __init__(self, ctx, mesh):
        self.mesh = mesh  # keeps id(mesh) valid for the cache
        self.center = (mesh.positions.min(axis=0) + mesh.positions.max(axis=0)) / 2.0
        interleaved = np.hstack([mesh.positions - self.center, mesh.normals]).astype("f4")
        self.vbo = ctx.buffer(interleaved.tobytes())
        self.ibo = ctx.buffer(mesh.indices.astype("u4").tobytes())
        self.index_count = mesh.indices.size
        self.vaos: dict[int, object] = {}

    def vao(self, ctx, program):
        vao = self.vaos.get(id(program))
        if vao is None:
            attributes = [name for name in ("in_position", "in_normal") if name in program]
            fmt = " ".join("3f" if name in attributes else "12x" for name in ("in_position", "in_normal"))
            vao = ctx.vertex_array(program, [(self.vbo, fmt, *attributes)], self.ibo)
            self.vaos[id(program)] = (vao, program)
            return vao
        return vao[0]

    def forget_program(self, program) -> None:
        entry = self.vaos.pop(id(program), None)
        if entry:
            entry[0].release()

    def release(self) -> None:
        for vao, _ in self.vaos.values():
            vao.release()
        self.vaos.clear()
        self.vbo.release()
        self.ibo.release()


def _std140_frame(scene: Scene, features: Features, view: np.ndarray, projection: np.ndarray) -> np.ndarray:
    lights = scene.active_lights
    point = [light for light in lights if light.type == "point"]
    directional = [light for light in lights if light.type == "directional"]
    # The uber shader declares MAX_LIGHTS of each; a specialised one exactly the scene's counts.
    n_point = MAX_LIGHTS if features.uber else len(point)
    n_dir = MAX_LIGHTS if features.uber else len(directional)
    words = np.zeros(FRAME_HEADER_WORDS + POINT_LIGHT_WORDS * n_point + DIRECTIONAL_LIGHT_WORDS * n_dir, "f4")
    words[0:16] = projection.T.ravel()
    words[16:19] = scene.ambient
    words[20:23] = scene.eye_attenuation.polynomial()
    words[24:28].view(np.int32)[:] = (len(point), len(directional), SPECULAR_CODES[features.specular],
                                      int(features.shading == "vertex"))
    base = FRAME_HEADER_WORDS
    for i, light in enumerate(point):
        o = base + POINT_LIGHT_WORDS * i
        words[o:o + 3] = (view @ np.append(light.position, 1.0))[:3]
        words[o + 4:o + 7] = light.radiance
        words[o + 8:o + 11] = light.attenuation.polynomial()
    base += POINT_LIGHT_WORDS * n_point
    for i, light in enumerate(directional):
        o = base + DIRECTIONAL_LIGHT_WORDS * i
        d = np.asarray(light.direction, dtype=float)
        # A zero direction (the loader refuses it; code may build one) gives l = 0: no light.
        words[o:o + 3] = -(view[:3, :3] @ (d / max(np.linalg.norm(d), 1e-300)))
        words[o + 4:o + 7] = light.radiance
    return words


class Renderer:
    """Draws scenes into framebuffers of ``ctx`` with the scene-specialised program."""

    def __init__(self, ctx, shader_dir: str | None = None):
        self.ctx = ctx
        self.programs = ProgramCache(ctx, shader_dir)
        self._meshes: dict[int, GpuMesh] = {}
        self._ubo = None
        self._ubo_alignment = max(16, int(ctx.info.get("GL_UNIFORM_BUFFER_OFFSET_ALIGNMENT", 256)))

    # -- resources ---------------------------------------------------------------

    def gpu_mesh(self, mesh) -> GpuMesh:
        entry = self._meshes.get(id(mesh))
        if entry is None or entry.mesh is not mesh:
            entry = GpuMesh(self.ctx, mesh)
            self._meshes[id(mesh)] = entry
        return entry

    def forget_meshes(self, keep=()) -> None:
        """Release GPU buffers of meshes not in ``keep`` (after loading another scene)."""
        keep_ids = {id(m) for m in keep}
        for key in [k for k in self._meshes if k not in keep_ids]:
            self._meshes.pop(key).release()

    def forget_program(self, program) -> None:
        for entry in self._meshes.values():
            entry.forget_program(program)

    def retain_programs(self, keep) -> int:
        """Keep only the variants in ``keep``; release other programs and their VAOs."""
        return self.programs.retain(keep, on_release=self.forget_program)

    def _upload(self, words: np.ndarray):
        data = words.tobytes()
        if self._ubo is None or self._ubo.size < len(data):
            if self._ubo is not None:
                self._ubo.release()
            self._ubo = self.ctx.buffer(reserve=max(len(data), 4096) * 2, dynamic=True)
        self._ubo.write(data)
        return self._ubo

    # -- drawing -----------------------------------------------------------------

    def features(self, scene: Scene, specular=None, shading=None, uber=False) -> Features:
        return derive_features(scene, specular=specular, shading=shading, uber=uber)

    def draw(self, scene: Scene, size: tuple[int, int], features: Features | None = None,
             camera: Camera | None = None, flip_y: bool = False) -> None:
        """Draw ``scene`` into the bound framebuffer (viewport ``size``), depth-tested.

        ``flip_y`` renders upside down so a readback's row 0 is the image's top row.
        """
        features = features or derive_features(scene)
        program = self.programs.get(features)
        camera = camera or scene.camera
        width, height = size
        view = camera.view_matrix()
        projection = camera.projection_matrix(width / height)
        if flip_y:
            projection = Y_FLIP @ projection

        frame = _std140_frame(scene, features, view, projection)
        align_words = self._ubo_alignment // 4
        frame_words = -(-frame.size // align_words) * align_words
        object_stride = -(-OBJECT_WORDS // align_words) * align_words
        words = np.zeros(frame_words + object_stride * len(scene.objects), "f4")
        words[:frame.size] = frame
        meshes, mirrored = [], []
        for i, obj in enumerate(scene.objects):
            gpu = self.gpu_mesh(obj.geometry)
            model = obj.model_matrix() @ _translation(gpu.center)
            model_view = view @ model
            normal = np.linalg.inv(model_view[:3, :3]).T
            o = frame_words + object_stride * i
            words[o:o + 16] = model_view.T.ravel()
            nm = np.eye(4)
            nm[:3, :3] = normal
            words[o + 16:o + 32] = nm.T.ravel()
            m = obj.material
            words[o + 32:o + 35] = m.ka
            words[o + 36:o + 39] = m.kd
            words[o + 40:o + 43] = m.ks
            words[o + 43] = m.shininess
            meshes.append(gpu)
            mirrored.append(np.linalg.det(model_view[:3, :3]) < 0.0)
        ubo = self._upload(words)

        ctx = self.ctx
        ctx.viewport = (0, 0, width, height)
        ctx.enable_only(ctx.DEPTH_TEST)
        ubo.bind_to_uniform_block(FRAME_BINDING, offset=0, size=frame.size * 4)
        for i, gpu in enumerate(meshes):
            # Front faces are CCW on screen; a mirrored transform or the y flip reverses that.
            ctx.front_face = "cw" if (mirrored[i] != flip_y) else "ccw"
            ubo.bind_to_uniform_block(OBJECT_BINDING, offset=(frame_words + object_stride * i) * 4,
                                      size=OBJECT_WORDS * 4)
            gpu.vao(ctx, program).render()
        ctx.front_face = "ccw"

    def release(self) -> None:
        for entry in self._meshes.values():
            entry.release()
        self._meshes.clear()
        self.programs.release()
        if self._ubo is not None:
            self._ubo.release()
            self._ubo = None


def _translation(t) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = t
    return m


class HeadlessRenderer:
    """A reusable EGL context with a float32 RGBA target.

    >>> with HeadlessRenderer(size=(256, 256)) as r:
    ...     img = r.render(scene)          # (H, W, 4) float32, row 0 = top
    """

    def __init__(self, size: tuple[int, int] | None = None, shader_dir: str | None = None, ctx=None):
        from .context import create_headless_context

        self.size = tuple(size) if size else None
        self._owns_ctx = ctx is None
        self.ctx = ctx or create_headless_context()
        self.renderer = Renderer(self.ctx, shader_dir)
        self._targets: dict[tuple, tuple] = {}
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
            ctx = self.ctx
            if samples > 1:
                if samples > self.max_samples:
                    raise ViewerError(f"render.samples: {samples} MSAA samples requested, "
                                      f"this OpenGL allows at most {self.max_samples}")
                draw = ctx.framebuffer([ctx.renderbuffer(size, 4, samples=samples, dtype="f4")],
                                       ctx.depth_renderbuffer(size, samples=samples))
                resolve = ctx.framebuffer([ctx.renderbuffer(size, 4, dtype="f4")])
            else:
                draw = ctx.framebuffer([ctx.renderbuffer(size, 4, dtype="f4")], ctx.depth_renderbuffer(size))
                resolve = None
            hit = self._targets[key] = (draw, resolve)
        return hit

    def render(self, scene: Scene, size=None, specular: str | None = None, shading: str | None = None,
               features: Features | None = None, camera: Camera | None = None, samples: int | None = None,
               out: np.ndarray | None = None) -> np.ndarray:
        """Render ``scene`` and read it back: (H, W, 4) float32 linear L_e, alpha = coverage."""
        size = tuple(size or self.size or scene.render.size)
        samples = samples or scene.render.samples
        features = features or derive_features(scene, specular=specular, shading=shading)
        draw, resolve = self.target(size, samples)
        draw.use()
        bg = scene.render.background
        draw.clear(bg[0], bg[1], bg[2], 0.0, depth=1.0)
        self.renderer.draw(scene, size, features, camera, flip_y=True)
        if resolve is not None:
            self.ctx.copy_framebuffer(resolve, draw)
            draw = resolve
        width, height = size
        if out is None:
            out = np.empty((height, width, 4), dtype="f4")
        draw.read_into(out, components=4, dtype="f4")
        return out

    def release(self) -> None:
        for draw, resolve in self._targets.values():
            for fbo in (draw, resolve):
                if fbo is not None:
                    for attachment in list(fbo.color_attachments) + [fbo.depth_attachment]:
                        if attachment is not None:
                            attachment.release()
                    fbo.release()
        self._targets.clear()
        self.renderer.release()
        if self._owns_ctx:
            self.ctx.release()


def render(scene: Scene, size=None, **options) -> np.ndarray:
    """One-shot headless render (creates and releases a context)."""
    with HeadlessRenderer(size=size) as renderer:
        return renderer.render(scene, **options)
