"""Per frame, the triangles of a big mesh that can draw a fragment.

llvmpipe runs the vertex stage, the clip test and the triangle setup of every triangle on one
thread, before it learns that a triangle smaller than a pixel covers no sample, or that a back
face is culled: at a few faces a pixel that is most of a frame. :class:`CoveringTriangles`
drops those triangles first, on the CPU (viewer.mesh.analysis.covering_triangles, a C pass
with bounds on the GL's own rounding), and draws the rest from an index buffer of its own:
the same pixels, fewer triangles. The filtered list is kept while the camera, the object's
transform and the frame size stay the same (a slider drag, a screenshot of a still view).
Only gl_PrimitiveID changes (no shipped shader reads it); programs whose vertex stage is not a
shipped one are never filtered (PLAIN_VERTEX_STAGES).
"""

from __future__ import annotations

import hashlib
import os
import time

import numpy as np

from ..mesh.analysis import COVERING_MAX_FRAME, COVERING_WORK_BYTES, covering_triangles

# Which frames are filtered is the render policy's (viewer/renderer/policy.py: covering_min_faces,
# covering_min_density, filter_triangles).
FRONTS = {"ccw": 1, "cw": -1}  # the window orientation of front faces, as the pass takes it
# The vertex stages whose gl_Position is model_view_projection * (q, 1), as the pass computes it:
# the shipped mesh.vert (the mesh and gbuffer programs) and flat.vert with their includes
# (tests/test_coverage.py checks their gl_Position), by vertex_stage_digest of the files as this
# process found them at start. A program of any other text (a --shader-dir, a hot-reloaded edit)
# draws whole meshes: its triangles could land elsewhere.
PLAIN_VERTEX_FILES = ("mesh.vert", "flat.vert")
SNAP_STEPS = 4  # the pass's margin, in steps of the GL's subpixel grid


def filters(gpu, samples: int, size, policy) -> bool:
    """Whether frames of ``gpu`` into a ``size`` target of ``samples`` samples a pixel may be
    filtered under ``policy`` (RenderPolicy.may_filter: big meshes, dense in the frame,
    single-sampled targets)."""
    return policy.may_filter(gpu.index_count // 3, samples, size, COVERING_MAX_FRAME)


def vertex_stage_digest(source) -> str:
    """SHA-256 of a vertex stage's files (a viewer.renderer.glsl.ShaderSource's ``contents``), by
    name, whatever their folder and the defines."""
    digest = hashlib.sha256()
    for path, text in sorted((os.path.basename(p), t) for p, t in source.contents.items()):
        digest.update(f"{path}\0{text}\0".encode())
    return digest.hexdigest()


def shipped_vertex_stage_digests() -> frozenset[str]:
    """vertex_stage_digest of each of PLAIN_VERTEX_FILES in the shipped shaders/ folder."""
    from .. import resources
    from .glsl import ShaderSource

    folder = resources.shader_dir()
    return frozenset(
        vertex_stage_digest(ShaderSource(os.path.join(folder, name), {}, [folder])) for name in PLAIN_VERTEX_FILES
    )


PLAIN_VERTEX_STAGES = shipped_vertex_stage_digests()


def snap_margin(ctx) -> float:
    """SNAP_STEPS steps of the GL's subpixel grid (GL_SUBPIXEL_BITS, at least GL's 4), in
    pixels; never under 4 steps of 8 bits' (the rounding bounds assume that slack)."""
    bits = int(ctx.info.get("GL_SUBPIXEL_BITS") or 4)
    return SNAP_STEPS / 2.0 ** min(max(bits, 4), 8)


# Filtered lists kept per mesh, the most recent first: the view's frame and one more (the
# viewer's warm-up draws each likely next program into a 1 x 1 frame between two of its own).
KEPT_LISTS = 2


def drawn_triangles(
    ctx, gpu, program, model_view_projection: np.ndarray, size, front: str, cull: bool, policy, enabled: bool
) -> tuple:
    """(VAO, index count; -1: all) of ``gpu``'s triangles to draw with ``program`` in this
    frame into the bound framebuffer: those that can cover a sample where :func:`filters`
    says so under ``policy`` (and ``enabled``: the policy's or its trial's choice, and
    ``program``'s vertex stage one of PLAIN_VERTEX_STAGES), else all of them. Where none can, one triangle of the whole
    mesh is drawn (it draws no pixel), so the draw still builds the GL's state for ``program``
    (llvmpipe compiles a program at its first draw)."""
    if enabled and filters(gpu, getattr(ctx.fbo, "samples", 0), size, policy):
        gpu.covering = gpu.covering or CoveringTriangles(gpu, snap_margin(ctx))
        vao, count = gpu.covering.vao(ctx, program, model_view_projection, size, front, cull)
        if count:
            return vao, count
        return gpu.vao(ctx, program), 3
    return gpu.vao(ctx, program), -1


class _KeptList:
    """One frame's kept triangles on the GPU: their index buffer and its VAOs, one per program."""

    def __init__(self):
        self.key, self.count, self.ibo = None, 0, None
        self.vaos: dict[int, tuple] = {}

    def fill(self, ctx, key, kept: np.ndarray) -> None:
        if self.ibo is None or self.ibo.size < max(kept.nbytes, 4):
            self.release()
            self.ibo = ctx.buffer(reserve=max(kept.nbytes + kept.nbytes // 4, 4096), dynamic=True)
        if kept.nbytes:
            self.ibo.write(kept)
        self.key, self.count = key, kept.size

    def vao(self, ctx, program, gpu):
        entry = self.vaos.get(id(program))
        if entry is None:
            entry = self.vaos[id(program)] = (
                ctx.vertex_array(program, gpu.vertex_buffers(ctx, program), self.ibo),
                program,
            )
        return entry[0]

    def forget_program(self, program) -> None:
        entry = self.vaos.pop(id(program), None)
        if entry:
            entry[0].release()

    def release(self) -> None:
        for vao, _ in self.vaos.values():
            vao.release()
        self.vaos.clear()
        if self.ibo is not None:
            self.ibo.release()
            self.ibo = None


class CoveringTriangles:
    """The filtered index buffers of one GpuMesh: the last KEPT_LISTS frames' (camera, object
    transform and frame size: the key), the most recent first."""

    def __init__(self, gpu, snap: float):
        self.gpu, self.snap = gpu, snap
        self.lists: list[_KeptList] = []
        # The pass's arrays, kept from frame to frame (fresh pages cost a fault each, about as
        # much as the pass): work rows of every vertex, and the kept triangles (only the pages
        # written, about the kept count's, are ever resident).
        self._out = self._work = None
        self.passes, self.last_pass_s = 0, 0.0  # passes run, and the last one's seconds (trials.py)

    @property
    def key(self):
        """The key of the most recent frame's list (None before the first)."""
        return self.lists[0].key if self.lists else None

    @property
    def count(self) -> int:
        """Indices in the most recent frame's list."""
        return self.lists[0].count if self.lists else 0

    def vao(self, ctx, program, model_view_projection: np.ndarray, size, front: str, cull: bool):
        """(VAO, index count) drawing the triangles of this frame that can cover a sample."""
        key = (model_view_projection.tobytes(), tuple(size), FRONTS[front] if cull else 0)
        hit = next((kept for kept in self.lists if kept.key == key), None)
        if hit is None:
            hit = self.lists.pop() if len(self.lists) >= KEPT_LISTS else _KeptList()
            start = time.perf_counter()
            hit.fill(ctx, key, self._filter(model_view_projection, size, key[2]))
            self.passes, self.last_pass_s = self.passes + 1, time.perf_counter() - start
        else:
            self.lists.remove(hit)
        self.lists.insert(0, hit)
        return hit.vao(ctx, program, self.gpu), hit.count

    def _filter(self, model_view_projection, size, front: int) -> np.ndarray:
        gpu = self.gpu
        if self._out is None:
            rows = len(gpu.vertex_order if gpu.vertex_order is not None else gpu.mesh.positions)
            self._out = np.empty(gpu.indices.shape, np.uint32)
            self._work = np.empty(rows * COVERING_WORK_BYTES, np.uint8)
        return covering_triangles(
            gpu.mesh.positions,
            gpu.center,
            gpu.vertex_order,
            gpu.indices,
            model_view_projection,
            size,
            front,
            self._out,
            self._work,
            gpu.mesh.bounds,
            self.snap,
        )

    def forget_program(self, program) -> None:
        for kept in self.lists:
            kept.forget_program(program)

    def release(self) -> None:
        for kept in self.lists:
            kept.release()
        self.lists.clear()
        self._out = self._work = None
