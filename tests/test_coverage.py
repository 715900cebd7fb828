"""The triangles of a frame that can cover a sample (viewer/renderer/coverage.py, the C pass of
viewer/mesh/_mesh_kernels/coverage.c): the pass follows its definition, never drops a triangle whose
box reaches a sample centre, and frames drawn from what it keeps equal the whole mesh's, pixel
for pixel, in the hard cases (near plane, eye inside, far from the origin, mirrored, deferred).
"""

from __future__ import annotations

import os
from dataclasses import replace

import numpy as np
import pytest

import viewer
from viewer import resources
from viewer.bench.speed.bigmesh import torus_arrays
from viewer.io.ply import write_binary_ply
from viewer.mesh import analysis as mesh_analysis
from viewer.renderer import coverage
from viewer.renderer.policy import HARDWARE, SOFTWARE
from viewer.scene import Camera
from viewer.transforms import look_at, perspective

SIZE = (97, 61)  # odd and not square: both axes' sample rules are seen


def _frame_matrix(eye=(0.0, 1.6, 3.2), target=(0.0, 0.0, 0.0), fov=40.0, size=SIZE, near=0.1):
    return perspective(fov, size[0] / size[1], near, 100.0) @ look_at(eye, target, (0.0, 1.0, 0.0))


def _by_definition(positions, center, order, indices, mvp, size, front, extent):
    """covering_triangles' rule in NumPy, in the C pass's order of operations (float64, the
    positions the GL sees rounded to float32 first; error_bound's constants as coverage.c
    states them)."""
    rows = positions if order is None else positions[order]
    q = (rows.astype(np.float64) - np.asarray(center, np.float64)).astype(np.float32).astype(np.float64)
    m = np.asarray(mvp, np.float64)
    clip = [((m[r, 0] * q[:, 0] + m[r, 1] * q[:, 1]) + m[r, 2] * q[:, 2]) + m[r, 3] for r in (0, 1, 3)]
    width, height = float(size[0]), float(size[1])
    half, rounding = 0.5 * max(width, height), 10.0 / 16777216.0
    d = [rounding * ((abs(m[r, 0]) + abs(m[r, 1]) + abs(m[r, 2])) * extent + abs(m[r, 3])) for r in range(4)]
    snap = 1.0 / 64.0  # the wrapper's default
    bound = (snap + 4.0 * half / 4194304.0, 4.0 * half * max(d[0], d[1]), 4.0 * half * d[3], 2.0 * half / 8388608.0)
    with np.errstate(all="ignore"):
        w = clip[2]
        inv_w = 1.0 / w
        nx, ny = clip[0] * inv_w, clip[1] * inv_w
        x, y = (nx + 1.0) * (0.5 * width), (ny + 1.0) * (0.5 * height)
        n, a = np.maximum(np.abs(nx), np.abs(ny)), np.maximum(np.abs(x), np.abs(y))
        e = bound[0] + (bound[1] + n * bound[2]) * inv_w + n * bound[3] + a * (5.0 / 8388608.0)
        unsafe = ~(w > 2.0 * d[3]) | ~(e < np.inf) | ~(a < np.inf)
        first_k = np.clip(np.ceil((x - e) + 0.5) - 1, 0, width)
        last_k = np.clip(np.floor((x + e) + 0.5) - 1, -1, width - 1)
        first_l = np.clip(np.ceil((y - e) + 0.5) - 1, 0, height)
        last_l = np.clip(np.floor((y + e) + 0.5) - 1, -1, height - 1)
        first_k[unsafe], first_l[unsafe], last_k[unsafe], last_l[unsafe] = 0, 0, width - 1, height - 1
        behind = w < -2.0 * d[3]
        xs, ys = x.astype(np.float32).astype(np.float64), y.astype(np.float32).astype(np.float64)
        es = (e * 1.0001).astype(np.float32).astype(np.float64)
        es[unsafe] = np.inf
        xs[unsafe] = ys[unsafe] = 0.0
    t = indices.astype(np.int64)
    keep = (first_k[t].min(1) <= last_k[t].max(1)) & (first_l[t].min(1) <= last_l[t].max(1)) & ~behind[t].all(1)
    if front:
        with np.errstate(all="ignore"):
            u1, v1 = xs[t[:, 1]] - xs[t[:, 0]], ys[t[:, 1]] - ys[t[:, 0]]
            u2, v2 = xs[t[:, 2]] - xs[t[:, 0]], ys[t[:, 2]] - ys[t[:, 0]]
            eps = es[t].max(1)
            slack = 2.0 * (2.0 * eps * (((np.abs(u1) + np.abs(v1)) + np.abs(u2)) + np.abs(v2)) + 8.0 * eps * eps)
            keep &= ~(front * (u1 * v2 - u2 * v1) < -slack)
    return indices[keep]


def _extent(positions, center):
    """The largest |q| as covering_triangles takes it: the bounds less the centre in float64."""
    lo, hi, center = positions.min(0), positions.max(0), np.asarray(center, np.float64)
    return float(np.max(np.abs([np.subtract(lo, center), np.subtract(hi, center)]))) * (1.0 + 2.0**-20)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("rings", [64, 384])  # 2k rows in this thread; 74k rows (147k faces) in two
def test_the_pass_follows_its_definition(dtype, rings):
    positions, faces = torus_arrays(rings, rings // 2)
    positions = positions.astype(dtype) + dtype(0.25)
    center = positions.mean(0)
    order = np.random.default_rng(1).permutation(len(positions))
    renumbered = np.argsort(order)[faces].astype(np.uint32)  # faces in the ids of the rows
    # outside; beside the tube; inside the ring, part of the torus behind the eye
    for eye, front in (((0.0, 1.6, 3.2), 1), ((0.4, 0.2, 1.4), -1), ((0.0, 0.1, 0.5), 0)):
        mvp = _frame_matrix(eye) @ np.array(
            [[1, 0, 0, center[0]], [0, 1, 0, center[1]], [0, 0, 1, center[2]], [0, 0, 0, 1.0]]
        )
        extent = _extent(positions, center)
        for rows, ids, name in ((order, renumbered, "ordered rows"), (None, faces.astype(np.uint32), "own rows")):
            ours = mesh_analysis.covering_triangles(
                positions, center, rows, ids, mvp, SIZE, front, bounds=(positions.min(0), positions.max(0))
            )
            expected = _by_definition(positions, center, rows, ids, mvp, SIZE, front, extent)
            np.testing.assert_array_equal(ours, expected, err_msg=f"{name}, eye {eye}, front {front}")
        assert 0 < len(ours) < len(faces), "the frame keeps some triangles and drops others"


def test_no_triangle_reaching_a_sample_is_dropped_and_the_rest_are():
    """Dropped: the float64 box of the triangle, grown by 1/64 pixel (the pass's smallest
    margin), holds no sample centre. Kept where the box grown by 0.05 pixel holds none: only
    triangles the pass's bounds (here under 0.03 pixel) leave in doubt."""
    positions, faces = torus_arrays(192, 96)
    mvp = _frame_matrix()
    kept = mesh_analysis.covering_triangles(positions, (0.0, 0.0, 0.0), None, faces.astype(np.uint32), mvp, SIZE)
    clip = np.c_[positions, np.ones(len(positions))] @ mvp.T
    window = (clip[:, :2] / clip[:, 3:] + 1.0) * 0.5 * np.array(SIZE)

    def reaches(margin):
        lo, hi = window[faces].min(1) - margin, window[faces].max(1) + margin
        first, last = np.ceil(lo - 0.5), np.floor(hi - 0.5)
        return (np.maximum(first, 0) <= np.minimum(last, np.array(SIZE) - 1)).all(1)

    kept_rows = {tuple(t) for t in kept.tolist()}
    kept_mask = np.array([tuple(t) in kept_rows for t in faces.tolist()])
    assert not (reaches(1.0 / 64.0) & ~kept_mask).any(), "a triangle near a sample centre was dropped"
    assert not (kept_mask & ~reaches(0.05)).any(), "a triangle far from every sample centre was kept"
    assert kept_mask.mean() < 0.7, "at 4 faces a pixel, most triangles miss every sample centre"


def test_bad_ids_and_frames_are_refused():
    positions, faces = torus_arrays(8, 4)
    ids = faces.astype(np.uint32)
    mvp = _frame_matrix()
    bad = ids.copy()
    bad[5, 1] = len(positions)
    with pytest.raises(ValueError, match="face 5"):
        mesh_analysis.covering_triangles(positions, (0, 0, 0), None, bad, mvp, SIZE)
    order = np.arange(len(positions))
    order[3] = -1
    with pytest.raises(ValueError, match="row 3"):
        mesh_analysis.covering_triangles(positions, (0, 0, 0), order, ids, mvp, SIZE)
    for size in ((0, 10), (10, mesh_analysis.COVERING_MAX_FRAME + 1)):
        with pytest.raises(ValueError, match="frame size"):
            mesh_analysis.covering_triangles(positions, (0, 0, 0), None, ids, mvp, size)
    for front, snap in ((2, 1.0 / 64.0), (1, -1.0), (0, float("nan"))):
        with pytest.raises(ValueError, match="front must be"):
            mesh_analysis.covering_triangles(positions, (0, 0, 0), None, ids, mvp, SIZE, front, snap=snap)


def test_the_margin_is_four_steps_of_the_gls_subpixel_grid():
    """llvmpipe's 8 bits: 1/64 pixel; softpipe's 4 (GL's least): 1/4; finer grids keep 1/64."""

    class Ctx:
        def __init__(self, bits):
            self.info = {"GL_SUBPIXEL_BITS": bits}

    assert [coverage.snap_margin(Ctx(b)) for b in (8, 4, 12, None)] == [1 / 64, 1 / 4, 1 / 64, 1 / 4]


def test_the_plain_vertex_stages_are_the_shipped_ones():
    """PLAIN_VERTEX_STAGES are the digests of the vertex stages of the mesh, flat and gbuffer
    programs (whatever their defines), and each of those files transforms plainly: its one
    gl_Position is model_view_projection * vec4(in_position, 1.0), what the pass computes. An
    edit of that line must come with a covering pass that follows it."""
    from viewer.features import derive_features
    from viewer.renderer.programs import program_sources

    scene = _scene(".", mesh="builtin:sphere_coarse")
    digests = {
        name: coverage.vertex_stage_digest(program_sources(derive_features(scene), name)[0])
        for name in ("mesh", "flat", "gbuffer")
    }
    assert set(digests.values()) == coverage.PLAIN_VERTEX_STAGES, digests
    assert len(coverage.PLAIN_VERTEX_STAGES) == len(coverage.PLAIN_VERTEX_FILES)
    for name in coverage.PLAIN_VERTEX_FILES:
        with open(os.path.join(resources.shader_dir(), name), encoding="utf-8") as fh:
            positions = [line.strip() for line in fh if "gl_Position" in line]
        assert positions == ["gl_Position = model_view_projection * vec4(in_position, 1.0);"], (name, positions)


def test_an_edited_vertex_stage_is_not_plain(tmp_path):
    """A copy of mesh.vert with one character changed (a --shader-dir) is not a shipped stage."""
    from viewer.renderer.glsl import ShaderSource

    folder = resources.shader_dir()
    for name in (n for n in os.listdir(folder) if os.path.isfile(os.path.join(folder, n))):
        with open(os.path.join(folder, name), encoding="utf-8") as fh:
            (tmp_path / name).write_text(fh.read())
    assert (
        coverage.vertex_stage_digest(ShaderSource(str(tmp_path / "mesh.vert"), {}, [str(tmp_path)]))
        in coverage.PLAIN_VERTEX_STAGES
    )
    text = (tmp_path / "mesh.vert").read_text()
    (tmp_path / "mesh.vert").write_text(text.replace("vec4(in_position, 1.0)", "vec4(in_position * 1.01, 1.0)"))
    assert (
        coverage.vertex_stage_digest(ShaderSource(str(tmp_path / "mesh.vert"), {}, [str(tmp_path)]))
        not in coverage.PLAIN_VERTEX_STAGES
    )


# --- frames --------------------------------------------------------------------------------


def _every_mesh(renderer, **changes):
    """The renderer's policy filtering every mesh (no size or density limit), with ``changes``."""
    return renderer.using(covering_min_faces=0, covering_min_density=0.0, **changes)


@pytest.fixture
def torus_dir(tmp_path):
    positions, faces = torus_arrays(128, 64)  # 16k faces: most are smaller than a pixel here
    write_binary_ply(str(tmp_path / "t.ply"), positions, faces)
    return tmp_path


def _scene(base_dir, mesh="t.ply", camera=None, objects=None, lights=1, samples=1, size=SIZE):
    lights = [{"type": "point", "position": [2.0 * np.cos(k), 3.0, 2.0 * np.sin(k) + 1.0]} for k in range(lights)]
    obj = {"mesh": mesh, "material": {"kd": [0.8, 0.6, 0.4], "ks": 0.5}, **(objects or {})}
    return viewer.scene_from_dict(
        {
            "render": {"size": list(size), "samples": samples},
            "camera": camera or {"eye": [0.0, 1.6, 3.2]},
            "lights": lights,
            "objects": [obj],
        },
        base_dir=str(base_dir),
    )


CASES = {
    "small triangles": {},
    "near plane through the mesh": {"camera": {"eye": [0.0, 0.36, 1.0], "target": [0.0, 0.0, -1.0], "near": 0.1}},
    "eye inside the tube": {"camera": {"eye": [1.0, 0.0, 0.0], "target": [0.0, 0.0, -1.0], "fov_y": 90.0}},
    "partly behind the eye": {"camera": {"eye": [1.2, 0.3, 0.0], "target": [0.0, 0.3, 1.0], "fov_y": 100.0}},
    "mostly off the frame": {"camera": {"eye": [0.0, 1.6, 3.2], "target": [1.5, 0.0, 0.0]}},
    "close-up, big triangles": {"camera": {"eye": [1.0, 0.5, 0.3], "target": [1.0, 0.0, 0.0], "fov_y": 20.0}},
    "far and telephoto": {"camera": {"eye": [0.0, 160.0, 320.0], "fov_y": 0.4, "near": 100.0, "far": 1000.0}},
    "far from the origin": {
        "camera": {"eye": [1e5, 1.6, 3.2], "target": [1e5, 0.0, 0.0]},
        "objects": {"translate": [1e5, 0.0, 0.0]},
    },
    "mirrored": {"objects": {"scale": [-1.0, 1.0, 1.0], "rotate": [20.0, 30.0, 0.0]}},
    "open mesh at a grazing angle": {"mesh": "builtin:plane_fine", "camera": {"eye": [0.0, 0.05, 2.0]}},
    "deferred, eight lights": {"lights": 8, "size": (48, 40)},
    "looking away": {"camera": {"eye": [0.0, 0.0, 3.2], "target": [0.0, 0.0, 6.0]}},
}


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_frames_from_the_covering_triangles_equal_the_whole_meshes(headless, torus_dir, case):
    """Exact equality (float32 readbacks, no tolerance): the pass drops only triangles no
    fragment of which could be drawn, and keeps the rest in their order."""
    scene = _scene(torus_dir, **CASES[case])
    mesh = scene.objects[0].geometry
    renderer = headless.renderer
    with _every_mesh(renderer, filter_triangles=False):
        whole = headless.render(scene)
    with _every_mesh(renderer, filter_triangles=True):
        filtered = headless.render(scene)
        if case == "deferred, eight lights":
            assert renderer.deferrable(scene, viewer.derive_features(scene), scene.render.size)
    gpu = renderer.gpu_mesh(mesh)
    assert gpu.covering is not None and gpu.covering.key is not None, "the frame was drawn from the pass"
    np.testing.assert_array_equal(filtered, whole)
    assert (whole[..., 3] > 0).any() == (case != "looking away"), "the frame shows the mesh, or nothing"
    if case == "looking away":
        assert gpu.covering.count == 0, "nothing to draw (one triangle of the whole mesh is, for the GL's state)"
    if case == "small triangles":
        assert gpu.covering.count < 0.7 * gpu.index_count, "most triangles miss every sample centre"


def test_a_moved_camera_or_resized_frame_filters_again(headless, torus_dir, monkeypatch):
    scene = _scene(torus_dir)
    renderer = headless.renderer
    with _every_mesh(renderer, filter_triangles=True):
        _moved_camera_or_resized_frame(headless, scene, monkeypatch)


def _moved_camera_or_resized_frame(headless, scene, monkeypatch):
    renderer = headless.renderer
    first = headless.render(scene)
    covering = renderer.gpu_mesh(scene.objects[0].geometry).covering
    key = covering.key
    headless.render(scene)
    assert covering.key is key, "a still frame reuses the triangles it kept"
    moved = Camera(eye=(0.5, 1.2, 3.0))
    for camera, size in ((moved, SIZE), (None, (64, 64)), (None, (194, 122)), (None, SIZE)):
        with renderer.using(filter_triangles=False):
            whole = headless.render(scene, camera=camera, size=size)
        np.testing.assert_array_equal(headless.render(scene, camera=camera, size=size), whole)
        assert covering.key != key
        key = covering.key
    np.testing.assert_array_equal(headless.render(scene), first)
    # the viewer's 1 x 1 warm-up frames between two of the view's do not push the view's list out
    passes = []
    real = covering._filter
    monkeypatch.setattr(covering, "_filter", lambda *args: passes.append(args[1]) or real(*args))
    headless.render(scene, size=(1, 1))
    np.testing.assert_array_equal(headless.render(scene), first)
    assert passes == [(1, 1)], "the view's frame after the warm-up one reused its list"


def test_an_edited_vertex_stage_draws_the_whole_mesh(gl_ctx, torus_dir, tmp_path):
    """A vertex stage that is not a shipped one (here positions scaled by 1.15) may put its
    triangles anywhere: its frames are not filtered, and equal the whole mesh's."""
    import shutil

    from viewer import resources
    from viewer.renderer import HeadlessRenderer

    shaders = tmp_path / "shaders"
    shutil.copytree(resources.shader_dir(), shaders)
    vert = (shaders / "mesh.vert").read_text()
    assert "vec4(in_position, 1.0)" in vert
    (shaders / "mesh.vert").write_text(vert.replace("vec4(in_position, 1.0)", "vec4(in_position * 1.15, 1.0)"))
    scene = _scene(torus_dir)
    every = replace(SOFTWARE, covering_min_faces=0, covering_min_density=0.0)
    with HeadlessRenderer(ctx=gl_ctx, shader_dir=str(shaders), policy=every) as edited:
        filtered = edited.render(scene).copy()
        assert edited.renderer.gpu_mesh(scene.objects[0].geometry).covering is None
        with edited.renderer.using(filter_triangles=False):
            np.testing.assert_array_equal(filtered, edited.render(scene))
        # the hardware policy does not even try the pass on it (no trial, nothing timed)
        with edited.renderer.using(replace(HARDWARE, covering_min_faces=0, covering_min_density=0.0)):
            for _ in range(5):
                np.testing.assert_array_equal(filtered, edited.render(scene))
        assert edited.renderer.trials.results() == []


def test_multisampled_and_small_frames_draw_the_whole_mesh(headless, torus_dir):
    """A multisampled target's sample positions are the GL's own; a mesh under
    covering_min_faces, or under covering_min_density faces a pixel, is drawn whole (the pass
    would cost what it saves)."""
    renderer = headless.renderer
    scene = _scene(torus_dir, samples=4)
    headless.render(scene)
    assert renderer.gpu_mesh(scene.objects[0].geometry).covering is None
    with _every_mesh(renderer):
        headless.render(scene)
    assert renderer.gpu_mesh(scene.objects[0].geometry).covering is None
    faces = scene.objects[0].geometry.face_count
    for limits in ({"covering_min_faces": faces + 1}, {"covering_min_density": faces / (SIZE[0] * SIZE[1]) * 1.01}):
        small = _scene(torus_dir, samples=1)
        with _every_mesh(renderer):
            with renderer.using(**limits):
                headless.render(small)
        assert renderer.gpu_mesh(small.objects[0].geometry).covering is None, limits
    with _every_mesh(renderer):
        headless.render(small)
    assert renderer.gpu_mesh(small.objects[0].geometry).covering is not None


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    width=st.integers(1, 160),
    height=st.integers(1, 120),
    fov=st.floats(0.5, 150.0),
    front=st.sampled_from([-1, 0, 1]),
    spread=st.sampled_from([1e-3, 1.0, 1e3]),
)
def test_random_triangles_and_cameras_follow_the_definition(seed, width, height, fov, front, spread):
    """Triangle soups (slivers, shared and degenerate corners) around eyes placed anywhere,
    inside the soup included: the pass keeps exactly what its definition keeps."""
    rng = np.random.default_rng(seed)
    positions = (rng.standard_normal((300, 3)) * spread).astype(rng.choice([np.float32, np.float64]))
    faces = rng.integers(0, len(positions), (600, 3)).astype(np.uint32)
    center = positions.mean(0)
    eye = rng.standard_normal(3) * spread * rng.choice([0.1, 2.0, 5.0])
    target = eye + rng.standard_normal(3)
    mvp = perspective(fov, width / height, 1e-3 * spread, 1e4 * spread) @ look_at(eye, target, (0.0, 1.0, 0.0))
    mvp = mvp @ np.array([[1, 0, 0, center[0]], [0, 1, 0, center[1]], [0, 0, 1, center[2]], [0, 0, 0, 1.0]])
    bounds = (positions.min(0), positions.max(0))
    ours = mesh_analysis.covering_triangles(positions, center, None, faces, mvp, (width, height), front, bounds=bounds)
    expected = _by_definition(positions, center, None, faces, mvp, (width, height), front, _extent(positions, center))
    np.testing.assert_array_equal(ours, expected)
