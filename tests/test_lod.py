"""Stand-ins for big meshes while the camera moves (viewer/mesh/standins.py), on modest meshes."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from viewer.bench.speed.bigmesh import torus_arrays
from viewer.mesh import meshes
from viewer.mesh import standins as lod
from viewer.renderer.policy import HARDWARE, SOFTWARE
from viewer.scene import Scene, SceneObject

MAJOR, MINOR = 1.0, 0.35


def _torus_mesh():
    positions, faces = torus_arrays(128, 64, MAJOR, MINOR)  # 16,384 faces
    return meshes.build_mesh(positions, faces, True, "torus.ply")


def test_simplified_mesh_keeps_the_shape_with_fewer_faces():
    exact = _torus_mesh()
    stand_in = lod.simplify(exact, faces=2000)
    assert 1000 <= stand_in.face_count <= 2000 < exact.face_count
    assert stand_in.stats["simplified_from"] == exact.face_count
    assert stand_in.name == "torus.ply" + lod.SIMPLIFIED_SUFFIX
    # Every vertex stays near the torus: distance to the core circle = the minor radius, within
    # 2 % of it (an 8x coarser tessellation of this torus sags by ~0.5 % between vertices).
    p = stand_in.positions
    ring = np.hypot(p[:, 0], p[:, 2]) - MAJOR
    np.testing.assert_allclose(np.hypot(ring, p[:, 1]), MINOR, rtol=0.02)
    np.testing.assert_allclose(np.linalg.norm(stand_in.normals, axis=1), 1.0, rtol=1e-6)


def test_moving_scene_swaps_in_ready_stand_ins_only():
    exact = _torus_mesh()
    small = meshes.load_mesh("builtin:sphere", ".")
    scene = Scene(
        objects=[SceneObject(mesh="torus.ply", geometry=exact), SceneObject(mesh="builtin:sphere", geometry=small)]
    )
    policy = replace(SOFTWARE, stand_in_above_faces=10_000, stand_in_faces=2000)  # the torus is "big", the sphere not
    assert lod.has_big_meshes(scene, policy) and not lod.has_big_meshes(scene, SOFTWARE)
    stand_ins = lod.StandIns(policy, make=lod.simplify)
    drawn, label = lod.moving_scene(scene, stand_ins)
    assert drawn is scene and label is None  # not ready yet: the exact mesh, no label
    stand_ins.wait(60)
    drawn, label = lod.moving_scene(scene, stand_ins)
    assert drawn is not scene and drawn.objects[0].geometry.face_count <= 2000
    assert drawn.objects[1].geometry is small
    assert scene.objects[0].geometry is exact  # the scene itself keeps the exact mesh
    assert label.startswith("simplified while moving") and f"{exact.face_count:,}" in label
    stand_ins.forget(keep=[])
    assert lod.moving_scene(scene, stand_ins)[1] is None


def test_load_progress_reports_the_stages(tmp_path):
    from viewer.io.ply import write_binary_ply

    positions, faces = torus_arrays(512, 256)  # 262,144 faces: four steps of the normals
    write_binary_ply(str(tmp_path / "t.ply"), positions, faces)
    seen = []
    with meshes.reporting_progress(lambda stage, fraction: seen.append((stage, fraction))):
        meshes.load_mesh(str(tmp_path / "t.ply"), ".")
    assert seen[0] == ("reading", 0.0) and seen[-1] == ("normals", 1.0)
    normals = [f for stage, f in seen if stage == "normals"]
    assert len(normals) > 2 and normals == sorted(normals)
    seen.clear()
    meshes.load_mesh(str(tmp_path / "t.ply"), ".")  # outside the block: nobody is told
    assert seen == []


def test_the_stand_in_made_in_a_child_process_is_the_same(monkeypatch):
    exact = _torus_mesh()
    here, apart = lod.simplify(exact, faces=2000), lod.simplify_apart(exact, faces=2000)
    np.testing.assert_array_equal(apart.positions, here.positions)
    np.testing.assert_array_equal(apart.indices, here.indices)
    np.testing.assert_array_equal(apart.normals, here.normals)
    assert apart.name == here.name and apart.stats["simplified_from"] == exact.face_count
    # A failure in the child is an exception here, with its last line (StandIns then draws
    # the exact mesh while moving).
    monkeypatch.setattr(lod, "CHILD_CODE", "import sys; sys.exit('no memory left')")
    with pytest.raises(RuntimeError, match="torus.ply failed: no memory left"):
        lod.simplify_apart(exact, faces=2000)
    monkeypatch.setattr(lod, "CHILD_CODE", "import os; os._exit(3)")  # a crash: no message
    with pytest.raises(RuntimeError, match="exit status 3"):
        lod.simplify_apart(exact, faces=2000)


def test_stand_ins_are_always_on_for_software_and_measured_for_hardware():
    """Software draws a big mesh's stand-in whenever the camera moves; hardware only while a
    measured exact frame exceeds the frame budget, off again below stand_in_off_share of it
    (hysteresis), and measured again after a resize."""
    assert lod.StandInGate(SOFTWARE).wanted()
    assert not lod.StandInGate(replace(SOFTWARE, stand_ins=False)).wanted()
    gate = lod.StandInGate(HARDWARE)
    budget, off = HARDWARE.frame_budget_ms, HARDWARE.frame_budget_ms * HARDWARE.stand_in_off_share
    assert not gate.wanted()  # nothing measured: exact frames
    gate.exact_frame(None, (800, 600))  # no time read yet: still nothing measured
    assert gate.on is None
    gate.exact_frame(budget * 0.9, (800, 600))
    assert gate.on is False and not gate.wanted()  # within the budget
    gate.exact_frame(budget * 1.1, (800, 600))
    assert gate.wanted()  # over it: stand-ins while moving
    gate.exact_frame((budget + off) / 2, (800, 600))
    assert gate.wanted()  # between the two thresholds: it stays on
    gate.exact_frame(off * 0.9, (800, 600))
    assert not gate.wanted()  # well under: off again
    gate.exact_frame(budget * 1.1, (800, 600))
    gate.exact_frame((budget + off) / 2, (400, 300))
    assert not gate.wanted()  # a resize measures again: that frame is in budget
    gate.forget()
    assert gate.on is None and not gate.wanted()
