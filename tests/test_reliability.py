"""Bad input and faults: the loader, mesh files, the environment, output files.

Every bad input either loads a valid scene or raises the project's SceneError
naming the file and the field; never any other exception, never a crash.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import viewer
from viewer import SceneError, scene_from_dict
from viewer.errors import OutputError
from viewer.io.images import write_npy, write_png

from conftest import SCENES

DEFAULT = os.path.join(SCENES, "default.toml")
FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# -- the scene loader, fuzzed ------------------------------------------------------------

numbers = st.one_of(
    st.integers(-(10**20), 10**20),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1e308, -1e-308, 5e-324, 2**63]),
)
scalars = st.one_of(numbers, st.booleans(), st.text(max_size=8), st.none())
vectors = st.lists(numbers, min_size=0, max_size=5)
values = st.one_of(scalars, vectors, st.dictionaries(st.text(max_size=6), scalars, max_size=3))

FIELDS = {
    "render": ["size", "specular", "shading", "background", "samples"],
    "camera": ["eye", "target", "up", "fov_y", "near", "far"],
    "ambient": ["color"],
    "eye_attenuation": ["model", "coefficients"],
}
LIGHT_FIELDS = ["type", "position", "direction", "color", "intensity", "attenuation", "coefficients", "enabled"]
OBJECT_FIELDS = ["mesh", "translate", "rotate", "scale", "smooth"]
MATERIAL_FIELDS = ["ka", "kd", "ks", "shininess"]
GOOD_VALUES = {
    "specular": "phong",
    "shading": "vertex",
    "type": "directional",
    "attenuation": "physical",
    "model": "plausible",
    "mesh": "builtin:cube",
    "size": [8, 8],
    "samples": 4,
}


def table(fields):
    keys = st.one_of(st.sampled_from(fields), st.text(max_size=6))
    picks = st.one_of(values, st.sampled_from([GOOD_VALUES.get(f, 1.0) for f in fields]))
    return st.dictionaries(keys, picks, max_size=len(fields) + 1)


documents = st.fixed_dictionaries(
    {},
    optional={
        **{section: table(fields) for section, fields in FIELDS.items()},
        "lights": st.one_of(st.lists(table(LIGHT_FIELDS), max_size=3), values),
        "objects": st.one_of(
            st.lists(
                st.one_of(
                    table(OBJECT_FIELDS),
                    st.builds(
                        lambda t, m: {**t, "mesh": "builtin:cube", "material": m},
                        table(OBJECT_FIELDS),
                        table(MATERIAL_FIELDS),
                    ),
                ),
                max_size=2,
            ),
            values,
        ),
        "extra": values,
    },
)


@FUZZ
@given(documents)
def test_fuzzed_documents_load_or_raise_scene_error(doc):
    try:
        scene = scene_from_dict(doc, ".", "fuzz.toml")
    except SceneError as exc:
        message = str(exc)
        assert message.startswith("fuzz.toml") and "\n" not in message
        return
    # it loaded: then it must be a fully valid scene
    assert scene.objects and all(o.geometry.face_count > 0 for o in scene.objects)
    assert all(math.isfinite(x) for o in scene.objects for x in o.translate + o.scale)


VALID_TEXT = open(DEFAULT, encoding="utf-8").read()


@FUZZ
@given(st.data())
def test_mutated_scene_text_loads_or_raises_scene_error(tmp_path_factory, data):
    text = VALID_TEXT
    for _ in range(data.draw(st.integers(1, 4))):
        i = data.draw(st.integers(0, len(text)))
        j = data.draw(st.integers(i, min(len(text), i + 12)))
        text = text[:i] + data.draw(st.text(max_size=6)) + text[j:]
    path = tmp_path_factory.mktemp("mut") / "scene.toml"
    path.write_bytes(text.encode("utf-8", errors="replace"))  # lone surrogates become "?"
    try:
        viewer.load_scene(str(path))
    except SceneError as exc:
        assert str(exc).startswith(str(path)) and "\n" not in str(exc)


@pytest.mark.parametrize("name", ["sc\u00e8ne \u2603.toml", "\u573a\u666f.toml", "with space.toml"])
def test_unicode_paths(tmp_path, name):
    path = tmp_path / name
    path.write_text('[[objects]]\nmesh = "builtin:cube"\n', encoding="utf-8")
    assert viewer.load_scene(str(path)).objects
    with pytest.raises(SceneError, match="not found"):
        viewer.load_scene(str(tmp_path / ("missing " + name)))


def test_scene_files_cannot_run_code(tmp_path):
    marker = tmp_path / "pwned"
    payload = f"__import__('os').system('touch {marker}')"
    path = tmp_path / "evil.toml"
    path.write_text(f'[[objects]]\nmesh = "{payload}"\n[render]\nspecular = "{payload}"\n')
    with pytest.raises(SceneError):
        viewer.load_scene(str(path))
    assert not marker.exists()
    from viewer import scene
    from viewer.io import scene_load, scene_meshes

    for module in (scene, scene_load, scene_meshes):  # the classes and the loader
        source = open(module.__file__).read()
        for forbidden in ("eval(", "exec(", "pickle", "yaml", "import_module"):
            assert forbidden not in source, (module.__name__, forbidden)


# -- mesh files: truncated, corrupted, degenerate, huge ------------------------------------


def exported(tmp_path, fmt):
    import trimesh

    path = tmp_path / f"ball.{fmt}"
    trimesh.creation.icosphere(subdivisions=2).export(str(path))
    return path.read_bytes()


@pytest.mark.parametrize("fmt", ["obj", "ply", "stl", "glb", "off"])
def test_truncated_and_corrupted_meshes(tmp_path, fmt):
    import random

    original = exported(tmp_path, fmt)
    rng = random.Random(fmt)
    cases = [original[:n] for n in (0, 1, 16, 84, len(original) // 3, len(original) // 2, len(original) - 7)]
    for _ in range(12):
        damaged = bytearray(original)
        for _ in range(rng.randint(1, 24)):
            damaged[rng.randrange(len(damaged))] = rng.randrange(256)
        cases.append(bytes(damaged))
    outcomes = {"loaded": 0, "refused": 0}
    for k, data in enumerate(cases):
        mesh_path = tmp_path / f"case{k}.{fmt}"
        mesh_path.write_bytes(data)
        scene_path = tmp_path / f"case{k}.toml"
        scene_path.write_text(f'[[objects]]\nmesh = "case{k}.{fmt}"\n')
        try:
            scene = viewer.load_scene(str(scene_path))
        except SceneError as exc:
            assert "\n" not in str(exc) and "objects[0].mesh" in str(exc)
            outcomes["refused"] += 1
            continue
        mesh = scene.objects[0].geometry
        assert mesh.face_count > 0 and np.isfinite(mesh.positions).all() and np.isfinite(mesh.normals).all()
        assert mesh.indices.max() < mesh.vertex_count
        outcomes["loaded"] += 1
    assert outcomes["refused"] >= 1  # at least the empty file


def test_out_of_range_indices_and_no_faces(tmp_path):
    (tmp_path / "oob.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    (tmp_path / "oob.toml").write_text('[[objects]]\nmesh = "oob.obj"\n')
    with pytest.raises(SceneError, match="oob.obj"):
        viewer.load_scene(str(tmp_path / "oob.toml"))
    from viewer.errors import MeshError
    from viewer.mesh.meshes import validate_arrays

    with pytest.raises(MeshError, match="out of range"):
        validate_arrays(np.zeros((3, 3)), np.array([[0, 1, 3]]), "x.ply")
    with pytest.raises(MeshError, match="no triangle faces"):
        validate_arrays(np.zeros((3, 3)), np.zeros((0, 3), int), "x.ply")


def test_mesh_too_large_for_memory_is_refused_in_one_line(tmp_path, monkeypatch):
    """No fixed face cap: a mesh is refused when its estimated load exceeds the available
    memory (faked here at 1 GiB), before its arrays are read, in one line naming the file."""
    from viewer.errors import MeshError
    from viewer.io import mesh_memory
    from viewer.io.ply import write_binary_ply
    from viewer.mesh import meshes

    path = tmp_path / "big.ply"
    positions, faces = meshes.icosphere(3)
    write_binary_ply(str(path), positions, faces)
    faces_claimed = 20_000_000  # the header claims 20 M faces; the body is never read
    body = path.read_bytes().replace(f"element face {len(faces)}".encode(), f"element face {faces_claimed}".encode())
    path.write_bytes(body)
    monkeypatch.setattr(mesh_memory, "available_memory", lambda: 2**30)
    monkeypatch.setattr(np, "fromfile", None)  # reading the arrays would fail differently
    with pytest.raises(MeshError) as info:
        meshes.load_mesh(str(path), ".")
    message = str(info.value)
    assert "\n" not in message and "big.ply" in message and "too large for memory" in message
    assert "20,000,000 faces" in message and "1.0 GiB is available" in message


# Peak memory allowed for loading a 2-million-face mesh (binary PLY, 38 MB): the file's arrays
# in float64/int64 plus normals and welding work arrays are ~0.5 GB; 1.5 GB leaves room for numpy
# temporaries and the interpreter (~100 MB) while catching a quadratic or copy-happy loader.
LARGE_MESH_MEMORY_LIMIT_MB = 1500


def test_two_million_face_mesh_loads_within_bounded_memory(tmp_path):
    script = f"""
import sys, numpy as np, trimesh
sys.path.insert(0, {os.getcwd()!r})
from viewer.mesh import meshes
n = 1000
g = np.linspace(0, 1, n + 1)
x, y = np.meshgrid(g, g, indexing="ij")
v = np.stack([x.ravel(), y.ravel(), np.sin(7 * x.ravel()) * 0.1], 1)
idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
f = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
trimesh.Trimesh(v, f, process=False).export({str(tmp_path / "big.ply")!r})
del v, f, a, b, c, d, idx, x, y
def high_water_kib():
    # VmHWM belongs to this process image; ru_maxrss would also count the forking parent's
    # peak (Linux keeps it across exec), i.e. the whole pytest run's.
    return int(next(l for l in open("/proc/self/status") if l.startswith("VmHWM:")).split()[1])
before = high_water_kib()
m = meshes.load_mesh({str(tmp_path / "big.ply")!r}, ".")
peak = high_water_kib()
print(m.face_count, before // 1024, peak // 1024)
"""
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    faces, before_mb, peak_mb = map(int, r.stdout.split())
    assert faces == 2_000_000
    assert peak_mb < LARGE_MESH_MEMORY_LIMIT_MB, f"peak RSS {peak_mb} MB"


# -- the environment: no EGL, no display, GL below 3.3 -------------------------------------


def run_cli(*args, env_extra=None, drop=("DISPLAY", "WAYLAND_DISPLAY")):
    env = {k: v for k, v in os.environ.items() if k not in drop}
    env.update(env_extra or {})
    return subprocess.run([sys.executable, "-m", "viewer", *args], capture_output=True, text=True, env=env, timeout=120)


@pytest.mark.parametrize(
    "env_extra,words",
    [
        ({"__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent/egl_vendor.json"}, "cannot create a headless OpenGL context"),
        ({"MESA_GL_VERSION_OVERRIDE": "3.1"}, "OpenGL 3.3 or newer is required"),
    ],
    ids=["no-egl", "gl-3.1"],
)
def test_missing_gl_is_one_clear_message(tmp_path, env_extra, words):
    out = tmp_path / "o.png"
    r = run_cli("render", DEFAULT, "-o", str(out), env_extra=env_extra)
    assert r.returncode == 2
    assert words in r.stderr and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert not out.exists()


def test_a_bad_scene_is_reported_before_a_missing_gl(tmp_path):
    # the scene is checked before any context is made: its error wins
    scene = tmp_path / "bad.toml"
    scene.write_text('[render]\nsize = [1, 2, 3]\n[[objects]]\nmesh = "builtin:sphere"\n')
    r = run_cli(
        "render",
        str(scene),
        "-o",
        str(tmp_path / "o.png"),
        env_extra={"__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent/egl_vendor.json"},
    )
    assert r.returncode == 2 and r.stderr.startswith(f"error: {scene}: render.size: must be [width, height]")
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "o.png").exists()


def test_no_display_is_one_clear_message():
    r = run_cli("view", DEFAULT)
    assert r.returncode == 2 and "no display" in r.stderr and "Traceback" not in r.stderr


# -- output files: atomic, never partial, existing files kept -----------------------------

IMAGE = np.ones((4, 5, 4), np.float32) * 0.5


def test_unwritable_targets_fail_cleanly(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    for target in (tmp_path / "nodir" / "a.png", blocker / "a.png", tmp_path):
        with pytest.raises(OutputError) as info:
            write_png(str(target), IMAGE)
        assert str(target) in str(info.value) and "\n" not in str(info.value)
    assert sorted(os.listdir(tmp_path)) == ["file"]  # no temporary left behind


def test_failed_write_leaves_existing_file_and_no_partial(tmp_path, monkeypatch):
    target = tmp_path / "shot.npy"
    target.write_bytes(b"previous")

    def failing_save(fh, array):
        fh.write(b"partial")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "save", failing_save)
    with pytest.raises(OutputError, match="No space left"):
        write_npy(str(target), IMAGE)
    assert target.read_bytes() == b"previous"
    assert os.listdir(tmp_path) == ["shot.npy"]


def test_failed_rename_leaves_existing_file(tmp_path, monkeypatch):
    target = tmp_path / "shot.png"
    target.write_bytes(b"previous")

    def failing_replace(src, dst):
        raise OSError(13, "Permission denied")

    monkeypatch.setattr(os, "replace", failing_replace)
    with pytest.raises(OutputError, match="Permission denied"):
        write_png(str(target), IMAGE)
    assert target.read_bytes() == b"previous"
    assert os.listdir(tmp_path) == ["shot.png"]


def test_cli_render_to_unwritable_path(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    r = run_cli("render", DEFAULT, "-o", str(blocker / "o.png"), "--size", "16x16")
    assert r.returncode == 2 and "cannot write" in r.stderr and "Traceback" not in r.stderr
