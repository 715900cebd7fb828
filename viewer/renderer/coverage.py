"""Per frame, the triangles of a big mesh that can draw a fragment.

llvmpipe runs the vertex stage, the clip test and the triangle setup of every triangle on one
thread, before it learns that a triangle smaller than a pixel covers no sample, or that a back
face is culled: at a few faces a pixel that is most of a frame. :class:`CoveringTriangles`
drops those triangles first, on the CPU (viewer.mesh_analysis.covering_triangles, a C pass
with bounds on the GL's own rounding), and draws the rest from an index buffer of its own:
the same pixels, fewer triangles. The filtered list is kept while the camera, the object's
transform and the frame size stay the same (a slider drag, a screenshot of a still view).
"""

from __future__ import annotations

import numpy as np

from ..mesh_analysis import COVERING_MAX_FRAME, COVERING_WORK_BYTES, covering_triangles

# Frames are filtered where the mesh has at least COVERING_MIN_DENSITY faces a pixel (and
# COVERING_MIN_FACES faces): there most triangles miss every sample centre. Below it the pass
# and the buffer write cost about what the GL saves: a torus at 880 x 800 drew as fast either
# way at 0.02-0.37 faces a pixel, and at 512 x 512 faster filtered from 1 face a pixel, by
# 1.16x still and 1.07x with the camera moving, 1.56x and 1.12x at 4 (docs/speed.md).
COVERING_MIN_FACES = 65_536
COVERING_MIN_DENSITY = 1.0
FRONTS = {"ccw": 1, "cw": -1}  # the window orientation of front faces, as the pass takes it


def filters(gpu, samples: int, size) -> bool:
    """Whether frames of ``gpu`` into a ``size`` target of ``samples`` samples a pixel are
    filtered: big meshes, dense in the frame, single-sampled targets (a multisampled one's
    sample positions are the GL's own)."""
    faces = gpu.index_count // 3
    return samples <= 1 and faces >= COVERING_MIN_FACES and faces >= COVERING_MIN_DENSITY * size[0] * size[1] \
        and max(size) <= COVERING_MAX_FRAME


def drawn_triangles(ctx, gpu, program, model_view_projection: np.ndarray, size, front: str, cull: bool,
                    enabled: bool = True) -> tuple:
    """(VAO, index count; -1: all) of ``gpu``'s triangles to draw with ``program`` in this
    frame into the bound framebuffer: those that can cover a sample where :func:`filters`
    says so (and ``enabled``), else all of them."""
    if enabled and filters(gpu, getattr(ctx.fbo, "samples", 0), size):
        gpu.covering = gpu.covering or CoveringTriangles(gpu)
        return gpu.covering.vao(ctx, program, model_view_projection, size, front, cull)
    return gpu.vao(ctx, program), -1


class CoveringTriangles:
    """The filtered index buffer of one GpuMesh and its VAOs, one per program."""

    def __init__(self, gpu):
        self.gpu = gpu
        self.key = None
        self.count = 0  # indices in the buffer
        self.ibo = None
        self.vaos: dict[int, tuple] = {}
        # The pass's arrays, kept from frame to frame (fresh pages cost a fault each, about as
        # much as the pass): work rows of every vertex, and the kept triangles (only the pages
        # written, about the kept count's, are ever resident).
        self._out = self._work = None

    def vao(self, ctx, program, model_view_projection: np.ndarray, size, front: str, cull: bool):
        """(VAO, index count) drawing the triangles of this frame that can cover a sample."""
        key = (model_view_projection.tobytes(), tuple(size), FRONTS[front] if cull else 0)
        if key != self.key:
            gpu = self.gpu
            if self._out is None:
                self._out = np.empty(gpu.indices.shape, np.uint32)
                self._work = np.empty(len(gpu.vertex_order if gpu.vertex_order is not None else gpu.mesh.positions)
                                      * COVERING_WORK_BYTES, np.uint8)
            kept = covering_triangles(gpu.mesh.positions, gpu.center, gpu.vertex_order, gpu.indices,
                                      model_view_projection, size, key[2], self._out, self._work, gpu.mesh.bounds)
            if self.ibo is None or self.ibo.size < max(kept.nbytes, 4):
                self._release_buffer()
                self.ibo = ctx.buffer(reserve=max(kept.nbytes + kept.nbytes // 4, 4096), dynamic=True)
            if kept.nbytes:
                self.ibo.write(kept)
            self.key, self.count = key, kept.size
        entry = self.vaos.get(id(program))
        if entry is None:
            entry = self.vaos[id(program)] = (ctx.vertex_array(program, self.gpu.vertex_buffers(ctx, program),
                                                               self.ibo), program)
        return entry[0], self.count

    def forget_program(self, program) -> None:
        entry = self.vaos.pop(id(program), None)
        if entry:
            entry[0].release()

    def _release_buffer(self) -> None:
        for vao, _ in self.vaos.values():
            vao.release()
        self.vaos.clear()
        if self.ibo is not None:
            self.ibo.release()
            self.ibo = None

    def release(self) -> None:
        self._release_buffer()
        self.key = self._out = self._work = None
