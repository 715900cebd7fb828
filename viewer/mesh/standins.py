"""Simplified stand-ins for big meshes, drawn while the camera moves (GL-free).

Orbiting a mesh of millions of faces on a CPU rasteriser costs seconds a frame; while the
camera moves the viewer draws a quadric-simplified copy of each big mesh instead
(fast-simplification, a wrapper of Sven Forstmann's Fast-Quadric-Mesh-Simplification),
and the exact mesh as soon as it stops. Screenshots, ``render`` and the error view never
see a stand-in: only :func:`moving_scene` swaps them in, and only the app's moving frames
call it.
"""

from __future__ import annotations

import os
import threading
from dataclasses import replace

import numpy as np

from .meshes import Mesh, build_mesh

# Which meshes get a stand-in, of how many faces, and when the viewer draws them is the render
# policy's (viewer/renderer/policy.py: stand_in_above_faces, stand_in_faces, stand_ins).
SIMPLIFIED_SUFFIX = " (simplified)"


def simplify(mesh: Mesh, faces: int) -> Mesh:
    """A quadric-error simplification of ``mesh`` to about ``faces`` triangles, with smooth
    normals of its own (:func:`viewer.mesh.meshes.build_mesh`); ``stats["simplified_from"]`` is
    the exact mesh's face count."""
    return _stand_in(mesh, *_simplified_arrays(mesh.positions, mesh.indices, _target(mesh, faces)))


# What the child process of simplify_apart runs: the folder and the face count are its arguments.
CHILD_CODE = (
    "import sys; from viewer.mesh.standins import simplify_files; simplify_files(sys.argv[1], int(sys.argv[2]))"
)


def simplify_apart(mesh: Mesh, faces: int) -> Mesh:
    """:func:`simplify` in a child process: the same stand-in (the viewer's).

    fast-simplification builds its own vertices, triangles and references (about 300 bytes
    a face, and a float64 copy of the positions) in C++ globals that keep their capacity
    after the call: in the viewer's process they would stay for its lifetime (about 4.9 GiB
    after a 16 M-face mesh, docs/viewer.md), and the call holds the GIL throughout. The child (a fresh interpreter,
    not a fork: a fork of this threaded process can deadlock its BLAS thread pool) reads the
    arrays from .npy files written without a copy, writes back the stand-in's, and gives all
    of its memory back when it exits."""
    import subprocess
    import sys
    import tempfile

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # where `viewer` is imported from
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p))
    with tempfile.TemporaryDirectory(prefix="stand-in-") as folder:
        np.save(os.path.join(folder, "positions.npy"), np.ascontiguousarray(mesh.positions))
        np.save(os.path.join(folder, "indices.npy"), np.ascontiguousarray(mesh.indices))
        done = subprocess.run(
            [sys.executable, "-c", CHILD_CODE, folder, str(_target(mesh, faces))],
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        if done.returncode != 0:
            last = (done.stderr.strip().splitlines() or [f"exit status {done.returncode}"])[-1]
            raise RuntimeError(f"simplifying {mesh.name} failed: {last}")
        with np.load(os.path.join(folder, "stand_in.npz")) as result:
            points, triangles = result["points"], result["triangles"]
    return _stand_in(mesh, points, triangles)


def simplify_files(folder: str, faces: int) -> None:
    """The child's side of :func:`simplify_apart`: FOLDER/positions.npy and indices.npy in,
    FOLDER/stand_in.npz (points, triangles) out."""
    positions = np.load(os.path.join(folder, "positions.npy")).astype(np.float64)  # the library's type, one copy
    indices = np.load(os.path.join(folder, "indices.npy"))  # writable: the library's buffers must be
    points, triangles = _simplified_arrays(positions, indices, faces)
    np.savez(os.path.join(folder, "stand_in.npz"), points=points, triangles=triangles)


def _target(mesh: Mesh, faces: int) -> int:
    return min(faces, mesh.face_count)


def _simplified_arrays(positions, indices, faces: int):
    """(points, triangles): fast-simplification's quadric simplification to about ``faces``."""
    import fast_simplification  # imported only when a big mesh is drawn while moving

    return fast_simplification.simplify(
        np.asarray(positions, dtype=np.float64), np.asarray(indices, dtype=np.int32), target_count=faces
    )


def _stand_in(mesh: Mesh, points, triangles) -> Mesh:
    stand_in = build_mesh(points, triangles, True, mesh.name + SIMPLIFIED_SUFFIX)
    stand_in.stats["simplified_from"] = mesh.face_count
    return stand_in


class StandIns:
    """Stand-ins made in a background thread, one mesh at a time; :meth:`get` never waits.
    ``policy`` (a RenderPolicy) says which meshes get one and of how many faces; ``make``
    (mesh, faces) -> stand-in."""

    def __init__(self, policy, make=simplify_apart):
        self.policy = policy
        self._make = make
        self._done: dict[int, tuple[Mesh, Mesh]] = {}  # id(exact) -> (exact, stand-in)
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
                stand_in = self._make(mesh, self.policy.stand_in_faces)
            except Exception:  # a mesh the simplifier cannot take: drawn exact while moving
                stand_in = mesh
            with self._lock:
                if self._pending and self._pending[0] is mesh:
                    self._pending.pop(0)
                    self._done[id(mesh)] = (mesh, stand_in)


def moving_scene(scene, stand_ins: StandIns):
    """(scene to draw while the camera moves, label or None): a copy of ``scene`` whose big
    drawn meshes (an object's geometry, or its file parts; big as ``stand_ins.policy`` says)
    are replaced by their stand-ins where these are ready; the label names what is drawn
    simplified (for the status line), None when everything drawn is exact."""
    swapped, labels = None, []
    for i, obj in enumerate(scene.objects):
        for mesh, _ in obj.drawables():
            if mesh is None or not stand_ins.policy.needs_stand_in(mesh.face_count):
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


def has_big_meshes(scene, policy) -> bool:
    """Whether ``scene`` draws a mesh that ``policy`` would replace by a stand-in while moving."""
    return any(mesh is not None and policy.needs_stand_in(mesh.face_count) for _, mesh, _ in scene.drawables())


class StandInGate:
    """Whether the viewer draws stand-ins while the camera moves, as its render policy says:
    always (``stand_ins`` True: a CPU rasteriser), never (False), or under "measure" only while
    a measured exact frame of the view took longer than ``frame_budget_ms``, and again not
    once one takes less than ``stand_in_off_share`` of it (hysteresis: a frame near the
    budget does not flip it to and fro). A resize forgets the measurement (the next exact
    frame decides again); so does another scene."""

    def __init__(self, policy):
        self.policy = policy
        self.on: bool | None = None  # None: not measured yet ("measure": off meanwhile)
        self.size = None  # the view size of the measurement
        self.last_ms: float | None = None  # the last exact frame's time that was measured

    def wanted(self) -> bool:
        mode = self.policy.stand_ins
        return bool(self.on) if mode == "measure" else bool(mode)

    def forget(self) -> None:
        self.on = self.size = self.last_ms = None

    def scene_to_draw(self, scene, moving: bool, stand_ins: StandIns, timer, size):
        """(scene, label) the view draws: :func:`moving_scene`'s while the camera moves and
        stand-ins are wanted (as the latest time ``timer``, the view's timer queries, read of an
        exact frame says), else ``scene`` (and None). Labels ``timer``'s next block with whether
        it times an exact frame of big meshes, at ``size``."""
        self.read(timer)
        big = has_big_meshes(scene, self.policy)
        drawn, label = moving_scene(scene, stand_ins) if moving and big and self.wanted() else (scene, None)
        timer.label = (big and label is None, tuple(size))
        return drawn, label

    def read(self, timer) -> None:
        """Take the time ``timer`` read last (``last_ms``) if its block was an exact frame of big meshes."""
        exact_big, size = timer.last_label or (False, None)
        if exact_big:
            self.exact_frame(timer.last_ms, size)

    def exact_frame(self, ms: float | None, size) -> None:
        """An exact frame of big meshes took ``ms`` (GPU time; None: not known yet) at ``size``."""
        if self.policy.stand_ins != "measure" or ms is None:
            return
        if self.size is not None and tuple(size) != self.size:
            self.on = None  # measured again at the new size
        self.size, self.last_ms = tuple(size), ms
        budget = self.policy.frame_budget_ms
        if ms > budget:
            self.on = True
        elif ms < budget * self.policy.stand_in_off_share or self.on is None:
            self.on = False
