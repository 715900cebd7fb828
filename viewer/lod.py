"""Simplified stand-ins for big meshes, drawn while the camera moves (GL-free).

Orbiting a mesh of millions of faces on a CPU rasteriser costs seconds a frame; while the
camera moves the viewer draws a quadric-simplified copy of each big mesh instead
(fast-simplification, a wrapper of Sven Forstmann's Fast-Quadric-Mesh-Simplification),
and the exact mesh as soon as it stops. Screenshots, ``render`` and the error view never
see a stand-in: only :func:`moving_scene` swaps them in, and only the app's moving frames
call it.
"""

from __future__ import annotations

import threading
from dataclasses import replace

import numpy as np

from .meshes import Mesh, build_mesh

# Meshes above this get a stand-in; below it the exact mesh draws at interactive rates.
SIMPLIFY_ABOVE_FACES = 1_000_000
# Faces of a stand-in: llvmpipe draws it at >= 10 FPS at 880 x 800 on this machine (docs/speed.md).
STAND_IN_FACES = 50_000
SIMPLIFIED_SUFFIX = " (simplified)"


def needs_stand_in(mesh: Mesh) -> bool:
    return mesh.face_count > SIMPLIFY_ABOVE_FACES


def simplify(mesh: Mesh, faces: int | None = None) -> Mesh:
    """A quadric-error simplification of ``mesh`` to about ``faces`` triangles, with smooth
    normals of its own (:func:`viewer.meshes.build_mesh`); ``stats["simplified_from"]`` is
    the exact mesh's face count."""
    return _stand_in(mesh, *_simplified_arrays(mesh, faces))


def simplify_apart(mesh: Mesh, faces: int | None = None) -> Mesh:
    """:func:`simplify` in a short-lived child process, the same stand-in (the viewer's).

    fast-simplification builds its own vertices, triangles and references (about 300 bytes
    a face with a float64 copy of the positions) in C++ globals that keep their capacity
    after the call: in the viewer's process they would stay for its lifetime (5 GiB after a
    16 M-face mesh) and the call holds the GIL throughout. A forked child shares the mesh's
    arrays without copying them, sends back only the stand-in's arrays, and gives all of
    its memory back when it exits. Where fork is not available: in this process."""
    import multiprocessing

    try:
        context = multiprocessing.get_context("fork")
    except ValueError:
        return simplify(mesh, faces)
    import fast_simplification  # noqa: F401  (imported here, not in the child after the fork)

    receive, send = context.Pipe(duplex=False)
    child = context.Process(target=_simplify_in_child, args=(mesh, faces, send), name="stand-in", daemon=True)
    child.start()
    send.close()
    try:
        result = receive.recv()
    except EOFError:  # it died without an answer (a crash in the library, or killed)
        child.join()
        result = f"the simplifying process ended with status {child.exitcode}"
    finally:
        receive.close()
        child.join()
    if isinstance(result, str):
        raise RuntimeError(result)
    return _stand_in(mesh, *result)


def _simplify_in_child(mesh: Mesh, faces, send) -> None:
    try:
        send.send(_simplified_arrays(mesh, faces))
    except Exception as exc:  # the parent draws the exact mesh while moving
        send.send(f"{type(exc).__name__}: {exc}")
    finally:
        send.close()


def _simplified_arrays(mesh: Mesh, faces: int | None):
    """(points, triangles) of fast-simplification's quadric simplification to about ``faces``."""
    import fast_simplification  # imported only when a big mesh is drawn while moving

    faces = STAND_IN_FACES if faces is None else faces
    return fast_simplification.simplify(np.asarray(mesh.positions, dtype=np.float64),
                                        np.asarray(mesh.indices, dtype=np.int32),
                                        target_count=min(faces, mesh.face_count))


def _stand_in(mesh: Mesh, points, triangles) -> Mesh:
    stand_in = build_mesh(points, triangles, True, mesh.name + SIMPLIFIED_SUFFIX)
    stand_in.stats["simplified_from"] = mesh.face_count
    return stand_in


class StandIns:
    """Stand-ins made in a background thread, one mesh at a time; :meth:`get` never waits."""

    def __init__(self, make=simplify_apart):
        self._make = make
        self._done: dict[int, tuple[Mesh, Mesh]] = {}   # id(exact) -> (exact, stand-in)
        self._pending: list[Mesh] = []
        self._lock = threading.Lock()
        self._worker: threading.Thread | None = None

    def get(self, mesh: Mesh) -> Mesh | None:
        """The stand-in of ``mesh`` if it is ready; else None, and it is queued (once)."""
        with self._lock:
            hit = self._done.get(id(mesh))
            if hit is not None and hit[0] is mesh:
                return hit[1]
            if not any(m is mesh for m in self._pending):
                self._pending.append(mesh)
                if self._worker is None or not self._worker.is_alive():
                    self._worker = threading.Thread(target=self._work, name="stand-ins", daemon=True)
                    self._worker.start()
        return None

    def wait(self, timeout: float | None = None) -> None:
        """Until the queue is empty (tests, scripts)."""
        worker = self._worker
        if worker is not None:
            worker.join(timeout)

    def forget(self, keep=()) -> None:
        """Drop stand-ins of meshes not in ``keep`` (another scene was loaded)."""
        keep_ids = {id(m) for m in keep}
        with self._lock:
            self._done = {k: v for k, v in self._done.items() if k in keep_ids}
            self._pending = [m for m in self._pending if id(m) in keep_ids]

    def _work(self) -> None:
        while True:
            with self._lock:
                if not self._pending:
                    return
                mesh = self._pending[0]
            try:
                stand_in = self._make(mesh)
            except Exception:  # a mesh the simplifier cannot take: drawn exact while moving
                stand_in = mesh
            with self._lock:
                if self._pending and self._pending[0] is mesh:
                    self._pending.pop(0)
                    self._done[id(mesh)] = (mesh, stand_in)


def moving_scene(scene, stand_ins: StandIns):
    """(scene to draw while the camera moves, label or None): a copy of ``scene`` whose big
    drawn meshes (an object's geometry, or its file parts) are replaced by their stand-ins
    where these are ready; the label names what is drawn simplified (for the status line),
    None when everything drawn is exact."""
    swapped, labels = None, []
    for i, obj in enumerate(scene.objects):
        for mesh, _ in obj.drawables():
            if mesh is None or not needs_stand_in(mesh):
                continue
            stand_in = stand_ins.get(mesh)
            if stand_in is None or stand_in is mesh:
                continue
            if swapped is None:
                swapped = scene.copy()
            target = swapped.objects[i]  # the copy shares the meshes, so identity finds them
            if target.geometry is mesh:
                target.geometry = stand_in
            target.parts = [replace(p, geometry=stand_in) if p.geometry is mesh else p for p in target.parts]
            labels.append(f"{stand_in.face_count:,} of {mesh.face_count:,} faces")
    if swapped is None:
        return scene, None
    return swapped, "simplified while moving: " + "; ".join(labels)
