"""The mesh passes (viewer/mesh/_mesh_kernels/ where built, else viewer/mesh/kernels_numpy.py; CI
runs this file under both) against their definitions; tests/test_kernel_backends.py holds the two
backends against each other."""

from __future__ import annotations

import numpy as np
import pytest

from viewer.bench.speed.bigmesh import torus_arrays
from viewer.mesh import analysis as mesh_analysis
from viewer.mesh import kernels_numpy as mesh_kernels_numpy
from viewer.mesh import meshes


def _normals_by_definition(positions, faces, weld):
    """normalize(sum of (p1 - p0) x (p2 - p0) over the faces at each welded vertex), float64."""
    p = np.asarray(positions, np.float64)
    fn = np.cross(p[faces[:, 1]] - p[faces[:, 0]], p[faces[:, 2]] - p[faces[:, 0]])
    total = np.zeros((len(p), 3))
    for k in range(3):
        np.add.at(total, weld[faces[:, k]], fn)
    total = total[weld]
    return total / np.linalg.norm(total, axis=1, keepdims=True)


def _seamed_torus(dtype):
    """A torus whose first ring of vertices is duplicated (a UV seam): the copies must weld."""
    positions, faces = torus_arrays(24, 12)
    copies = positions[:12]
    positions = np.vstack([positions, copies]).astype(dtype)
    faces = faces.copy()
    ring = faces < 12
    first_row = np.arange(len(faces)) < 2 * 12
    faces[ring & first_row[:, None]] += len(positions) - 12  # the first row uses the copies
    return positions, faces


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_vertex_normals_follow_their_definition_across_seams(dtype):
    positions, faces = _seamed_torus(dtype)
    weld = mesh_analysis.weld_positions(positions)
    assert (weld[-12:] == np.arange(12)).all()  # the copies weld to the originals
    normals, degenerate_faces, degenerate_normals = mesh_analysis.vertex_normals(positions, faces, weld, 1e-12)
    assert normals.dtype == dtype and (degenerate_faces, degenerate_normals) == (0, 0)
    expected = _normals_by_definition(positions, faces, weld)
    # float64 sums in another order: a few units of 2^-52 before the one rounding to dtype
    tolerance = 4 * np.finfo(dtype).eps if dtype == np.float32 else 1e-14
    np.testing.assert_allclose(normals, expected, rtol=0, atol=tolerance)
    np.testing.assert_array_equal(normals[-12:], normals[:12])  # one normal on both sides of the seam


def test_a_vanished_sum_takes_a_face_normal_and_an_unused_vertex_plus_z():
    # Two triangles on one vertex triple, facing opposite ways: every sum cancels.
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5]], np.float64)
    faces = np.array([[0, 1, 2], [0, 2, 1]], np.int32)
    mesh = meshes.build_mesh(positions, faces)
    assert mesh.stats == {"degenerate_faces": 0, "degenerate_normals": 3}
    # The last face seen at each vertex, going through every face's corner 0, then corner 1,
    # then corner 2: vertex 0 is corner 0 of face 1 (-z), vertex 1 corner 2 of face 1 (-z),
    # vertex 2 corner 2 of face 0 (+z).
    np.testing.assert_array_equal(mesh.normals[:3], [[0.0, 0.0, -1.0], [0.0, 0.0, -1.0], [0.0, 0.0, 1.0]])
    np.testing.assert_array_equal(mesh.normals[3], [0.0, 0.0, 1.0])  # vertex 3 is in no face


def test_zero_area_faces_are_counted_and_do_not_bend_the_normals():
    positions, faces = torus_arrays(16, 8)
    flat = np.vstack([faces, [[0, 0, 1], [2, 2, 2]]]).astype(np.int32)
    mesh = meshes.build_mesh(positions, flat)
    assert mesh.stats["degenerate_faces"] == 2
    np.testing.assert_array_equal(mesh.normals, meshes.build_mesh(positions, faces).normals)


def test_closed_test_handles_shuffled_faces_and_a_vertex_of_high_degree():
    # A cone: 2000 faces around its apex (the sorted edge lists take the qsort path), closed
    # by a fan at the base's centre.
    sides = 2000
    angle = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    ring = np.stack([np.cos(angle), np.sin(angle), np.zeros(sides)], 1)
    positions = np.vstack([ring, [[0, 0, 1]], [[0, 0, 0]]])
    apex, centre = sides, sides + 1
    i = np.arange(sides)
    j = (i + 1) % sides
    faces = np.vstack([np.stack([i, j, np.full(sides, apex)], 1), np.stack([j, i, np.full(sides, centre)], 1)])
    assert mesh_analysis.encloses_volume(positions, faces)
    shuffled = faces[np.random.default_rng(0).permutation(len(faces))]
    assert mesh_analysis.encloses_volume(positions, shuffled)
    assert not mesh_analysis.encloses_volume(positions, shuffled[1:])  # a hole
    assert not mesh_analysis.encloses_volume(positions, faces[:, ::-1])  # inside out
    twice = np.vstack([faces, faces + len(positions)])  # two cones, one place
    assert not mesh_analysis.encloses_volume(np.vstack([positions, positions]), twice[:, ::-1])
    assert mesh_analysis.encloses_volume(np.vstack([positions, positions + 3.0]), twice)


def test_a_mesh_too_big_to_cube_its_extent_is_not_closed():
    # (1e110)^3 overflows a float: the volume threshold is infinite, nothing is culled (found by
    # the mutated-OBJ test: `1E110` typed into a cube's coordinates raised OverflowError)
    positions, faces = torus_arrays(16, 8)
    assert mesh_analysis.encloses_volume(positions, faces)
    assert not mesh_analysis.encloses_volume(positions.astype(np.float64) * 1e110, faces)


def test_bounds_are_numpys_min_and_max():
    positions = np.random.default_rng(1).normal(size=(1001, 3)).astype(np.float32)
    lo, hi = mesh_analysis.bounds(positions)
    np.testing.assert_array_equal(lo, positions.min(axis=0))
    np.testing.assert_array_equal(hi, positions.max(axis=0))


def test_ids_outside_the_vertices_are_refused_before_any_kernel_reads_them():
    positions, faces = torus_arrays(8, 4)
    weld = mesh_analysis.weld_positions(positions)
    for bad in (faces + 1, faces - 1):
        with pytest.raises(ValueError, match="triangle ids must lie in"):
            mesh_analysis.vertex_normals(positions, bad, weld, 1e-12)
        with pytest.raises(ValueError, match="triangle ids must lie in"):
            mesh_analysis.encloses_volume(positions, bad, weld)
    with pytest.raises(ValueError, match="weld ids must lie in"):
        mesh_analysis.vertex_normals(positions, faces, weld + 1, 1e-12)
    with pytest.raises(ValueError, match="positions must be"):
        mesh_analysis.weld_positions(positions[:, :2])


def test_mesh_closed_is_the_closed_test_about_the_centre():
    positions, faces = torus_arrays(64, 32)
    mesh = meshes.build_mesh(positions + np.float32(50.0), faces)
    assert mesh.closed is True
    assert meshes.build_mesh(positions, faces[1:]).closed is False
    assert meshes.build_mesh(positions, faces[:, ::-1]).closed is False


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_vertex_rows_are_the_float64_difference_rounded_once(dtype):
    positions, faces = torus_arrays(32, 16)
    mesh = meshes.build_mesh(positions.astype(dtype) + dtype(1e3), faces)
    centre = mesh.center + 0.25
    order = np.random.default_rng(2).permutation(mesh.vertex_count)
    expected = np.hstack(
        [(mesh.positions.astype(np.float64) - centre).astype(np.float32), mesh.normals.astype(np.float32)]
    )
    np.testing.assert_array_equal(mesh_analysis.interleave(mesh.positions, mesh.normals, centre), expected)
    np.testing.assert_array_equal(
        mesh_analysis.interleave(mesh.positions, mesh.normals, centre, order, 7, 300), expected[order][7:300]
    )
    with pytest.raises(ValueError, match="vertex order must lie in"):
        mesh_analysis.interleave(mesh.positions, mesh.normals, centre, order + 1)


def test_the_finite_check_tells_overflowing_sums_from_non_finite_coordinates():
    faces = np.array([[0, 1, 2]])
    huge = np.array([[1e308, 1e308, 1e308], [1e308, 0, 0], [0, 1e308, 0]])  # finite; its sum overflows
    meshes.validate_arrays(huge, faces, "huge.ply")
    for bad in (np.inf, -np.inf, np.nan):
        broken = huge.copy()
        broken[1, 2] = bad
        with pytest.raises(meshes.MeshError, match="non-finite"):
            meshes.validate_arrays(broken, faces, "broken.ply")


# -- the C readers and passes under mutated input: a mesh or one MeshError line, never a crash --

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from conftest import mutated_bytes  # noqa: E402

CUBE_OBJ = (
    "".join(f"v {x} {y} {z}\n" for x in (-1, 1) for y in (-1, 1) for z in (-1, 1))
    + "f 1 2 4 3\nf 5 7 8 6\nf 1 5 6 2\nf 3 4 8 7\nf 1 3 7 5\nf 2 6 8 4\n"
)
MUTATIONS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def _loads_or_refuses(path):
    try:
        mesh = meshes.load_mesh(str(path), ".")
    except meshes.MeshError as exc:
        assert str(exc).startswith(str(path)) and "\n" not in str(exc)
        return
    assert mesh.face_count > 0 and np.isfinite(mesh.normals).all()
    assert mesh.closed in (True, False)  # the closed test runs on whatever loaded


@MUTATIONS
@given(st.data())
def test_mutated_obj_text_loads_or_is_refused(tmp_path, data):
    text = CUBE_OBJ
    for _ in range(data.draw(st.integers(1, 5))):
        i = data.draw(st.integers(0, len(text)))
        j = data.draw(st.integers(i, min(len(text), i + 8)))
        text = text[:i] + data.draw(st.text(alphabet="vf0123456789-+./eE \t\r\n#x", max_size=8)) + text[j:]
    path = tmp_path / "m.obj"
    path.write_text(text)
    _loads_or_refuses(path)


@MUTATIONS
@given(st.data())
def test_mutated_binary_ply_loads_or_is_refused(tmp_path, data):
    from viewer.io.ply import write_binary_ply

    positions, faces = torus_arrays(6, 4)
    path = tmp_path / "m.ply"
    write_binary_ply(str(path), positions, faces)
    raw = path.read_bytes()
    path.write_bytes(mutated_bytes(raw, data, raw.index(b"end_header\n") + len(b"end_header\n")))
    _loads_or_refuses(path)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_the_coherent_order_follows_its_definition(dtype):
    positions, faces = torus_arrays(48, 24)
    positions = (positions * dtype(2.5) + dtype(10)).astype(dtype)
    faces = faces[np.random.default_rng(4).permutation(len(faces))]
    unused = np.vstack([positions, [[99.0, 99.0, 99.0]]]).astype(dtype)  # a vertex no face uses
    # the definition in NumPy (Morton codes of float32 centroids, a stable sort, vertices by
    # first use) is the package's own pass where no compiled one is built
    face_order, vertex_order, renumbered = (
        np.empty(len(faces), np.int64),
        np.empty(len(unused), np.int64),
        np.empty(faces.shape, np.int32),
    )
    used = mesh_kernels_numpy.coherent_order(
        unused, 1 if dtype == np.float64 else 0, faces.astype(np.int64), 1, face_order, vertex_order, renumbered
    )
    assert used == len(unused) - 1
    for ours, theirs in zip(mesh_analysis.coherent_order(unused, faces), (face_order, vertex_order[:used], renumbered)):
        np.testing.assert_array_equal(ours, theirs)
    with pytest.raises(ValueError, match="triangle ids must lie in"):
        mesh_analysis.coherent_order(positions, faces + 1)
