"""The direct PLY and STL readers (viewer/io/ply.py, viewer/io/stl.py) where a file's materials are taken
(viewer/io/materials.py) and where a scene names the file: what trimesh read before, values as
written, one clear line for bad input."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import viewer
from viewer.bench.speed.bigmesh import torus_arrays
from viewer.errors import MeshError
from viewer.inputs import mesh_scene
from viewer.io import materials
from viewer.io.ply import read_ply
from viewer.io.stl import merge_corners, read_ascii_stl, read_stl
from viewer.io.textures import srgb_to_linear
from viewer.mesh import meshes
from viewer.scene import Part, SceneObject

from conftest import mutated_bytes

RGB = [("red", "uchar", "u1"), ("green", "uchar", "u1"), ("blue", "uchar", "u1")]
RGBA = RGB + [("alpha", "uchar", "u1")]
FLOAT_RGB = [("red", "float", "f4"), ("green", "float", "f4"), ("blue", "float", "f4")]
ST = [("s", "float", "f4"), ("t", "float", "f4")]
UV = [("u", "float", "f4"), ("v", "float", "f4")]
TEXTURE_UV = [("texture_u", "double", "f8"), ("texture_v", "double", "f8")]
NORMALS = [("nx", "float", "f4"), ("ny", "float", "f4"), ("nz", "float", "f4")]
FORMATS = ["binary_little_endian", "binary_big_endian", "ascii"]


def vertex_values(extra, count, seed=1):
    """Per property a column: 8-bit colours 0..255, float ones in [0, 1], UVs in [-1, 2]."""
    rng = np.random.default_rng(seed)
    return {
        name: rng.integers(0, 256, count).astype(kind)
        if kind == "u1"
        else (
            rng.random(count) * (1.0 if name in ("red", "green", "blue") else 3.0)
            - (0.0 if name in ("red", "green", "blue") else 1.0)
        ).astype(kind)
        for name, _, kind in extra
    }


def write_ply(path, fmt, positions, faces, extra=(), values=None, comments="", face_extra=""):
    """A PLY of float32 xyz and ``extra`` vertex properties [(name, PLY type, NumPy kind)],
    uchar-counted int triangles; binary in either byte order or ASCII (repr of each value)."""
    props = [("x", "float", "f4"), ("y", "float", "f4"), ("z", "float", "f4")] + list(extra)
    data = {"x": positions[:, 0], "y": positions[:, 1], "z": positions[:, 2], **(values or {})}
    header = (
        f"ply\nformat {fmt} 1.0\n{comments}element vertex {len(positions)}\n"
        + "".join(f"property {kind} {name}\n" for name, kind, _ in props)
        + f"element face {len(faces)}\nproperty list uchar int vertex_indices\n{face_extra}end_header\n"
    )
    order = {"binary_little_endian": "<", "binary_big_endian": ">"}.get(fmt)
    with open(path, "wb") as f:
        f.write(header.encode())
        if order:
            rows = np.empty(len(positions), [(name, order + kind) for name, _, kind in props])
            for name, _, _ in props:
                rows[name] = data[name]
            f.write(rows.tobytes())
            records = np.empty(len(faces), [("n", "u1"), ("v", order + "i4", 3)])
            records["n"], records["v"] = 3, faces
            f.write(records.tobytes())
        else:
            columns = [np.asarray(data[name]).astype(kind).tolist() for name, _, kind in props]
            f.write("".join(" ".join(repr(c[i]) for c in columns) + "\n" for i in range(len(positions))).encode())
            f.write("".join(f"3 {a} {b} {c}\n" for a, b, c in faces.tolist()).encode())
    return data


def trimesh_parts(path):
    """The parts as the trimesh path made them (viewer/io/materials.py before the direct readers)."""
    import trimesh

    return materials.parts_from_trimesh(trimesh.load(path, process=False), path)


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("extra", [RGB, RGBA, RGB + NORMALS], ids=["rgb", "rgba", "rgb_normals"])
def test_8bit_colour_ply_parts_are_what_trimesh_gave(tmp_path, fmt, extra):
    positions, faces = torus_arrays(12, 6)
    path = str(tmp_path / "c.ply")
    data = write_ply(path, fmt, positions, faces, extra, vertex_values(extra, len(positions)))
    (ours,), (theirs,) = materials.read_file_parts(path), trimesh_parts(path)
    assert ours.positions.dtype == np.float32 and ours.faces.dtype == np.int32
    np.testing.assert_array_equal(ours.positions, theirs.positions)
    np.testing.assert_array_equal(ours.faces, theirs.faces)
    np.testing.assert_array_equal(ours.colors, theirs.colors)  # bit for bit: the 256-entry table
    written = np.stack([data[c] for c in ("red", "green", "blue")], 1)
    np.testing.assert_array_equal(ours.colors, srgb_to_linear(written / 255.0))
    assert ours.material == theirs.material == materials.vertex_colour_material() and ours.uvs is None


@pytest.mark.parametrize("fmt", FORMATS)
def test_float_colours_arrive_as_written_where_trimesh_rounded_them_to_8_bits(tmp_path, fmt):
    positions, faces = torus_arrays(12, 6)
    path = str(tmp_path / "f.ply")
    data = write_ply(path, fmt, positions, faces, FLOAT_RGB, vertex_values(FLOAT_RGB, len(positions)))
    (ours,), (theirs,) = materials.read_file_parts(path), trimesh_parts(path)
    written = np.stack([data[c] for c in ("red", "green", "blue")], 1).astype(np.float64)
    np.testing.assert_array_equal(ours.colors, srgb_to_linear(written))
    rounded = srgb_to_linear(np.round(written * 255.0) / 255.0)
    np.testing.assert_array_equal(theirs.colors, rounded)  # what the file's value became before
    assert 0 < np.abs(ours.colors - theirs.colors).max() <= srgb_to_linear(1.0) - srgb_to_linear(1.0 - 0.5 / 255)


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("uv", [ST, UV, TEXTURE_UV], ids=["st", "uv", "texture_uv"])
def test_texture_coordinates_are_kept_and_the_material_is_the_files(tmp_path, fmt, uv):
    """UVs as written. trimesh gave such a PLY its placeholder material (k_d 0.4 times a
    grey 2x2 image, so k_d 0.05) and dropped its colours; the file names neither, so it is
    Material()'s default, or its vertex colours."""
    positions, faces = torus_arrays(12, 6)
    path = str(tmp_path / "uv.ply")
    data = write_ply(path, fmt, positions, faces, uv, vertex_values(uv, len(positions)))
    (ours,), (theirs,) = materials.read_file_parts(path), trimesh_parts(path)
    np.testing.assert_array_equal(ours.uvs, theirs.uvs)
    np.testing.assert_array_equal(ours.uvs, np.stack([data[uv[0][0]], data[uv[1][0]]], 1).astype(np.float64))
    assert ours.material == viewer.Material() and theirs.material.kd_map is not None
    write_ply(path, fmt, positions, faces, RGB + uv, vertex_values(RGB + uv, len(positions)))
    (both,) = materials.read_file_parts(path)
    assert both.material.vertex_colors and both.colors.shape == (len(positions), 3) and both.uvs.shape[1] == 2


def test_what_the_direct_ply_reader_leaves_to_trimesh(tmp_path):
    positions, faces = torus_arrays(8, 4)
    path = str(tmp_path / "t.ply")
    write_ply(
        path,
        "binary_little_endian",
        positions,
        faces,
        ST,
        vertex_values(ST, len(positions)),
        comments="comment TextureFile t.png\n",
    )
    assert read_ply(path, attributes=True) is None and read_ply(path) is not None  # the image: trimesh
    write_ply(
        path,
        "ascii",
        positions,
        faces,
        RGB,
        vertex_values(RGB, len(positions)),
        face_extra="property uchar red\nproperty uchar green\nproperty uchar blue\n",
    )
    assert read_ply(path) is None  # face colours (and here a face line too short for them)
    shorts = [("red", "ushort", "u2"), ("green", "ushort", "u2"), ("blue", "ushort", "u2")]
    write_ply(path, "binary_little_endian", positions, faces, shorts, vertex_values(shorts, len(positions)))
    assert read_ply(path, attributes=True) is None and read_ply(path) is not None
    with open(path, "w") as f:  # a quad in ASCII: trimesh triangulates it
        f.write(
            "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
            "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n"
            "4 0 1 2 3\n"
        )
    assert read_ply(path) is None and meshes.load_mesh(path, ".").face_count == 2


def test_ascii_ply_values_take_their_declared_types(tmp_path):
    path = tmp_path / "a.ply"
    head = (
        "ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 3\nproperty double x\nproperty double y\n"
        "property double z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
        "element face 1\nproperty list uchar uint vertex_indices\nend_header\n"
    )
    path.write_text(head + "0.1 0 0 255 0 0\n1 0 0 0 200 0\n0\t1 0 0 0 7\r\n3 0 1 2\n")
    mesh = read_ply(str(path), attributes=True)
    assert mesh.positions.dtype == np.float64 and mesh.positions[0, 0] == 0.1  # double: as written
    assert mesh.faces.dtype == np.uint32 and mesh.colours.dtype == np.uint8 and mesh.colours[2, 2] == 7
    for body, field in [
        ("0 0 0 256 0 0\n1 0 0 0 0 0\n0 1 0 0 0 0\n3 0 1 2\n", "'red'"),
        ("0 0 0 1.5 0 0\n1 0 0 0 0 0\n0 1 0 0 0 0\n3 0 1 2\n", "'red'"),
        ("0 0 0 0 0 0\n1 0 0 0 0 0\n0 1 0 0 0 0\n3 0 1 2.5\n", "'vertex_indices'"),
        ("0 0 0 0 0 0\n1 0 0 0 0 0\n0 1 0 0 0 x\n3 0 1 2\n", "other than numbers"),
    ]:
        path.write_text(head + body)
        with pytest.raises(MeshError, match=field) as error:
            materials.read_file_parts(str(path))
        assert str(error.value).startswith(str(path)) and "\n" not in str(error.value)


def test_non_finite_values_name_the_file(tmp_path, capsys):
    positions, faces = torus_arrays(8, 4)
    path = str(tmp_path / "n.ply")
    values = vertex_values(FLOAT_RGB + ST, len(positions))
    values["red"][3], values["green"][4], values["s"][5] = np.nan, 2.0, np.inf
    write_ply(path, "binary_little_endian", positions, faces, FLOAT_RGB + ST, values)
    (part,) = materials.read_file_parts(path)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(path in line for line in err)
    assert "2 vertex colours" in err[1] and "1 texture coordinates" in err[0]
    assert part.colors[3, 0] == 0.0 and part.colors[4, 1] == 1.0
    assert part.uvs[5, 0] == 0.0 and part.uvs[5, 1] == values["t"][5]  # the bad coordinate is set to 0
    broken = positions.copy()
    broken[2, 1] = np.nan
    for fmt in FORMATS:
        write_ply(path, fmt, broken, faces)
        with pytest.raises(MeshError, match="non-finite"):
            materials.load_file_parts(path, ".", True)
        with pytest.raises(MeshError, match="non-finite"):
            meshes.load_mesh(path, ".")


# -- STL ----------------------------------------------------------------------------------


def _ascii_stl(positions, faces, name="torus", upper=False, newline="\n"):
    import trimesh

    text = trimesh.Trimesh(positions, faces, process=False).export(file_type="stl_ascii")
    text = text.replace("solid \n", f"solid {name}\n", 1) if text.startswith("solid \n") else text
    return (text.upper() if upper else text).replace("\n", newline)


def test_ascii_stl_reads_what_trimesh_reads(tmp_path):
    import trimesh

    positions, faces = torus_arrays(16, 8)
    path = tmp_path / "t.stl"
    path.write_text(_ascii_stl(positions, faces))
    ours = read_stl(str(path))
    theirs = trimesh.load(str(path), force="mesh", process=False)
    assert ours[0].dtype == np.float64 and ours[1].dtype == np.int32 and len(ours[1]) == len(faces)
    np.testing.assert_array_equal(ours[0][ours[1]], np.asarray(theirs.vertices)[np.asarray(theirs.faces)])
    # two solids, one in capitals with a name holding digits and the word "solid", CRLF lines
    first = _ascii_stl(positions, faces[:100], name="part 7 solid 2e5", upper=True, newline="\r\n")
    path.write_text(first + "\n" + _ascii_stl(positions, faces[100:], name="rest"))
    both = read_stl(str(path))
    np.testing.assert_array_equal(both[0], ours[0])
    np.testing.assert_array_equal(both[1], ours[1])
    assert read_ascii_stl(str(tmp_path / "t.stl")) is not None


@pytest.mark.parametrize("kind", ["binary", "ascii"])
def test_a_dropped_stl_is_the_scenes_mesh_and_draws_as_trimeshs_soup_did(tmp_path, headless, kind):
    """trimesh kept the soup (process=False), in float64; the corners merged by position are
    the weld build_mesh sums smooth normals over, so the normals and the image are the same."""
    import trimesh

    positions, faces = torus_arrays(24, 12)
    path = str(tmp_path / "t.stl")
    if kind == "binary":
        trimesh.Trimesh(positions, faces, process=False).export(path)
    else:
        with open(path, "w") as f:
            f.write(_ascii_stl(positions, faces))
    whole, parts = materials.load_file_parts(path, ".", True)
    scene_mesh = meshes.load_mesh(path, ".")
    np.testing.assert_array_equal(whole.positions, scene_mesh.positions)
    np.testing.assert_array_equal(whole.normals, scene_mesh.normals)
    assert whole.positions.dtype == (np.float32 if kind == "binary" else np.float64)
    assert len(parts) == 1 and parts[0].material == viewer.Material() and whole.vertex_count == len(positions)
    old_whole, old_parts = materials.mesh_parts(trimesh_parts(path), True, "t.stl", path)
    ours = mesh_scene(SceneObject(mesh=path, geometry=whole, materials="file", parts=parts), (96, 80))
    theirs = mesh_scene(
        SceneObject(
            mesh=path, geometry=old_whole, materials="file", parts=[Part(m, mat, n) for m, mat, n in old_parts]
        ),
        (96, 80),
    )
    assert ours.camera == theirs.camera
    image = headless.render(ours)
    assert image[..., 3].sum() > 1000
    np.testing.assert_array_equal(image, headless.render(theirs))


@pytest.mark.parametrize("fmt", FORMATS)
def test_a_dropped_coloured_ply_draws_as_trimeshs_parts_did(tmp_path, headless, fmt):
    positions, faces = torus_arrays(24, 12)
    path = str(tmp_path / "c.ply")
    write_ply(path, fmt, positions, faces, RGBA, vertex_values(RGBA, len(positions)))
    ours = viewer.inputs.as_scene(path, (96, 80))
    old_whole, old_parts = materials.mesh_parts(trimesh_parts(path), True, "c.ply", path)
    theirs = mesh_scene(
        SceneObject(
            mesh=path, geometry=old_whole, materials="file", parts=[Part(m, mat, n) for m, mat, n in old_parts]
        ),
        (96, 80),
    )
    assert ours.camera == theirs.camera and ours.objects[0].geometry.positions.dtype == np.float32
    image = headless.render(ours)
    assert np.ptp(image[image[..., 3] > 0][:, 0]) > 0.1  # the colours show
    np.testing.assert_array_equal(image, headless.render(theirs))


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_merged_corners_have_the_soups_normals(dtype):
    positions, faces = torus_arrays(32, 16)
    positions = positions.astype(dtype)
    positions[5] = [0.0, -0.0, 0.0]  # -0.0 and 0.0 are one position
    soup = positions[faces].reshape(-1, 3)
    soup[np.flatnonzero((faces == 5).ravel())[1], 1] = 0.0
    merged, indices = merge_corners(soup)
    assert len(merged) == len(positions) and indices.dtype == np.int32
    np.testing.assert_array_equal(merged[indices].reshape(-1, 3), soup)  # (== : -0.0 == 0.0)
    ours, theirs = meshes.build_mesh(merged, indices), meshes.build_mesh(soup, np.arange(len(soup)).reshape(-1, 3))
    np.testing.assert_array_equal(ours.normals[indices].reshape(-1, 3), theirs.normals)
    assert ours.stats == theirs.stats and ours.closed and theirs.closed
    sheet = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 0], [0, 1, 0], [1, 0, 0]], dtype)  # faces cancel
    merged, indices = merge_corners(sheet)
    ours, theirs = meshes.build_mesh(merged, indices), meshes.build_mesh(sheet, np.arange(6).reshape(2, 3))
    np.testing.assert_array_equal(ours.normals[indices].reshape(-1, 3), theirs.normals)  # the same fallback
    assert ours.stats == theirs.stats and ours.stats["degenerate_normals"] == 3


def test_ascii_stl_errors_are_one_line(tmp_path):
    positions, faces = torus_arrays(4, 3)
    text = _ascii_stl(positions, faces)
    nan_normal = re.sub(r"facet normal [^\n]*", "facet normal nan nan nan", text, count=1)
    path = tmp_path / "bad.stl"
    path.write_text(nan_normal)  # degenerate facets' normals (some exporters write NaN): not used
    assert np.isfinite(meshes.load_mesh(str(path), ".").positions).all()
    for broken, message in [
        (text.replace("vertex", "vertx", 1), "vertex lines"),
        (text.replace("vertex ", "vertex 2x", 1), "without three numbers"),
        (re.sub(r"vertex \S+ \S+ \S+", "vertex 1 2", text, count=1), "without three numbers"),
        (nan_normal.replace("vertex ", "vertex nan ", 1), "non-finite"),
        (re.sub(r"vertex \S+", "vertex 1e999", text, count=1), "non-finite"),
        (text + "f 1 2 3\n", "vertex lines"),
        (text[: len(text) // 2], "vertex lines"),
    ]:
        path.write_text(broken)
        with pytest.raises(MeshError, match=message) as error:
            meshes.load_mesh(str(path), ".")
        assert str(error.value).startswith(str(path)) and "\n" not in str(error.value)


# -- the parts cache ---------------------------------------------------------------------


def test_parts_are_cached_up_to_the_big_mesh_size(tmp_path, monkeypatch):
    positions, faces = torus_arrays(8, 4)
    path = str(tmp_path / "c.ply")
    write_ply(path, "binary_little_endian", positions, faces, RGB, vertex_values(RGB, len(positions)))
    first, again = materials.read_file_parts(path), materials.read_file_parts(path)
    assert first[0] is again[0]
    monkeypatch.setattr(meshes, "FILE_CACHE_MAX_FACES", len(faces) - 1)
    write_ply(path, "binary_little_endian", positions, faces, RGB, vertex_values(RGB, len(positions), seed=2))
    fresh, again = materials.read_file_parts(path), materials.read_file_parts(path)
    assert fresh[0] is not again[0] and fresh[0] is not first[0]
    np.testing.assert_array_equal(fresh[0].colors, again[0].colors)


# -- mutated files: a mesh or one MeshError line naming the file, never a crash -------------

MUTATIONS = settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def _reads_or_refuses(path):
    for load in (lambda: materials.load_file_parts(str(path), ".", True)[0], lambda: meshes.load_mesh(str(path), ".")):
        materials._PARTS_CACHE.clear()
        meshes._FILE_CACHE.clear()
        try:
            mesh = load()
        except MeshError as exc:
            assert str(exc).startswith(str(path)) and "\n" not in str(exc)
            continue
        assert mesh.face_count > 0 and np.isfinite(mesh.normals).all()
        assert mesh.colors is None or np.isfinite(mesh.colors).all()


@MUTATIONS
@given(st.data())
def test_mutated_coloured_ply_loads_or_is_refused(tmp_path, data):
    fmt = data.draw(st.sampled_from(FORMATS))
    positions, faces = torus_arrays(5, 3)
    path = tmp_path / "m.ply"
    extra = data.draw(st.sampled_from([RGB + ST, FLOAT_RGB + UV, RGBA + NORMALS + TEXTURE_UV]))
    write_ply(str(path), fmt, positions, faces, extra, vertex_values(extra, len(positions)))
    raw = path.read_bytes()
    body = raw.index(b"end_header\n") + len(b"end_header\n")
    alphabet = list(b"0123456789 .-+e\nnaifx") if fmt == "ascii" else None
    mutated = mutated_bytes(raw, data, body, alphabet)
    if data.draw(st.booleans()):  # a wrong count in the header
        count = data.draw(st.sampled_from([b"0", b"1", b"2", b"99", b"4294967296", b"-3", b"x"]))
        element = data.draw(st.sampled_from([b"element vertex ", b"element face "]))
        at = mutated.index(element) + len(element)
        mutated = mutated[:at] + count + mutated[mutated.index(b"\n", at) :]
    path.write_bytes(mutated)
    _reads_or_refuses(path)


@MUTATIONS
@given(st.data())
def test_mutated_stl_loads_or_is_refused(tmp_path, data):
    import trimesh

    positions, faces = torus_arrays(5, 3)
    path = tmp_path / "m.stl"
    if data.draw(st.booleans()):
        raw = _ascii_stl(positions, faces).encode()
        raw = mutated_bytes(raw, data, 0, list(b"0123456789 .-+e\nvertexnormalfacetloopsolidinf"))
    else:
        raw = trimesh.Trimesh(positions, faces, process=False).export(file_type="stl")
        raw = mutated_bytes(raw, data, 80)
    path.write_bytes(raw)
    _reads_or_refuses(path)
