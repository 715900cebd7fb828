"""One mesh on the GPU: its vertex and index buffers, and the GL-free analyses that decide
how it is uploaded (triangle order, closed-mesh culling), in a thread for big meshes."""

from __future__ import annotations

import threading

import numpy as np

from ..mesh_analysis import coherent_order, interleave


class GpuMesh:
    """Vertex and index buffers of one mesh; positions are stored relative to the mesh's
    centre (folded back into the model matrix in float64) so float32 keeps its precision
    for meshes far from the origin.

    The buffers hold the triangles in a spatially coherent order (:func:`coherent_order`),
    which lets the GL's vertex cache shade each vertex about once; ``face_order[k]`` is the
    mesh face drawn as the k-th triangle (None: the mesh's own order; the mesh itself is
    not changed).
    ``closed`` says whether back faces may be culled (Mesh.closed).
    ``reorder=False`` keeps the mesh's own order (a big mesh drawn once: sorting would cost
    more than it saves); ``analyse=False`` skips both (the mesh as read, nothing culled)."""

    def __init__(self, ctx, mesh, reorder: bool = True, analyse: bool = True, analysis=None):
        self.mesh = mesh  # keeps id(mesh) valid for the cache
        self.center = mesh.center
        self.half_extent = mesh.bounds[1] - mesh.center
        if analysis is None and analyse:
            analysis = (*triangle_order(mesh, reorder), None)  # closed: asked after the upload
        self.analysed = analysis is not None
        face_order, vertex_order, indices, closed = analysis or (None, None, mesh.indices, False)
        self.face_order = face_order
        self.vbo = ctx.buffer(_interleaved(mesh, self.center, vertex_order))
        # int32 indices (validated non-negative) go up as they are, without a copy.
        self.ibo = ctx.buffer(indices.view("u4") if indices.dtype == np.int32 else indices.astype("u4"))
        self.index_count = mesh.indices.size
        # A big mesh's closed test ran in a thread since its load (Mesh.closed), beside the upload.
        self.closed = mesh.closed if closed is None else closed
        self.vertex_order = vertex_order  # None: uploaded in the mesh's own order
        self.material_vbo = None  # texture coordinates and colours, made when a program reads them
        self.vaos: dict[int, object] = {}

    def _material_buffer(self, ctx):
        """(u, v, r, g, b) per vertex: (0, 0) without UVs, white without colours."""
        if self.material_vbo is None:
            mesh, count = self.mesh, self.mesh.vertex_count
            uvs = mesh.uvs if mesh.uvs is not None else np.zeros((count, 2))
            colors = mesh.colors if mesh.colors is not None else np.ones((count, 3))
            rows = np.hstack([uvs, colors])
            self.material_vbo = ctx.buffer((rows if self.vertex_order is None else rows[self.vertex_order]).astype("f4"))
        return self.material_vbo

    def vao(self, ctx, program):
        vao = self.vaos.get(id(program))
        if vao is None:
            attributes = [name for name in ("in_position", "in_normal") if name in program]
            fmt = " ".join("3f" if name in attributes else "12x" for name in ("in_position", "in_normal"))
            buffers = [(self.vbo, fmt, *attributes)]
            material = [name for name in ("in_uv", "in_color") if name in program]
            if material:
                fmt = " ".join(f"{k}f" if name in material else f"{4 * k}x"
                               for name, k in (("in_uv", 2), ("in_color", 3)))
                buffers.append((self._material_buffer(ctx), fmt, *material))
            vao = ctx.vertex_array(program, buffers, self.ibo)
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
        if self.material_vbo is not None:
            self.material_vbo.release()


def analyse_for_upload(mesh, reorder: bool = True) -> tuple:
    """(face order or None, vertex order or None, indices to upload, closed): the analyses of
    :mod:`viewer.mesh_analysis` a GpuMesh needs; GL-free, so a thread can run them."""
    return (*triangle_order(mesh, reorder), mesh.closed)


def triangle_order(mesh, reorder: bool) -> tuple:
    """(face order, vertex order, indices to upload): :func:`coherent_order`, or the mesh's
    own order (None, None, its indices) when ``reorder`` is False."""
    if reorder:
        return coherent_order(mesh.positions, mesh.indices)
    return None, None, mesh.indices


def _interleaved(mesh, center, vertex_order=None, start: int = 0, stop: int | None = None) -> np.ndarray:
    """(V, 6) float32 rows (position - centre, normal), in ``vertex_order`` if given, rows
    ``start:stop`` of it (all by default): :func:`viewer.mesh_analysis.interleave`."""
    return interleave(mesh.positions, mesh.normals, center, vertex_order, start, stop)


class BackgroundAnalysis:
    """analyse_for_upload of one mesh in a daemon thread; ``result`` None if it failed."""

    def __init__(self, mesh, reorder: bool):
        self.mesh, self.result = mesh, None
        self.done = threading.Event()
        threading.Thread(target=self._run, args=(reorder,), name="mesh-analysis", daemon=True).start()

    def _run(self, reorder: bool) -> None:
        try:
            self.result = analyse_for_upload(self.mesh, reorder)
        except Exception:  # the mesh stays drawn unanalysed (exact, only slower)
            self.result = None
        finally:
            self.done.set()
