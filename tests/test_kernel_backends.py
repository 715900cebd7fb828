"""The two implementations of the mesh passes, the compiled one (viewer/mesh/_mesh_kernels/*.c) and
the NumPy one (viewer/mesh/kernels_numpy.py), against each other: every result bit for bit
equal (the NumPy passes take the C's floating-point steps in the C's order), every error the
same, on the kernels tests' inputs and on fuzzed ones."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from viewer.bench.speed.bigmesh import torus_arrays

# The suite runs where scripts/setup.sh built the compiled passes: a missing build is a broken
# set-up and fails here (a pure-Python install is tests/test_no_compiler.py's, in its own venv).
from viewer.mesh import _mesh_kernels as compiled
from viewer.mesh import analysis as mesh_analysis
from viewer.mesh import kernels as mesh_kernels
from viewer.mesh import kernels_numpy as mesh_kernels_numpy
from viewer.transforms import look_at, perspective

BACKENDS = {"numpy": mesh_kernels_numpy, "c": compiled}
FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@pytest.fixture(params=["c", "numpy"])
def kernels(request, monkeypatch):
    """mesh_analysis (and the readers through it) on one backend."""
    monkeypatch.setattr(mesh_analysis, "_kernels", BACKENDS[request.param])
    return request.param


def _bits(a) -> np.ndarray:
    """An array's bytes: equal only where every element is the same bit pattern."""
    a = np.ascontiguousarray(a)
    return a.view(np.uint8).reshape(-1)


def _both(monkeypatch, call):
    """call() under the compiled passes, then under NumPy: (C result or error, NumPy's)."""
    results = []
    for backend in (compiled, mesh_kernels_numpy):
        monkeypatch.setattr(mesh_analysis, "_kernels", backend)
        try:
            results.append(call())
        except ValueError as error:
            results.append(Raised(str(error)))
    return results


class Raised(str):
    """A pass's ValueError message, compared as its text."""


def _assert_same(c_result, numpy_result):
    if isinstance(c_result, Raised) or isinstance(numpy_result, Raised):
        assert (type(numpy_result), numpy_result) == (type(c_result), c_result)
        return
    if not isinstance(c_result, tuple):
        c_result, numpy_result = (c_result,), (numpy_result,)
    assert len(c_result) == len(numpy_result)
    for ours, theirs in zip(c_result, numpy_result):
        if isinstance(ours, np.ndarray):
            assert ours.dtype == theirs.dtype and ours.shape == theirs.shape
            np.testing.assert_array_equal(_bits(ours), _bits(theirs))
        else:
            assert type(ours) is type(theirs) and ours == theirs, (ours, theirs)


def _seamed_torus(dtype, major=24, minor=12):
    positions, faces = torus_arrays(major, minor)
    positions = np.vstack([positions, positions[:minor]]).astype(dtype)
    faces = faces.copy()
    faces[(faces < minor) & (np.arange(len(faces)) < 2 * minor)[:, None]] += len(positions) - minor
    return positions, faces


def _every_pass(positions, faces, mvp=None, size=(97, 61), front=1):
    """The passes' results on one mesh, in the order a load and a frame run them."""
    weld = mesh_analysis.weld_positions(positions)
    normals, degenerate_faces, degenerate_normals = mesh_analysis.vertex_normals(positions, faces, weld, 1e-12)
    lo, hi = mesh_analysis.bounds(positions)
    closed = mesh_analysis.encloses_volume(positions, faces, weld)
    face_order, vertex_order, renumbered = mesh_analysis.coherent_order(positions, faces)
    center = (lo + hi) / 2
    rows = mesh_analysis.interleave(positions, normals, center, vertex_order)
    if mvp is None:
        mvp = perspective(40.0, size[0] / size[1], 0.1, 100.0) @ look_at((0.3, 1.6, 3.2), (0, 0, 0), (0, 1, 0))
    covering = [
        mesh_analysis.covering_triangles(
            positions, center, vertex_order, renumbered.astype(np.uint32), mvp, size, side
        ).copy()
        for side in sorted({0, front})
    ]
    return (
        weld,
        normals,
        degenerate_faces,
        degenerate_normals,
        lo,
        hi,
        closed,
        face_order,
        vertex_order,
        renumbered,
        rows,
        *covering,
    )


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("ids", [np.int32, np.int64])
def test_every_pass_is_bit_identical_on_the_kernels_tests_meshes(monkeypatch, dtype, ids):
    meshes = [_seamed_torus(dtype), _seamed_torus(dtype, 64, 32)]
    positions, faces = torus_arrays(48, 24)
    meshes.append(((positions * 2.5 + 10).astype(dtype), faces[np.random.default_rng(4).permutation(len(faces))]))
    sides = 200
    angle = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    cone = np.vstack([np.stack([np.cos(angle), np.sin(angle), np.zeros(sides)], 1), [[0, 0, 1]], [[0, 0, 0]]])
    i, j = np.arange(sides), (np.arange(sides) + 1) % sides
    cone_faces = np.vstack([np.stack([i, j, np.full(sides, sides)], 1), np.stack([j, i, np.full(sides, sides + 1)], 1)])
    meshes += [
        (cone.astype(dtype), cone_faces),
        (cone.astype(dtype), cone_faces[1:]),
        (cone.astype(dtype), cone_faces[:, ::-1]),
    ]
    cancelling = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5]], dtype)
    meshes.append((cancelling, np.array([[0, 1, 2], [0, 2, 1]])))
    for positions, faces in meshes:
        c_result, numpy_result = _both(monkeypatch, lambda p=positions, f=faces: _every_pass(p, f.astype(ids)))
        _assert_same(c_result, numpy_result)


def test_the_float64_centroids_round_to_float32_after_the_first_add(monkeypatch):
    # face 1's x: float32(1.921875 + 1e6) = 1000001.9375, + 1e6 = 2000001.9375, a tie rounded to
    # 2000002 (even); summed without the first rounding it would be 2000001.875, the top of the
    # box, and face 1 would sort after face 2 (GCC 12 vectorised that rounding away, once)
    positions = np.zeros((5, 3))
    positions[2, 0], positions[4, 0] = 1.921875, 1e6
    faces = np.array([(0, 0, 0), (2, 4, 4), (0, 4, 4)])
    c_result, numpy_result = _both(monkeypatch, lambda: mesh_analysis.coherent_order(positions, faces))
    _assert_same(c_result, numpy_result)
    np.testing.assert_array_equal(c_result[0], [0, 1, 2])


def test_errors_are_the_same(monkeypatch):
    positions, faces = torus_arrays(8, 4)
    weld = mesh_analysis.weld_positions(positions)
    mvp = np.eye(4)
    calls = [
        lambda: mesh_analysis.vertex_normals(positions, faces + 1, weld, 1e-12),
        lambda: mesh_analysis.vertex_normals(positions, faces, weld + 1, 1e-12),
        lambda: mesh_analysis.encloses_volume(positions, faces - 1, weld),
        lambda: mesh_analysis.coherent_order(positions, faces + 1),
        lambda: mesh_analysis.interleave(positions, positions, (0, 0, 0), np.arange(len(positions)) + 1),
        lambda: mesh_analysis.covering_triangles(
            positions, (0, 0, 0), None, (faces + 1).astype(np.uint32), mvp, (8, 8)
        ),
        lambda: mesh_analysis.covering_triangles(
            positions, (0, 0, 0), np.arange(len(positions)) - 1, faces.astype(np.uint32), mvp, (8, 8)
        ),
        lambda: mesh_analysis.covering_triangles(positions, (0, 0, 0), None, faces.astype(np.uint32), mvp, (0, 8)),
        lambda: mesh_analysis.covering_triangles(positions, (0, 0, 0), None, faces.astype(np.uint32), mvp, (8, 8), 2),
    ]
    for call in calls:
        c_result, numpy_result = _both(monkeypatch, call)
        assert isinstance(c_result, Raised)
        assert (type(numpy_result), numpy_result) == (Raised, c_result)


# coordinates drawn from a few values (repeats weld, signed zeros too), ids from a few vertices
_VALUES = st.sampled_from([0.0, -0.0, 1.0, -1.0, 0.5, 2.0, 1e-3, 3.25, -7.5, 1e6, 1e-300])


@FUZZ
@given(st.data())
def test_fuzzed_meshes_give_the_same_bits(monkeypatch, data):
    count = data.draw(st.integers(1, 12))
    dtype = data.draw(st.sampled_from([np.float32, np.float64]))
    positions = np.array(
        data.draw(st.lists(st.tuples(_VALUES, _VALUES, _VALUES), min_size=count, max_size=count)), dtype=dtype
    )
    if data.draw(st.booleans()):
        positions = positions + np.array(
            data.draw(st.lists(st.floats(-1, 1), min_size=count * 3, max_size=count * 3)), dtype
        ).reshape(-1, 3)
    faces = np.array(data.draw(st.lists(st.tuples(*[st.integers(0, count - 1)] * 3), min_size=1, max_size=40)))
    eye = data.draw(st.tuples(*[st.floats(-5, 5)] * 3))
    size = data.draw(st.tuples(st.integers(1, 64), st.integers(1, 64)))
    if np.allclose(eye, 0):
        eye = (0.0, 0.0, 3.0)
    mvp = perspective(data.draw(st.floats(5, 120)), size[0] / size[1], data.draw(st.floats(1e-3, 1)), 100.0) @ look_at(
        eye, (0.0, 0.0, 0.0), (0.0, 1.0, 0.0) if abs(eye[0]) + abs(eye[2]) > 1e-3 else (1.0, 0.0, 0.0)
    )
    front = data.draw(st.sampled_from([-1, 1]))
    c_result, numpy_result = _both(monkeypatch, lambda: _every_pass(positions, faces, mvp, size, front))
    _assert_same(c_result, numpy_result)


_OBJ_ALPHABET = "vf0123456789-+./eExXpPinaf() \t\r\n\x0b#"


@FUZZ
@given(st.data())
def test_fuzzed_obj_text_reads_the_same(data):
    lines = data.draw(
        st.lists(
            st.one_of(
                st.tuples(
                    st.floats(allow_nan=False, width=data.draw(st.sampled_from([32, 64]))),
                    st.floats(-10, 10),
                    st.floats(-1e30, 1e30),
                ).map(lambda p: "v {!r} {!r} {!r}".format(*p)),
                st.lists(st.integers(-6, 9), min_size=1, max_size=6).map(
                    lambda ids: "f " + " ".join(f"{i}/1" for i in ids)
                ),
                st.text(alphabet=_OBJ_ALPHABET, max_size=24),
            ),
            max_size=30,
        )
    )
    text = ("\n".join(lines) + "\n").encode()
    counts = compiled.obj_counts(text)
    assert mesh_kernels_numpy.obj_counts(text) == counts
    for rooms in (counts, (counts[0], 0)):  # room for every triangle, and none (the ASCII STL reader's)
        out = [(np.full((rooms[0], 3), 7.0), np.full((rooms[1], 3), 7, np.int64)) for _ in range(2)]
        bad = [backend.obj_fill(text, *arrays) for backend, arrays in zip((compiled, mesh_kernels_numpy), out)]
        assert bad[1] == bad[0]
        if not bad[0]:
            for ours, theirs in zip(out[0], out[1]):
                np.testing.assert_array_equal(_bits(ours), _bits(theirs))


@pytest.mark.parametrize(
    "text",
    [
        b"v 1 2 0x1p3\nv 1 2 3x\nv -inf nan 1e999\nv 1-2 3\nv 1,2 3 4\nf 1 2 3\n",
        b"v 0x.8 0X1P-2 +.5e-3\nv 1 2\n3\nf 1 2 -1\n",
        b"v 1 2 3\nv 1 2 3\nv 1 2 3\nf 1 2 \x0b\n3\n",
        b"v 1 2 3\nf 99999999999999999999 1 2\nf +1 2 3/4/5 -1\n",
        b"v\t1\t2\t3\r\nvn 0 0 1\nf 1//1 1//1 1//1\r\n",
        # plain lines, read in bulk: quads, /t/n, negative ids, other statements
        b"v 1 2 3\nv 4 5 6\nvt 0 0\nv 7 8 9e-3\n# c\nv -1 .5 1.\nf 1/1/1 2/2/2 3/3/3 4/4/4\n"
        b"usemtl m\nf -1 -2 -3\nf 1 2\nv 0 0 0\nf 5 4 3 2 1\n",
        b"v 1 2 3\nv 1_0 2 3\nf 1 1 1\n",
        b"v 1 2 3\nf 1 1 1_0\n",
        b"v 1 2 3\nf 1 1 0\n",
    ],
)
def test_the_obj_number_readers_follow_strtod_and_strtoll(text):
    counts = compiled.obj_counts(text)
    assert mesh_kernels_numpy.obj_counts(text) == counts
    out = [(np.full((counts[0], 3), 7.0), np.full((counts[1], 3), 7, np.int64)) for _ in range(2)]
    assert mesh_kernels_numpy.obj_fill(text, *out[1]) == compiled.obj_fill(text, *out[0])
    for ours, theirs in zip(out[0], out[1]):
        np.testing.assert_array_equal(_bits(ours), _bits(theirs))


def test_the_switch_chooses_the_backend(monkeypatch):
    monkeypatch.setenv(mesh_kernels.KERNELS_VARIABLE, "numpy")
    assert mesh_kernels.load() is mesh_kernels_numpy
    monkeypatch.setenv(mesh_kernels.KERNELS_VARIABLE, "fast")
    with pytest.raises(ValueError, match="VIEWER_KERNELS='fast': expected one of auto, c, numpy"):
        mesh_kernels.load()
    assert mesh_kernels.load("auto") is (compiled or mesh_kernels_numpy)
    assert mesh_kernels.name(mesh_kernels.load("numpy")) == "numpy"


def test_a_big_mesh_on_the_numpy_passes_says_so_once(monkeypatch, capsys):
    monkeypatch.setattr(mesh_kernels, "_noticed", set())
    mesh_kernels.note_big_mesh(mesh_kernels_numpy, mesh_kernels.SLOW_PATH_NOTICE_FACES - 1)
    assert capsys.readouterr().err == ""
    for _ in range(2):
        mesh_kernels.note_big_mesh(mesh_kernels_numpy, 10**6)
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "1000000 faces on the NumPy mesh passes" in err
    if compiled is not None:
        monkeypatch.setattr(mesh_kernels, "_noticed", set())
        mesh_kernels.note_big_mesh(compiled, 10**7)
        assert capsys.readouterr().err == ""
