"""The renderer's fast paths change no image: back-face culling of closed meshes, the
coherent triangle order, the cached matrices, and the flat (floor) program."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import viewer
from viewer import reference
from viewer.mesh import meshes
from viewer.mesh.analysis import coherent_order, encloses_volume
from viewer.reference import silhouette_mask
from viewer.renderer.policy import choose_policy
from viewer.renderer.uniforms import materials_dtype
from viewer.scene import MAX_LIGHTS, Light

from conftest import scene_id, shipped_scenes


def _mesh(name, smooth=True):
    return meshes.load_mesh(name, ".", smooth=smooth)


@pytest.mark.parametrize("name", ["builtin:cube", "builtin:icosphere3", "builtin:sphere_coarse"])
def test_closed_outward_meshes_enclose_volume(name):
    m = _mesh(name)
    assert encloses_volume(m.positions, m.indices)
    flat = _mesh(name, smooth=False)  # unwelded copies of every vertex: welded again by position
    assert encloses_volume(flat.positions, flat.indices)


def test_open_inverted_or_mixed_meshes_do_not():
    m = _mesh("builtin:icosphere2")
    assert not encloses_volume(m.positions, m.indices[1:])  # a hole
    assert not encloses_volume(m.positions, m.indices[:, ::-1])  # front faces inward
    plane = _mesh("builtin:plane_fine")
    assert not encloses_volume(plane.positions, plane.indices)
    # two pieces, the second inside out: a visible back face from outside, so no culling
    positions = np.vstack([m.positions, m.positions * 0.5 + 3.0])
    mixed = np.vstack([m.indices, m.indices[:, ::-1] + len(m.positions)])
    assert not encloses_volume(positions, mixed)
    both = np.vstack([m.indices, m.indices + len(m.positions)])
    assert encloses_volume(positions, both)
    # a doubled face (an edge used three times and more) is not a closed surface
    assert not encloses_volume(m.positions, np.vstack([m.indices, m.indices[:1]]))


def test_coherent_order_is_a_renumbering_of_the_same_triangles():
    m = _mesh("builtin:icosphere3")
    face_order, vertex_order, indices = coherent_order(m.positions, m.indices)
    assert sorted(face_order) == list(range(m.face_count))
    assert sorted(vertex_order) == list(range(m.vertex_count))
    np.testing.assert_array_equal(m.positions[vertex_order][indices], m.positions[m.indices[face_order]])


@pytest.mark.parametrize("path", shipped_scenes(), ids=scene_id)
def test_culling_changes_only_silhouette_pixels(headless, path):
    """Culled and unculled frames are equal but on silhouettes the reference marks, where the
    unculled GL can show a back face through the crack between two front faces' coverage
    (seen: one pixel of coloured_lights at full size, where the culled frame equals the reference)."""
    scene = viewer.load_scene(path)
    size = tuple(max(16, s // 2) for s in scene.render.size)
    renderer = headless.renderer
    culled = headless.render(scene, size=size).copy()
    with renderer.using(cull_closed_back_faces=False):
        plain = headless.render(scene, size=size).copy()
    differ = (culled != plain).any(axis=-1)
    if differ.any():
        ref, buffers = reference.render_buffers(scene, size=size)
        assert not (differ & ~silhouette_mask(buffers)).any()
        assert differ.mean() < 1e-3


def test_which_objects_are_culled(headless):
    scene = viewer.load_scene(shipped_scenes()[[scene_id(p) for p in shipped_scenes()].index("default")])
    plan = headless.renderer.prepare(scene, scene.render.size, flip_y=True)
    # both the torus and the sphere are closed, wound outwards and wholly beyond the near plane
    assert [cull for _, _, _, cull, _ in plan.draws] == [True, True]
    inside_out = scene.copy()
    inside_out.objects[0].scale = (-0.8, 0.8, 0.8)  # mirrored: still closed, front faces still out
    plan = headless.renderer.prepare(inside_out, scene.render.size, flip_y=True)
    assert [cull for _, _, _, cull, _ in plan.draws] == [True, True]


def test_eye_inside_a_closed_mesh_sees_its_back_faces(headless):
    """Inside a sphere every pixel shows a back face: culling there would blank the frame."""
    scene = viewer.scene_from_dict(
        {
            "render": {"size": [32, 24]},
            "camera": {"eye": [0.0, 0.0, 0.5]},
            "objects": [{"mesh": "builtin:icosphere3", "scale": 3.0}],
        }
    )
    img = headless.render(scene)
    assert (img[..., 3] == 1.0).all()
    ref = reference.render(scene)
    assert np.abs(img - ref).max() < 1e-3


def test_near_plane_cutting_a_closed_mesh_is_not_culled(headless):
    """The near plane slices the sphere open: its inside (back faces) shows through the cut."""
    scene = viewer.scene_from_dict(
        {
            "render": {"size": [32, 32]},
            "camera": {"eye": [0.0, 0.0, 1.05], "near": 0.2},
            "objects": [{"mesh": "builtin:icosphere3"}],
        }
    )
    plan = headless.renderer.prepare(scene, (32, 32), flip_y=True)
    assert not plan.draws[0][3]
    img = headless.render(scene)
    ref = reference.render(scene)
    assert (img[..., 3] == ref[..., 3]).mean() > 0.99


def test_cached_matrices_follow_scene_edits(headless, tiny_scene):
    first = headless.render(tiny_scene).copy()
    tiny_scene.camera.eye = (0.5, 0.3, 4.0)
    moved_camera = headless.render(tiny_scene).copy()
    tiny_scene.objects[0].translate = [0.3, 0.0, 0.0]  # a list: not hashable, drawn uncached
    moved_object = headless.render(tiny_scene).copy()
    tiny_scene.objects[0].translate = (0.3, 0.0, 0.0)
    again = headless.render(tiny_scene).copy()
    assert not np.array_equal(first, moved_camera) and not np.array_equal(moved_camera, moved_object)
    np.testing.assert_array_equal(moved_object, again)
    with viewer.HeadlessRenderer(ctx=headless.ctx) as fresh:  # no caches: the same pixels
        np.testing.assert_array_equal(fresh.render(tiny_scene), again)


def test_flat_program_is_the_constant_diffuse_colour_with_the_same_coverage(headless, tiny_scene):
    shaded = headless.render(tiny_scene).copy()
    flat = headless.render(tiny_scene, program="flat")
    np.testing.assert_array_equal(flat[..., 3], shaded[..., 3])
    covered = flat[..., 3] == 1.0
    kd = np.float32(tiny_scene.objects[0].material.kd)
    np.testing.assert_array_equal(flat[covered][:, :3], np.broadcast_to(kd, (covered.sum(), 3)))


def test_readback_into_a_given_array(headless, tiny_scene):
    out = np.full((48, 64, 4), -1.0, dtype=np.float32)
    assert headless.render(tiny_scene, out=out) is out
    np.testing.assert_array_equal(out, headless.render(tiny_scene))


def test_mirrored_closed_mesh_is_culled_and_still_matches_the_reference(headless):
    """A negative scale turns the winding round; the front face follows, so culling removes
    the far side, not the near one."""
    from frames import assert_frames_agree, frame_tolerance

    scene = viewer.scene_from_dict(
        {
            "render": {"size": [64, 48]},
            "lights": [{"type": "point", "position": [2.0, 2.0, 3.0]}],
            "objects": [
                {
                    "mesh": "builtin:sphere_coarse",
                    "scale": [-1.0, 1.0, 1.0],
                    "rotate": [20.0, 30.0, 0.0],
                    "material": {"kd": [0.8, 0.4, 0.2], "ks": 0.5},
                }
            ],
        }
    )
    plan = headless.renderer.prepare(scene, (64, 48), flip_y=True)
    assert plan.draws[0][3] and plan.draws[0][2] == "ccw"  # mirrored and flipped in y: ccw again
    gpu = headless.render(scene)
    ref, buffers = reference.render_buffers(scene)
    assert_frames_agree(gpu, ref, buffers, frame_tolerance(scene))


@pytest.mark.parametrize("path", shipped_scenes(), ids=scene_id)
def test_deferred_shading_gives_the_forward_image(headless, record_worst, path):
    """Deferred (G-buffer, then one lighting pass) against forward shading, every shipped scene
    forced through both. The lighting inputs are the same float32 values and the same
    shade_surface code, so only a compiler's different contraction of the arithmetic could
    separate them (llvmpipe: identical bits); 1e-6 of max(1, |L|) allows one or two roundings."""
    scene = viewer.load_scene(path)
    size = tuple(max(16, s // 2) for s in scene.render.size)
    renderer = headless.renderer
    features = viewer.derive_features(scene, shading="fragment")
    with renderer.using(deferred=True):
        if features.material_inputs:  # maps and vertex colours are not in the G-buffer: always forward
            assert not renderer.deferrable(scene, features, size)
            return
        assert renderer.deferrable(scene, features, size)
        deferred = headless.render(scene, size=size, features=features).copy()
    with renderer.using(deferred=False):
        forward = headless.render(scene, size=size, features=features).copy()
    np.testing.assert_array_equal(deferred[..., 3], forward[..., 3])
    error = (np.abs(deferred - forward) / np.maximum(1.0, np.abs(forward))).max()
    record_worst("deferred vs forward, / max(1, |L|)", error)
    assert error <= 1e-6


def test_deferred_shading_only_where_it_applies(headless):
    scene = viewer.load_scene(shipped_scenes()[[scene_id(p) for p in shipped_scenes()].index("many_lights")])
    renderer = headless.renderer
    size = scene.render.size  # 512 x 384 and 12,288 triangles: 1 per 16 pixels
    assert renderer.deferrable(scene, viewer.derive_features(scene), size)  # 16 lights, per fragment
    assert not renderer.deferrable(scene, viewer.derive_features(scene, shading="vertex"), size)
    assert not renderer.deferrable(scene, viewer.derive_features(scene, uber=True), size)
    assert not renderer.deferrable(scene, viewer.derive_features(scene), (2048, 2048))  # large triangles
    scene.lights = scene.lights[:2]
    assert not renderer.deferrable(scene, viewer.derive_features(scene), size)  # two lights: forward pays
    # The Materials block holds every slot's shading frame (a position per point light): past the
    # GL's block size limit (64 KiB on llvmpipe: 60 point lights) the frame goes forward.
    limit = int(headless.ctx.info["GL_MAX_UNIFORM_BLOCK_SIZE"])
    largest = max(n for n in range(1, MAX_LIGHTS + 1) if materials_dtype(n).itemsize <= limit)
    assert largest < MAX_LIGHTS
    with renderer.using(deferred=True):
        for count, fits in ((largest, True), (largest + 1, False)):
            scene.lights = [Light(type="point", position=(float(i), 1.0, 3.0)) for i in range(count)]
            assert renderer.deferrable(scene, viewer.derive_features(scene), size) == fits, count


def test_shaders_from_another_folder_are_always_drawn_forward(gl_ctx, tmp_path):
    """An edited mesh.frag knows nothing of the G-buffer pass: a --shader-dir that changes a
    file the lighting reads means forward (an unchanged copy, e.g. just ejected, does not)."""
    import shutil

    from viewer import resources
    from viewer.renderer import Renderer

    for name in ("mesh.vert", "mesh.frag", "lighting.glsl", "frame.glsl", "material.glsl", "texture.glsl"):
        shutil.copy(f"{resources.shader_dir()}/{name}", tmp_path / name)
    scene = viewer.load_scene(shipped_scenes()[[scene_id(p) for p in shipped_scenes()].index("many_lights")])
    features = viewer.derive_features(scene)
    always = replace(choose_policy(gl_ctx), deferred=True)
    copy = Renderer(gl_ctx, str(tmp_path), always)
    assert copy.deferrable(scene, features, scene.render.size)  # an unchanged copy: every fast path
    copy.release()
    with open(tmp_path / "mesh.frag", "a") as fh:
        fh.write("// edited\n")
    elsewhere, shipped = Renderer(gl_ctx, str(tmp_path), always), Renderer(gl_ctx, policy=always)
    assert shipped.deferrable(scene, features, scene.render.size)
    assert not elsewhere.deferrable(scene, features, scene.render.size)
    with viewer.HeadlessRenderer(ctx=gl_ctx, shader_dir=str(tmp_path), size=(64, 48), policy=always) as r:
        assert r.render(scene)[..., 3].any()  # drawn (forward), no deferred.* needed in that folder
    elsewhere.release()
    shipped.release()
