"""Hard cases on both renderers: tests/scenes/hard/*.toml, and cases built in code.

For every scene, specular model and shading mode: no non-finite pixel in either renderer;
coverage differs only on silhouettes; every other pixel agrees within frames.hard_tolerance,
relative to max(1, |L_ref|, the radiance reaching the pixel), except "singular" pixels whose
value float32 rounding alone decides (frames.compare_hard says which and why): those must
still be finite and within the bounds the guards set.
"""

from __future__ import annotations

import os
import re
from dataclasses import replace

import numpy as np
import pytest

import viewer
from viewer import reference
from viewer.bench.distance import telephoto_scene
from viewer.errors import SceneError
from viewer.mesh.meshes import Mesh
from viewer.reference import lighting as L
from viewer.scene import Light

from conftest import ROOT
from frames import assert_frames_agree, compare, compare_hard, frame_tolerance, hard_tolerance, surface_samples

HARD = os.path.join(ROOT, "tests", "scenes", "hard")
HARD_SCENES = sorted(f[:-5] for f in os.listdir(HARD) if f.endswith(".toml"))
REJECTED = os.path.join(HARD, "rejected")

# Variants where every pixel is singular, by construction: the lights lie in the lit faces'
# planes (n.l = 0 exactly), where Blinn's S = 0-for-n.l<=0 step makes S rounding noise; and
# Gouraud with a light at a vertex of every visible triangle (F_att and l at that vertex are noise).
ALL_SINGULAR = {
    ("light_on_surface", "blinn", "fragment"),
    ("light_on_surface", "blinn", "vertex"),
    ("light_above_surface", "blinn", "fragment"),
    ("light_above_surface", "blinn", "vertex"),
    ("light_at_vertex", "blinn", "fragment"),
    ("light_at_vertex", "blinn", "vertex"),
    ("light_at_vertex", "phong", "vertex"),
}
# Elsewhere singular pixels are rare: at most this share of the compared ones (measured: 1.8%,
# grazing_light under Blinn and Gouraud, where +-1e-6 grazing lights put whole triangles near n.l = 0).
SINGULAR_SHARE_LIMIT = 0.05
COVERAGE_MISMATCH_LIMIT = 0.005


def load_hard(name):
    return viewer.load_scene(os.path.join(HARD, name + ".toml"))


def value_bound(scene) -> float:
    """The largest value the guards allow: F_eye,max (k_a L_a + sum_i L_i F_att,max (k_d + k_s)),
    F_att,max = 1/max(F0, ATTENUATION_DENOMINATOR_MIN) (the cap); k_s bounds S (<= 1)."""

    def f_max(att):
        return 1.0 / max(att.polynomial()[0], L.ATTENUATION_DENOMINATOR_MIN)

    m = [o.material for o in scene.objects]
    ambient = max(max(x.ka) for x in m) * max(scene.ambient)
    reflect = max(max(x.kd) + max(x.ks) for x in m)
    lights = sum(max(x.radiance) * (f_max(x.attenuation) if x.type == "point" else 1.0) for x in scene.active_lights)
    return f_max(scene.eye_attenuation) * (ambient + lights * reflect)


def check_pair(gpu, ref, buffers, surface, scene, specular):
    assert np.isfinite(gpu).all(), f"GPU: {(~np.isfinite(gpu)).sum()} non-finite values"
    assert np.isfinite(ref).all(), f"reference: {(~np.isfinite(ref)).sum()} non-finite values"
    coverage = compare(gpu, ref, buffers, 0.0)
    assert coverage.coverage_mismatch_off_silhouette == 0
    assert coverage.coverage_mismatch <= COVERAGE_MISMATCH_LIMIT
    c = compare_hard(gpu, ref, buffers, surface, hard_tolerance(scene), specular)
    assert c.worst_margin <= 1.0, (
        f"error {c.worst_error:.3g} at {c.worst_pixel} is {c.worst_margin:.3g} x its tolerance: "
        f"gpu {gpu[c.worst_pixel]}, ref {ref[c.worst_pixel]}"
    )
    covered = (gpu[..., 3] > 0) & (ref[..., 3] > 0)
    bound = value_bound(scene) * (1.0 + 1e-5)
    for image in (gpu, ref):
        values = image[..., :3][covered]
        assert values.min() >= 0.0 and values.max() <= bound, (values.min(), values.max(), bound)
    return c


@pytest.mark.parametrize("shading", ["fragment", "vertex"])
@pytest.mark.parametrize("specular", ["phong", "blinn"])
@pytest.mark.parametrize("name", HARD_SCENES)
def test_hard_scene_gpu_matches_reference(headless, record_worst, name, specular, shading):
    scene = load_hard(name)
    size = scene.render.size
    gpu = headless.render(scene, specular=specular, shading=shading)
    ref, buffers = reference.render_buffers(scene, specular=specular, shading=shading)
    c = check_pair(gpu, ref, buffers, surface_samples(scene, size, shading), scene, specular)
    record_worst("GPU vs reference, / max(1, |ref|, radiance)", c.worst_error)
    record_worst("error / its pixel's tolerance", c.worst_margin)
    if (name, specular, shading) not in ALL_SINGULAR:
        assert c.compared >= 100, f"only {c.compared} pixels compared"
        assert c.singular <= SINGULAR_SHARE_LIMIT * c.compared, f"{c.singular} singular pixels"


# -- what the guards must produce ------------------------------------------------------------


@pytest.mark.parametrize("shading", ["fragment", "vertex"])
def test_light_behind_surface_adds_nothing(headless, shading):
    """Only k_a L_a = 0.05, also for Phong where v.r > 0 (the leak the n.l <= 0 guard stops)."""
    scene = load_hard("behind_light")
    surface = surface_samples(scene, scene.render.size)
    view, obj = scene.camera.view_matrix(), scene.objects[0]
    origin = (view @ obj.model_matrix() @ np.append(obj.geometry.center, 1.0))[:3]  # of surface.p
    light = (view @ np.append(scene.lights[0].position, 1.0))[:3] - origin
    p, n = surface.p[surface.covered], L.safe_normalize(surface.n[surface.covered], np.zeros(3))
    l = L.safe_normalize(light - p, n)
    v = L.safe_normalize(-origin - p, n)
    leak = (L.dot(n, l) < 0) & (L.dot(v, L.reflect_light(n, l)) > 0.1)
    assert leak.mean() > 0.2, "the scene should have pixels where an unguarded Phong would leak"
    for image in (headless.render(scene, shading=shading), reference.render(scene, shading=shading)):
        lit = image[..., :3][image[..., 3] > 0]
        # float32: 0.5 * 0.1 rounds to 0.05 within 1e-8; Gouraud interpolation adds one rounding.
        np.testing.assert_allclose(lit, 0.05, atol=2e-8)


def test_opposite_light_and_view_add_nothing(headless):
    """l = -v (a directional light shining at the eye, a point light behind the sphere): n.l < 0
    wherever n.v > 0, so only ambient, including the silhouettes where h is undefined."""
    scene = load_hard("opposite_light_view")
    for image in (headless.render(scene), reference.render(scene)):
        lit = image[..., :3][image[..., 3] > 0]
        np.testing.assert_allclose(lit, 0.02, atol=2e-8)


def test_zero_shininess_adds_ks_on_the_whole_lit_side(headless):
    """0^0 = 1: S = k_s wherever n.l > 0, nothing behind the terminator."""
    scene = load_hard("shininess_zero")
    bright, dark = scene.copy(), scene.copy()
    bright.objects[0].material.kd = (0.0, 0.0, 0.0)
    dark.objects[0].material.kd = dark.objects[0].material.ks = (0.0, 0.0, 0.0)
    for render in (headless.render, reference.render):
        only_specular = render(bright)[..., :3] - render(dark)[..., :3]
        values = only_specular[render(bright)[..., 3] > 0]
        lit = values.max(axis=-1) > 1e-3
        assert 0.2 < lit.mean() < 0.8
        np.testing.assert_allclose(values[lit], 0.4, atol=1e-6)  # k_s, one float32 rounding
        np.testing.assert_allclose(values[~lit], 0.0, atol=1e-6)


def test_mirrored_objects_are_lit_outside(headless):
    """Mirrored objects (negative scales, winding reversed) with the light mirrored too render the
    mirror image of the unmirrored scene: front faces stay front, and the outside is lit."""

    def scene(mirror):
        sign = -1.0 if mirror else 1.0
        objects = [
            {"mesh": "builtin:sphere_coarse", "translate": [0.0, 0.6, 0.0], "scale": [0.7 * sign, 0.7, 0.7]},
            {
                "mesh": "builtin:torus",
                "translate": [0.0, -0.6, -1.0],
                "rotate": [60.0, 0.0, 0.0],
                "scale": [0.6 * sign, 0.6, 0.6],
            },
            # diag(-1, -1, -1) = mirror in x after a half turn about x
            {
                "mesh": "builtin:cube",
                "smooth": False,
                "translate": [0.0, 0.0, -3.0],
                "rotate": [20.0, 0.0, 0.0] if mirror else [200.0, 0.0, 0.0],
                "scale": -0.4 if mirror else 0.4,
            },
        ]
        return viewer.scene_from_dict(
            {
                "render": {"size": [64, 64]},
                "camera": {"eye": [0.0, 1.0, 4.5]},
                "lights": [{"type": "point", "position": [2.0 * sign, 2.0, 3.0], "attenuation": "none"}],
                "objects": [dict(o, material={"kd": [0.8, 0.4, 0.2], "ks": 0.5, "shininess": 16.0}) for o in objects],
            }
        )

    plain, mirrored = scene(False), scene(True)
    _, buffers = reference.render_buffers(plain)
    assert buffers["front"][buffers["object"] >= 0].all(), "closed meshes seen from outside: front faces only"
    _, mirrored_buffers = reference.render_buffers(mirrored)
    assert mirrored_buffers["front"][mirrored_buffers["object"] >= 0].all()
    for render in (headless.render, reference.render):
        c = compare(render(mirrored)[:, ::-1].copy(), render(plain), buffers, 0.0)
        # The same surfaces, mirrored: float32 rounding differs, and at edges the rasteriser's
        # tie rule may pick the other triangle (smooth normals agree there to ~1e-6).
        assert c.interior_pixels > 100 and c.interior_max_error <= 3e-5, c
        assert c.coverage_mismatch_off_silhouette == 0


def test_eye_inside_sees_lit_back_faces(headless):
    scene = load_hard("eye_inside")
    _, buffers = reference.render_buffers(scene)
    covered = buffers["object"] >= 0
    assert covered.all() and not buffers["front"][covered].any()
    for image in (headless.render(scene), reference.render(scene)):
        assert image[..., :3].max() > 0.3, "the inside is lit (normals turned towards the eye)"


def _moved(scene, scale=1.0, offset=(0.0, 0.0, 0.0)):
    """The same scene scaled about the origin, then moved: camera, lights and objects alike."""
    out = scene.copy()
    offset = np.asarray(offset)
    cam = out.camera
    out.camera = replace(
        cam,
        eye=tuple(np.multiply(cam.eye, scale) + offset),  # at once: far > near throughout
        target=tuple(np.multiply(cam.target, scale) + offset),
        near=cam.near * scale,
        far=cam.far * scale,
    )
    for light in out.lights:
        light.position = tuple(np.multiply(light.position, scale) + offset)
    for obj in out.objects:
        obj.scale = tuple(np.multiply(obj.scale, scale))
        obj.translate = tuple(np.multiply(obj.translate, scale) + offset)
    return out


@pytest.mark.parametrize("case", ["tiny", "far_translate", "far_vertices"])
def test_scale_and_position_do_not_change_the_image(headless, case):
    """Tiny (1e-4 units) and far (1e5 from the origin) scenes render as their unit-size,
    centred twins do: lighting in view space, meshes stored relative to their centre."""
    scene = load_hard(case)
    scene.ambient = (0.0, 0.0, 0.0)  # ambient does not scale with F_att: leave it out
    if case == "tiny":
        twin, factor = _moved(scene, scale=1e4), 1e4**4  # F_att and F_eye are 1/d^2: x 1e8 each
    elif case == "far_translate":
        twin, factor = _moved(scene, offset=(-1e5, -1e5, -1e5)), 1.0
    else:  # the offset is in the mesh, not the transform
        twin = _moved(scene, offset=(-1e5, -1e5, -1e5))
        twin.objects[0].translate = (0.0, 0.0, 0.0)
        g = scene.objects[0].geometry
        twin.objects[0].geometry = Mesh(g.positions - 1e5, g.normals, g.indices)
        factor = 1.0
    ref, buffers = reference.render_buffers(twin)
    surface = surface_samples(twin, twin.render.size)
    for render in (headless.render, reference.render):
        a, b = render(scene), render(twin)
        a[..., :3] /= np.float32(factor)
        c = check_pair(a, b, buffers, surface, twin, "blinn")
        assert c.compared > 500


def test_many_bright_lights_stay_finite_and_clamp_in_the_png(headless, tmp_path):
    from PIL import Image

    from viewer.io.images import write_png
    from viewer.tonemap import display_pixels

    scene = load_hard("many_lights")
    assert len(scene.lights) == 64
    gpu = headless.render(scene)
    assert np.isfinite(gpu).all() and gpu[..., :3].max() > 100.0  # far above 1: HDR kept
    write_png(tmp_path / "hdr.png", gpu)
    png = np.asarray(Image.open(tmp_path / "hdr.png"))
    over = gpu[..., :3] >= 1.0
    assert over.mean() > 0.1 and (png[over] == 255).all()
    np.testing.assert_array_equal(png, display_pixels(np.clip(gpu[..., :3], 0.0, 1.0)))


# -- degenerate normals built in code ---------------------------------------------------------


def _sphere_scene(mesh, smooth_name="builtin:sphere_coarse"):
    scene = viewer.scene_from_dict(
        {
            "render": {"size": [64, 64]},
            "lights": [{"type": "point", "position": [2.0, 1.5, 3.0], "attenuation": "none"}],
            "objects": [{"mesh": smooth_name, "material": {"kd": [0.8, 0.5, 0.3], "ks": 0.4, "shininess": 8.0}}],
        }
    )
    if mesh is not None:
        scene.objects[0].geometry = mesh
    return scene


@pytest.mark.parametrize("specular", ["phong", "blinn"])
def test_zero_length_normals_fall_back_to_the_facing_face_normal(headless, specular):
    """All vertex normals zero: every fragment's interpolated normal is zero, and both renderers
    use the triangle's normal turned towards the eye, i.e. flat shading."""
    flat = _sphere_scene(None)
    flat.objects[0].smooth = False
    flat.objects[0].geometry = viewer.mesh.meshes.load_mesh("builtin:sphere_coarse", ".", smooth=False)
    g = flat.objects[0].geometry
    zero = _sphere_scene(Mesh(g.positions, np.zeros_like(g.normals), g.indices))
    ref, buffers = reference.render_buffers(flat, specular=specular)
    for render in (headless.render, reference.render):
        a, b = render(zero, specular=specular), render(flat, specular=specular)
        assert np.isfinite(a).all()
        c = compare(a, b, buffers, 0.0)
        # The GPU takes the face normal from dFdx/dFdy of the float32 position (~1e-5 rad off at
        # this pixel spacing), the reference from the corners: same value to ~1e-5.
        assert c.interior_max_error <= 3e-5 and c.interior_pixels > 500, c
    both = compare(headless.render(zero, specular=specular), reference.render(zero, specular=specular), buffers, 0.0)
    assert both.interior_max_error <= 3e-5


@pytest.mark.parametrize("factor", ["random", 1e-12, 1e12])
def test_non_unit_normals(headless, factor):
    """Vertex normals of lengths 0.5 to 2: renormalised per fragment in both renderers. (Lengths
    further apart make the interpolated direction swing faster with the barycentrics: at 0.1 to 10
    the GPU's rounding of them moves the lighting by 2.4e-5.) A common factor (1e-12 or 1e12: |n|^2
    stays within float32 and above MIN_LENGTH_SQUARED) changes nothing."""
    base = _sphere_scene(None, "builtin:sphere")
    g = base.objects[0].geometry
    rng = np.random.default_rng(5)
    scale = np.exp(rng.uniform(np.log(0.5), np.log(2.0), (len(g.normals), 1))) if factor == "random" else factor
    scene = _sphere_scene(Mesh(g.positions, g.normals * scale, g.indices), "builtin:sphere")
    surface = surface_samples(scene, scene.render.size)
    ref, buffers = reference.render_buffers(scene)
    check_pair(headless.render(scene), ref, buffers, surface, scene, "blinn")
    if factor != "random":
        for render in (headless.render, reference.render):
            assert compare(render(scene), render(base), buffers, 0.0).interior_max_error <= 1e-6


# -- far and telephoto cameras ----------------------------------------------------------------
# The measured family: a unit sphere, shininess 200, a 1/d^2 light, the camera at D on z with the
# sphere filling the frame, near = D - 2, far = D + 2, 256 x 256 (viewer.bench.distance; the
# table in docs/stability.md). Lighting in shading coordinates centred on the object keeps every
# D within the suite's frame tolerance for ordinary scenes; in view space it fails from 1e4 on.

TELEPHOTO_DISTANCES = (10.0, 1e3, 1e4, 1e5, 1e6, 1e7)


@pytest.mark.parametrize("shading", ["fragment", "vertex"])
@pytest.mark.parametrize("specular", ["phong", "blinn"])
@pytest.mark.parametrize("distance", TELEPHOTO_DISTANCES)
def test_telephoto_frames_meet_the_frame_tolerance(headless, distance, specular, shading):
    scene = telephoto_scene(distance, specular, shading)
    ref, buffers = reference.render_buffers(scene)
    c = assert_frames_agree(headless.render(scene), ref, buffers, frame_tolerance(scene), min_interior=20000)
    if distance >= 1e4:  # the same frame with lighting in view space: the test can fail
        with headless.renderer.using(shading_origin="eye"):
            view_space = compare(headless.render(scene), ref, buffers, frame_tolerance(scene))
        assert view_space.interior_max_error > frame_tolerance(scene) > c.interior_max_error


@pytest.mark.parametrize("name", ["telephoto_1e5", "telephoto_1e7", "telephoto_far_scene"])
def test_telephoto_hard_scenes_fail_with_view_space_lighting(headless, name):
    """The hard telephoto scenes can fail: lit in view space, they miss hard_tolerance by far."""
    scene = load_hard(name)
    ref, buffers = reference.render_buffers(scene)
    with headless.renderer.using(shading_origin="eye"):
        gpu = headless.render(scene)
    c = compare_hard(
        gpu, ref, buffers, surface_samples(scene, scene.render.size), hard_tolerance(scene), scene.render.specular
    )
    assert c.worst_margin > 10.0


def test_far_scene_keeps_its_depth_order(headless):
    """Sphere in front of a torus, 1e7 from the eye and 3.7e6 from the origin: the same pixels
    show the sphere in both renderers (depth composed in float64, rounded once)."""
    scene = load_hard("telephoto_far_scene")
    _, buffers = reference.render_buffers(scene)
    sphere = buffers["object"] == 0
    torus_behind = buffers["object"] == 1
    assert sphere.sum() > 300 and torus_behind.sum() > 300
    only_sphere, only_torus = scene.copy(), scene.copy()
    only_sphere.objects, only_torus.objects = scene.objects[:1], scene.objects[1:]
    both = headless.render(scene)
    alone = headless.render(only_sphere)
    torus = headless.render(only_torus)
    # Wherever the sphere covers, the frame is the sphere's; the torus shows only around it.
    inside = sphere & ~reference.silhouette_mask(buffers)
    np.testing.assert_array_equal(both[inside], alone[inside])
    assert (torus[..., 3][inside] > 0).sum() > 100  # the torus really is behind those pixels


@pytest.mark.parametrize("name", ["telephoto_far_scene", "telephoto_light_between"])
def test_deferred_telephoto_frames_are_the_forward_ones(headless, name):
    """Deferred shading keeps each object's shading frame by slot: the far scene's two objects
    (two origins) and a light between eye and object come out as forward shading draws them
    (1e-6 of max(1, |L|): one or two roundings, as tests/test_render_paths.py allows)."""
    scene = load_hard(name)
    features = viewer.derive_features(scene)
    renderer = headless.renderer
    with renderer.using(deferred=True):
        assert renderer.deferrable(scene, features, scene.render.size)
        deferred = headless.render(scene, features=features).copy()
    with renderer.using(deferred=False):
        forward = headless.render(scene, features=features).copy()
    np.testing.assert_array_equal(deferred[..., 3], forward[..., 3])
    assert (np.abs(deferred - forward) / np.maximum(1.0, np.abs(forward))).max() <= 1e-6


def _far_scene_pixel():
    """The far scene, its reference frame, and an interior pixel (row, column) on the sphere."""
    scene = load_hard("telephoto_far_scene")
    ref, buffers = reference.render_buffers(scene)
    interior = (buffers["object"] == 0) & ~reference.silhouette_mask(buffers)
    rows, cols = np.nonzero(interior)
    return scene, ref, (int(rows[len(rows) // 3]), int(cols[len(cols) // 3]))


def test_picking_agrees_with_the_far_frame(headless):
    """A click on the far scene reports the radiance both renderers put in that pixel."""
    from viewer.app.input.picking import pick, surface_report
    from viewer.features import derive_features

    scene, ref, (row, col) = _far_scene_pixel()
    hit = pick(scene, scene.camera, scene.render.size, (col + 0.5, row + 0.5))
    assert hit is not None and hit.object_index == 0
    report = surface_report(scene, scene.camera, hit, derive_features(scene))
    np.testing.assert_allclose(report.radiance, ref[row, col, :3], rtol=2e-7, atol=0)  # ref: stored as float32
    gpu = headless.render(scene)
    assert np.abs(gpu[row, col, :3] - report.radiance).max() <= hard_tolerance(scene)


def test_vector_overlay_starts_at_the_picked_pixel_far_away(gl_ctx):
    """The overlay's segments (world space, 3.7e6 from the origin, 1e7 from the eye) are drawn
    where the frame shows the point they start at: within a pixel of the clicked one."""
    from viewer.app.gl.pieces import LineOverlay
    from viewer.app.input.picking import pick
    from viewer.renderer.gl_helpers import FloatTarget

    scene, _, (row, col) = _far_scene_pixel()
    width, height = scene.render.size
    hit = pick(scene, scene.camera, (width, height), (col + 0.5, row + 0.5))
    camera = scene.camera
    pixel = 2.0 * np.linalg.norm(np.subtract(camera.eye, hit.point)) * np.tan(np.radians(camera.fov_y) / 2) / height
    up = camera.view_matrix()[1, :3] * 2.0 * pixel  # a segment two pixels long, upwards
    segment = np.array([[*hit.point, 1.0, 1.0, 1.0, 1.0], [*(hit.point + up), 1.0, 1.0, 1.0, 1.0]])
    target, lines = FloatTarget(gl_ctx, (width, height)), LineOverlay(gl_ctx)
    try:
        target.draw.use()
        target.draw.clear(0.0, 0.0, 0.0, 0.0)
        gl_ctx.viewport = (0, 0, width, height)
        lines.draw(segment, scene.camera.projection_matrix(width / height) @ scene.camera.view_matrix())
        lit = np.argwhere(target.read()[::-1, :, 3] > 0)  # GL rows bottom-up: flip to image rows
    finally:
        lines.release()
        target.release()
    distance = np.abs(lit - (row, col)).max(axis=1)
    assert len(lit) and distance.min() <= 1 and distance.max() <= 3, (lit, (row, col))


# -- refused, or handled, never NaN ------------------------------------------------------------


@pytest.mark.parametrize("path", sorted(os.listdir(REJECTED)))
def test_rejected_scenes_name_the_field(path):
    full = os.path.join(REJECTED, path)
    with open(full) as fh:
        expected = re.match(r"# expect: (.*)", fh.readline()).group(1)
    with pytest.raises(SceneError) as info:
        viewer.load_scene(full)
    assert str(info.value).startswith(f"{full}: {expected}"), str(info.value)


def test_camera_without_orientation_built_in_code_is_refused(headless):
    scene = _sphere_scene(None)
    for eye, target, up, field in (
        ((0, 4, 0), (0, 0, 0), (0, 1, 0), "camera.up"),
        ((1, 2, 3), (1, 2, 3), (0, 1, 0), "camera.target"),
        ((0, 0, 4), (0, 0, 0), (0, 0, 0), "camera.up"),
    ):
        with pytest.raises(SceneError, match=field):  # refused when set (viewer/rules.py) ...
            scene.camera = replace(scene.camera, eye=eye, target=target, up=up)
        for name, value in (("eye", eye), ("target", target), ("up", up)):  # ... and, set past the rules,
            object.__setattr__(scene.camera, name, value)  # when rendered
        for render in (headless.render, reference.render):
            with pytest.raises(SceneError, match=field):
                render(scene)


def test_zero_direction_light_built_in_code_adds_nothing(headless):
    """The loader and the rules refuse it; a light that got one past them gets l = 0 (n.l = 0: no light), not NaN."""
    scene = _sphere_scene(None)
    without = scene.copy()
    with pytest.raises(SceneError, match="^direction: must not be the zero vector"):
        Light(type="directional", direction=(0.0, 0.0, 0.0))  # code is refused too (viewer/rules.py) ...
    light = Light(type="directional", intensity=5.0)
    object.__setattr__(light, "direction", (0.0, 0.0, 0.0))  # ... so the renderers' guard is tested past the rules
    scene.lights.append(light)
    for render in (headless.render, reference.render):
        image = render(scene)
        assert np.isfinite(image).all()
        # Reference: + 0.0 exactly. GPU: another program (one more light), same value to rounding.
        np.testing.assert_allclose(image, render(without), atol=1e-6, rtol=0)
