"""Big-mesh paths on meshes of modest size: the direct readers, the weld, and the analysed
and unanalysed uploads. (The 1M-16M face runs are the bigmesh benchmark, not tests.)"""

from __future__ import annotations

import os
from dataclasses import replace

import numpy as np
import pytest

import viewer
from viewer import reference
from viewer.bench.speed.bigmesh import torus_arrays
from viewer.errors import MeshError
from viewer.io.ply import read_binary_ply, write_binary_ply
from viewer.io.stl import read_binary_stl
from viewer.mesh import analysis as mesh_analysis
from viewer.mesh import meshes
from viewer.reference import silhouette_mask

from torus_scenes import torus_scene_text

SIZE = (120, 100)


def _scrambled_torus():
    """A closed torus (128 x 64 x 2 faces) whose faces come in random order: the coherent
    order then really changes the upload."""
    positions, faces = torus_arrays(128, 64)
    return positions, faces[np.random.default_rng(3).permutation(len(faces))]


def _scrambled_torus_scene(tmp_path):
    """The torus scene (tests/torus_scenes.py) around the scrambled torus, written as a binary PLY beside it, loaded."""
    positions, faces = _scrambled_torus()
    write_binary_ply(str(tmp_path / "t.ply"), positions, faces)
    (tmp_path / "s.toml").write_text(torus_scene_text("t.ply", SIZE))
    return viewer.load_scene(str(tmp_path / "s.toml"))


def test_binary_ply_reads_what_trimesh_reads(tmp_path):
    import trimesh

    positions, faces = _scrambled_torus()
    path = str(tmp_path / "t.ply")
    write_binary_ply(path, positions, faces)
    ours = read_binary_ply(path)
    theirs = trimesh.load(path, force="mesh", process=False)
    assert ours[0].dtype == np.float32 and ours[1].dtype == np.int32
    np.testing.assert_array_equal(ours[0], np.asarray(theirs.vertices))
    np.testing.assert_array_equal(ours[1], np.asarray(theirs.faces))


def _ply(path, order: str, count_type: str, index_type: str, faces, corners=3, extra=""):
    """A binary PLY written field by field: the layouts scanners and tools write."""
    kinds = {"uchar": "u1", "ushort": "u2", "uint": "u4", "int": "i4"}
    positions, _ = torus_arrays(8, 4)
    fmt = {"<": "binary_little_endian", ">": "binary_big_endian"}[order]
    header = (
        f"ply\nformat {fmt} 1.0\nelement vertex {len(positions)}\nproperty float x\nproperty float y\n"
        f"property float z\nelement face {len(faces)}\nproperty list {count_type} {index_type} vertex_indices\n"
        f"{extra}end_header\n"
    )
    fields = [("n", order + kinds[count_type]), ("v", order + kinds[index_type], corners)]
    if extra:
        fields.append(("flag", order + "u1"))
    records = np.zeros(len(faces), np.dtype(fields))
    records["n"], records["v"] = corners, faces
    with open(path, "wb") as f:
        f.write(header.encode())
        f.write(positions.astype(order + "f4").tobytes())
        f.write(records.tobytes())
    return positions


@pytest.mark.parametrize("order", ["<", ">"])
@pytest.mark.parametrize("count_type,index_type", [("uchar", "int"), ("ushort", "uint"), ("uint", "int")])
def test_binary_ply_face_layouts_read_exactly(tmp_path, order, count_type, index_type):
    _, faces = torus_arrays(8, 4)
    path = str(tmp_path / "t.ply")
    positions = _ply(path, order, count_type, index_type, faces)
    ours = read_binary_ply(path)
    np.testing.assert_array_equal(ours[0], positions)
    np.testing.assert_array_equal(ours[1], faces)
    assert ours[1].flags.c_contiguous and ours[1].dtype == (np.uint32 if index_type == "uint" else np.int32)
    _ply(path, order, count_type, index_type, faces, extra="property uchar flag\n")  # a per-face extra
    np.testing.assert_array_equal(read_binary_ply(path)[1], faces)


def test_binary_ply_quads_and_short_files(tmp_path):
    path = str(tmp_path / "q.ply")
    _ply(path, "<", "uchar", "int", np.zeros((4, 4), int), corners=4)
    assert read_binary_ply(path) is None  # quads: trimesh triangulates them
    _, faces = torus_arrays(8, 4)
    _ply(path, "<", "uchar", "int", faces)
    with open(path, "rb+") as f:
        f.truncate(os.path.getsize(path) - 5)
    with pytest.raises(MeshError, match="ends inside its face element"):
        read_binary_ply(path)


def test_binary_stl_reads_what_trimesh_reads(tmp_path):
    import trimesh

    positions, faces = torus_arrays(16, 8)
    path = str(tmp_path / "t.stl")
    trimesh.Trimesh(positions, faces, process=False).export(path)
    ours = read_binary_stl(path)
    theirs = trimesh.load(path, force="mesh", process=False)
    np.testing.assert_array_equal(ours[0][ours[1]], np.asarray(theirs.vertices)[np.asarray(theirs.faces)])


def test_files_the_direct_readers_do_not_handle_go_through_trimesh(tmp_path):
    import trimesh

    positions, faces = torus_arrays(16, 8)
    path = str(tmp_path / "torus.off")
    trimesh.Trimesh(positions, faces, process=False).export(path)
    assert meshes.read_direct(path) is None
    mesh = meshes.load_mesh(path, ".")
    assert mesh.face_count == len(faces) and mesh.positions.dtype == np.float64


def _weld_by_unique(p):
    """The definition: the smallest index of a vertex at the same position (-0.0 == 0.0)."""
    _, inverse = np.unique(np.asarray(p, np.float64) + 0.0, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    smallest = np.full(inverse.max() + 1, len(p))
    np.minimum.at(smallest, inverse, np.arange(len(p)))
    return smallest[inverse]


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_weld_matches_its_definition_even_when_hashes_collide(dtype):
    rng = np.random.default_rng(0)
    p = rng.random((3000, 3)).astype(dtype)
    p[::7] = p[1::7][: len(p[::7])]  # repeated positions
    p[5], p[6] = -0.0, 0.0  # signed zeros weld
    grid = rng.integers(0, 3, (2000, 3)).astype(dtype)  # many repeats
    for points in (p, grid):
        np.testing.assert_array_equal(mesh_analysis.weld_positions(points), _weld_by_unique(points))
    for points in (p, grid):  # four hash values for thousands of positions: collisions everywhere
        np.testing.assert_array_equal(mesh_analysis.weld_positions(points, hash_mask=3), _weld_by_unique(points))


def test_smooth_normals_are_unchanged_by_the_float32_file_path():
    """A float32 file's mesh keeps float32 arrays, with the normals of the float64 path rounded."""
    positions, faces = _scrambled_torus()
    narrow = meshes.build_mesh(positions, faces)
    wide = meshes.build_mesh(positions.astype(np.float64), faces.astype(np.int64))
    assert narrow.positions.dtype == narrow.normals.dtype == np.float32 and narrow.indices.dtype == np.int32
    np.testing.assert_array_equal(narrow.normals, wide.normals.astype(np.float32))
    np.testing.assert_array_equal(narrow.weld, wide.weld)


def test_analysed_and_unanalysed_uploads_give_the_same_image(headless, tmp_path):
    """Coherent order + culling (an interactive session) against the mesh as read (a one-shot
    render of a big mesh): equal but on silhouette pixels the reference marks, where the
    unculled GL can show a back face through a crack (test_render_paths says why)."""
    scene = _scrambled_torus_scene(tmp_path)
    renderer = headless.renderer
    try:
        with renderer.using(analyse_meshes=True):
            analysed = headless.render(scene).copy()
            assert renderer.gpu_mesh(scene.objects[0].geometry).closed
        renderer.forget_meshes()
        with renderer.using(analyse_meshes=False):
            plain = headless.render(scene).copy()
            assert not renderer.gpu_mesh(scene.objects[0].geometry).analysed
    finally:
        renderer.forget_meshes()
    assert (analysed[..., 3] > 0).mean() > 0.3  # the torus is in view
    differ = (analysed != plain).any(axis=-1)
    if differ.any():
        _, buffers = reference.render_buffers(scene)
        assert not (differ & ~silhouette_mask(buffers)).any()
        assert differ.mean() < 1e-3


def test_one_shot_renders_skip_the_reordering_of_big_meshes_only():
    from viewer.renderer.policy import HARDWARE, SOFTWARE

    big, small = SOFTWARE.analyse_always_faces + 1, SOFTWARE.analyse_always_faces
    one_shot = SOFTWARE.one_shot()
    assert one_shot.expected_frames == 1 and not one_shot.reorder_pays(big) and one_shot.reorder_pays(small)
    assert replace(SOFTWARE, expected_frames=SOFTWARE.analysis_payback_frames).reorder_pays(big)
    assert SOFTWARE.interactive().reorder_pays(big)  # an interactive session
    # On a GPU the sort never repays: big meshes keep their own order, small ones are sorted.
    assert not HARDWARE.interactive().reorder_pays(big) and HARDWARE.interactive().reorder_pays(small)
    assert HARDWARE.one_shot().culling_pays(big, big // 4) == SOFTWARE.one_shot().culling_pays(big, big // 4)


def test_a_one_shot_render_culls_a_big_closed_mesh_in_its_own_order_while_it_pays(headless, tmp_path):
    """A one-shot render keeps a big mesh's own order; it culls it (the closed test) up to
    one_shot_cull_density faces a pixel; the image is the reordered one either way."""
    scene = _scrambled_torus_scene(tmp_path)
    mesh = scene.objects[0].geometry
    pixels = scene.render.size[0] * scene.render.size[1]
    renderer = headless.renderer
    images = {}
    try:
        for density, culled in ((mesh.face_count / pixels, True), (mesh.face_count / pixels / 2, False)):
            # the 16k-face torus counts as big
            with renderer.using(analyse_always_faces=1000, one_shot_cull_density=density, expected_frames=1):
                images[culled] = headless.render(scene).copy()
                gpu = renderer.gpu_mesh(mesh)
            assert gpu.face_order is None and gpu.closed is culled
            renderer.forget_meshes()
        with renderer.using(analyse_always_faces=1000, expected_frames=None):
            reordered = headless.render(scene).copy()
            assert renderer.gpu_mesh(mesh).face_order is not None and renderer.gpu_mesh(mesh).closed
    finally:
        renderer.forget_meshes()
    for image in images.values():
        differ = (image != reordered).any(axis=-1)  # only on silhouettes, where triangles tie
        if differ.any():
            _, buffers = reference.render_buffers(scene)
            assert not (differ & ~silhouette_mask(buffers)).any() and differ.mean() < 1e-3


def test_background_analyses_swap_in_the_analysed_upload(headless, tmp_path):
    """The viewer's renderer draws a big mesh at once as it is and swaps in the analysed
    upload when the analyses' thread is done; the images agree as above."""
    scene = _scrambled_torus_scene(tmp_path)
    mesh = scene.objects[0].geometry
    renderer = headless.renderer
    try:  # the 16k-face torus counts as big
        with renderer.using(analyse_always_faces=1000, background_analyses=True):
            first = headless.render(scene).copy()
            assert not renderer._meshes[id(mesh)].analysed  # as drawn (gpu_mesh() would swap a finished one in)
            renderer._analyses[id(mesh)].done.wait(60)
            assert renderer.analyses_ready()
            swapped = headless.render(scene).copy()
            entry = renderer.gpu_mesh(mesh)
            assert entry.analysed and entry.closed and not renderer.analyses_ready()
    finally:
        renderer.forget_meshes()
    differ = (first != swapped).any(axis=-1)
    if differ.any():
        _, buffers = reference.render_buffers(scene)
        assert not (differ & ~silhouette_mask(buffers)).any()
        assert differ.mean() < 1e-3


def test_bigmesh_study_table_takes_medians_and_ratios(tmp_path):
    """The study's arithmetic on made-up rounds (the measurements themselves are benchmarks)."""
    from viewer.bench.speed import bigmesh

    rounds = [
        {"wall_s": 3.0, "peak_mib": 100.0},
        {"wall_s": 1.0, "peak_mib": 300.0},
        {"wall_s": 2.0, "peak_mib": 200.0},
        {"error": "exit 1: crashed"},
    ]
    median = bigmesh._median_of(rounds)
    assert median == {"wall_s": 2.0, "peak_mib": 200.0, "rounds": 3}
    row = {
        "label": "1M",
        "faces": 1_048_576,
        "file_mb": 20.0,
        "ours_first": median,
        "polyscope_first": {"wall_s": 4.0, "peak_mib": 400.0},
        "ours_frames": {
            "frame_s": 0.1,
            "moving_frame_s": 0.125,
            "stand_in_faces": 50_000,
            "orbit_frame_s": 0.04,
            "simplify_s": 1.5,
        },
        "polyscope_frames": {"error": "exit 1: no EGL"},
    }
    line = bigmesh.table([row]).splitlines()[2]
    assert line == (
        "| 1,048,576 | 20 | 2.00 | 4.00 | 2.00 | 200 | 400 | 0.50 | 100 | — | — | 125 | — | — | 50,000 | 40 | 1.5 |"
    )
    assert "- 1M polyscope_frames: exit 1: no EGL" in bigmesh.table([row])
    row["polyscope_frames"] = {"frame_s": 0.3, "moving_frame_s": 0.25}
    assert bigmesh.table([row]).splitlines()[2].split(" | ")[8:14] == ["100", "300", "3.00", "125", "250", "2.00"]
    assert bigmesh.plot([row], str(tmp_path)) == "bigmesh.png" and (tmp_path / "bigmesh.png").stat().st_size > 0


OBJ_TEXT = """# a cube's corners, written the ways OBJ files write them
mtllib cube.mtl
o cube
v -1 -1 -1
v 1 -1 -1\r
v 1 1 -1 0.5 0.25 0.125
v -1 1 -1
vt 0 0
vt 1 0
vn 0 0 -1
v\t-1 -1 1
v 1 -1 1
v 1 1 1
v -1 1 1
usemtl side
s off
f 1/1/1 4/2/1 3//1 2
f -4 -3 -2 -1
g rest
f 1 2 6
f 1 6 5\r
l 1 2
f 2 3 7 6"""


def test_obj_geometry_reads_what_trimesh_reads(tmp_path):
    import trimesh

    path = tmp_path / "cube.obj"
    path.write_text(OBJ_TEXT.replace("v\t", "v "))  # trimesh skips a v line with a tab; ours not
    positions, faces = meshes.read_direct(str(path))
    assert positions.dtype == np.float64 and faces.dtype == np.int64 and faces.shape == (8, 3)
    theirs = trimesh.load(str(path), force="mesh", process=False)

    # trimesh may split vertices by their vt/vn and starts a quad's second triangle at another
    # corner: the triangles, each from its smallest corner, are what must agree
    def triangles(corners):
        rotated = []
        for corner in corners.tolist():
            k = corner.index(min(corner))
            rotated.append(tuple(map(tuple, corner[k:] + corner[:k])))
        return sorted(rotated)

    assert triangles(positions[faces]) == triangles(np.asarray(theirs.vertices)[np.asarray(theirs.faces)])
    path.write_text(OBJ_TEXT)  # the tab, and no newline at the end
    np.testing.assert_array_equal(meshes.read_direct(str(path))[0], positions)
    big_positions, big_faces = torus_arrays(64, 32)
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in big_positions.astype(np.float64).tolist()]
    lines += [f"f {a} {b} {c}" for a, b, c in (big_faces + 1).tolist()]
    (tmp_path / "torus.obj").write_text("\n".join(lines) + "\n")
    positions, faces = meshes.read_direct(str(tmp_path / "torus.obj"))
    np.testing.assert_array_equal(positions, big_positions)  # values as written
    np.testing.assert_array_equal(faces, big_faces)


@pytest.mark.parametrize(
    "text,line",
    [
        ("v 1 2 3\nv 1 2\nf 1 2 3\n", 2),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 0 2\n", 4),
        ("v 0 0 0\nf 1 x 2\n", 2),
        ("v 1 2 three\n", 1),
    ],
)
def test_obj_lines_that_cannot_be_read_are_named(tmp_path, text, line):
    path = tmp_path / "bad.obj"
    path.write_text(text)
    with pytest.raises(MeshError, match=rf"bad.obj.*line {line}\)"):
        meshes.read_direct(str(path))


def test_a_dropped_geometry_only_ply_takes_the_direct_reader(tmp_path):
    """Opening a mesh file in the viewer reads its own materials (viewer/io/materials.py); a PLY
    with nothing but positions has none, so it is read directly, as stored, like a scene's."""
    from viewer.io import materials

    positions, faces = torus_arrays(32, 16)
    path = str(tmp_path / "scan.ply")
    write_binary_ply(path, positions, faces)
    whole, parts = materials.load_file_parts(path, ".", True)
    assert len(parts) == 1 and parts[0].material == viewer.Material()
    assert whole.positions.dtype == np.float32 and whole.indices.dtype == np.int32
    direct = meshes.load_mesh(path, ".")
    np.testing.assert_array_equal(whole.positions, direct.positions)
    np.testing.assert_array_equal(whole.normals, direct.normals)
    np.testing.assert_array_equal(whole.indices, direct.indices)
