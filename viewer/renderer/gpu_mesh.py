"""One mesh on the GPU: its vertex and index buffers, and the GL-free analyses that decide
how it is uploaded (triangle order, closed-mesh culling), in a thread for big meshes."""

from __future__ import annotations

import threading

import numpy as np

from ..mesh.analysis import coherent_order, interleave

VERTEX_BYTES = 24  # a vertex row: position - centre, normal, float32
# How many bytes a stepped upload fills per frame is the render policy's (upload_step_bytes).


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
    more than it saves); ``analyse=False`` skips both (the mesh as read, nothing culled).

    ``stepped=True`` (the viewer, for big meshes): the buffers are made at full size but
    empty, and :meth:`upload` fills them slice by slice, each slice interleaved as it goes,
    so no frame holds the whole interleaved copy or waits for all of it; ``complete`` says
    when it may be drawn. The bytes are the same either way."""

    def __init__(self, ctx, mesh, reorder: bool = True, analyse: bool = True, analysis=None, stepped: bool = False):
        self.mesh = mesh  # keeps id(mesh) valid for the cache
        self.center = mesh.center
        self.half_extent = mesh.bounds[1] - mesh.center
        if analysis is None and analyse:
            analysis = (*triangle_order(mesh, reorder), None)  # None: closed is Mesh.closed
        self.analysed = analysis is not None
        face_order, vertex_order, indices, closed = analysis or (None, None, mesh.indices, False)
        self.face_order = face_order
        # int32 indices (validated non-negative) go up as they are, without a copy.
        indices = indices.view("u4") if indices.dtype == np.int32 else indices.astype("u4")
        self.index_count = mesh.indices.size
        self.indices = indices  # uint32 (F, 3) as uploaded: what CoveringTriangles filters per frame
        self.covering = None  # its CoveringTriangles, made on the first frame that filters
        self.closed = mesh.closed if closed is None else closed
        self.vertex_order = vertex_order  # None: uploaded in the mesh's own order
        self.material_vbo = None  # texture coordinates and colours, made when a program reads them
        self.vaos: dict[int, object] = {}
        vertices = mesh.positions.shape[0] if vertex_order is None else vertex_order.size
        self.total_bytes = vertices * VERTEX_BYTES + indices.nbytes
        if stepped:
            self.vbo = ctx.buffer(reserve=vertices * VERTEX_BYTES)
            self.ibo = ctx.buffer(reserve=indices.nbytes)
            self._pending = (vertices, indices.reshape(-1))
            self.uploaded_bytes = 0
        else:
            self.vbo = ctx.buffer(_interleaved(mesh, self.center, vertex_order))
            self.ibo = ctx.buffer(indices)
            self._pending = None
            self.uploaded_bytes = self.total_bytes

    @property
    def complete(self) -> bool:
        """Whether both buffers are filled (a stepped upload's last slice written)."""
        return self._pending is None

    def upload(self, max_bytes: int | None = None) -> int:
        """Fill the next slices of a stepped upload, vertex rows then indices, about
        ``max_bytes`` in all (None: the rest); the bytes written."""
        if self._pending is None:
            return 0
        vertices, indices = self._pending
        budget = self.total_bytes if max_bytes is None else max(int(max_bytes), VERTEX_BYTES)
        written, vertex_bytes = 0, vertices * VERTEX_BYTES
        if self.uploaded_bytes < vertex_bytes:
            start = self.uploaded_bytes // VERTEX_BYTES
            stop = min(vertices, start + budget // VERTEX_BYTES)
            self.vbo.write(
                _interleaved(self.mesh, self.center, self.vertex_order, start, stop), offset=start * VERTEX_BYTES
            )
            written = (stop - start) * VERTEX_BYTES
        if self.uploaded_bytes + written >= vertex_bytes and (budget - written) // 4:
            start = (self.uploaded_bytes + written - vertex_bytes) // 4
            stop = min(indices.size, start + (budget - written) // 4)
            self.ibo.write(indices[start:stop], offset=start * 4)
            written += (stop - start) * 4
        self.uploaded_bytes += written
        if self.uploaded_bytes >= self.total_bytes:
            self._pending = None
        return written

    def _material_buffer(self, ctx):
        """(u, v, r, g, b) per vertex: (0, 0) without UVs, white without colours."""
        if self.material_vbo is None:
            mesh, count = self.mesh, self.mesh.vertex_count
            uvs = mesh.uvs if mesh.uvs is not None else np.zeros((count, 2))
            colors = mesh.colors if mesh.colors is not None else np.ones((count, 3))
            rows = np.hstack([uvs, colors])
            self.material_vbo = ctx.buffer(
                (rows if self.vertex_order is None else rows[self.vertex_order]).astype("f4")
            )
        return self.material_vbo

    def vertex_buffers(self, ctx, program) -> list:
        """The (buffer, format, attributes...) list of a VAO of ``program`` over this mesh."""
        attributes = [name for name in ("in_position", "in_normal") if name in program]
        fmt = " ".join("3f" if name in attributes else "12x" for name in ("in_position", "in_normal"))
        buffers = [(self.vbo, fmt, *attributes)]
        material = [name for name in ("in_uv", "in_color") if name in program]
        if material:
            fmt = " ".join(f"{k}f" if name in material else f"{4 * k}x" for name, k in (("in_uv", 2), ("in_color", 3)))
            buffers.append((self._material_buffer(ctx), fmt, *material))
        return buffers

    def vao(self, ctx, program):
        vao = self.vaos.get(id(program))
        if vao is None:
            vao = ctx.vertex_array(program, self.vertex_buffers(ctx, program), self.ibo)
            self.vaos[id(program)] = (vao, program)
            return vao
        return vao[0]

    def forget_program(self, program) -> None:
        entry = self.vaos.pop(id(program), None)
        if entry:
            entry[0].release()
        if self.covering is not None:
            self.covering.forget_program(program)

    def release(self) -> None:
        if self.covering is not None:
            self.covering.release()
            self.covering = None
        for vao, _ in self.vaos.values():
            vao.release()
        self.vaos.clear()
        self.vbo.release()
        self.ibo.release()
        if self.material_vbo is not None:
            self.material_vbo.release()


def analyse_for_upload(mesh, reorder: bool = True) -> tuple:
    """(face order or None, vertex order or None, indices to upload, closed): the analyses of
    :mod:`viewer.mesh.analysis` a GpuMesh needs; GL-free, so a thread can run them."""
    return (*triangle_order(mesh, reorder), mesh.closed)


def triangle_order(mesh, reorder: bool) -> tuple:
    """(face order, vertex order, indices to upload): :func:`coherent_order`, or the mesh's
    own order (None, None, its indices) when ``reorder`` is False."""
    if reorder:
        return coherent_order(mesh.positions, mesh.indices)
    return None, None, mesh.indices


def _interleaved(mesh, center, vertex_order=None, start: int = 0, stop: int | None = None) -> np.ndarray:
    """(V, 6) float32 rows (position - centre, normal), in ``vertex_order`` if given, rows
    ``start:stop`` of it (all by default): :func:`viewer.mesh.analysis.interleave`."""
    return interleave(mesh.positions, mesh.normals, center, vertex_order, start, stop)


class BackgroundAnalysis:
    """analyse_for_upload of one mesh in a daemon thread; ``result`` None if it failed."""

    def __init__(self, mesh, reorder: bool):
        self.mesh, self.result = mesh, None
        self.upload = None  # the analysed GpuMesh once made (Renderer.upload_step fills it a step a frame)
        self.done = threading.Event()
        threading.Thread(target=self._run, args=(reorder,), name="mesh-analysis", daemon=True).start()

    def _run(self, reorder: bool) -> None:
        try:
            self.result = analyse_for_upload(self.mesh, reorder)
        except Exception:  # the mesh stays drawn unanalysed (exact, only slower)
            self.result = None
        finally:
            self.done.set()

    def release(self) -> None:
        """The analysed upload's buffers, if it was begun and is dropped before its swap."""
        if self.upload is not None:
            self.upload.release()
            self.upload = None
