"""The viewer's GL-free logic: the file watcher, the orbit camera, picking and the vector
terms, the error view's tiles and statistics, and the controls' validation."""

from __future__ import annotations

import math
import os
import re
import stat
import subprocess
import sys
import time

import numpy as np
import pytest

import viewer
from viewer import reference
from viewer.app import control_table as T
from viewer.app import controls as S
from viewer.app import lights as L
from viewer.app.camera import MIN_POLAR_ANGLE, OrbitCamera, scene_bounds
from viewer.app.document import watch
from viewer.app.document.watch import SETTLE_NS, FileWatcher
from viewer.app.errorview.comparison import error_stats, heat_colors, heat_legend, render_reference
from viewer.app.input.picking import camera_ray, pick, surface_report
from viewer.features import derive_features
from viewer.scene import Camera

from conftest import SCENES


def settled(watcher):
    """Poll once the last write is older than the watcher's settle time."""
    time.sleep(SETTLE_NS / 1e9 + 0.002)
    return watcher.poll()


def sphere_scene(**material):
    return viewer.scene_from_dict(
        {
            "camera": {"eye": [0.4, 0.3, 3.0]},
            "ambient": {"color": 0.1},
            "eye_attenuation": {"model": "plausible", "coefficients": [1.0, 0.0, 0.02]},
            "lights": [
                {"type": "point", "position": [2.0, 2.0, 3.0], "attenuation": "physical", "intensity": 12.0},
                {"type": "directional", "direction": [1.0, -0.5, -0.6], "color": [0.3, 0.4, 0.7]},
            ],
            "objects": [
                {
                    "mesh": "builtin:sphere",
                    "rotate": [10.0, 20.0, 0.0],
                    "scale": [1.0, 0.8, 1.2],
                    "material": {"kd": [0.8, 0.4, 0.2], "ks": 0.5, "shininess": 40.0, **material},
                }
            ],
        }
    )


# --- the watcher -------------------------------------------------------------------


def test_watcher_reports_content_changes_once(tmp_path):
    path = tmp_path / "a.glsl"
    path.write_text("one")
    w = FileWatcher([str(path)])
    assert settled(w) == []
    path.write_text("two")
    assert settled(w) == [str(path)]
    assert settled(w) == []  # once
    os.utime(path)  # a touch is not an edit
    path.write_text("two")  # nor is saving the same text
    assert settled(w) == []


def test_watcher_sees_a_same_size_save_within_one_timestamp_tick(tmp_path):
    path = tmp_path / "a.glsl"
    path.write_text("aaaa")
    w = FileWatcher([str(path)])
    st = os.stat(path)
    path.write_text("bbbb")
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns))  # as if the clock had not ticked
    assert settled(w) == [str(path)]


def test_watcher_waits_for_a_save_in_progress(tmp_path, monkeypatch):
    """An editor truncates, then writes: the empty file in between is not a reload."""
    monkeypatch.setattr(watch, "EMPTY_GRACE_NS", 100_000_000)  # the test need not wait 1 s
    path = tmp_path / "a.glsl"
    path.write_text("old text")
    w = FileWatcher([str(path)])
    path.write_text("")  # truncated...
    assert settled(w) == []  # ...an empty file gets a grace period
    path.write_text("new text")  # ...written
    assert w.poll() == []  # modified this instant: not yet
    assert settled(w) == [str(path)]  # once, complete
    path.write_text("")  # really emptied: reported after the grace
    time.sleep(watch.EMPTY_GRACE_NS / 1e9 + 0.01)
    assert w.poll() == [str(path)]


def test_watcher_sees_saves_by_rename_and_deletion(tmp_path):
    path = tmp_path / "a.glsl"
    path.write_text("one")
    w = FileWatcher([str(path)])
    tmp = tmp_path / "a.glsl.tmp"
    tmp.write_text("three")
    os.replace(tmp, path)  # how many editors save
    assert settled(w) == [str(path)]
    path.unlink()
    assert w.poll() == [str(path)]  # gone: a change (its content is "none")
    assert w.poll() == []
    path.write_text("three")
    assert settled(w) == [str(path)]  # back


def test_watcher_baseline_is_the_text_actually_used(tmp_path):
    """A save between compiling a file and starting to watch it is not lost."""
    path = tmp_path / "a.glsl"
    path.write_text("compiled text")
    compiled = path.read_text()
    path.write_text("saved meanwhile")
    w = FileWatcher()
    w.watch(str(path), content=compiled)
    assert settled(w) == [str(path)]
    w.set_paths([])
    assert w.paths == set()


# --- the camera ----------------------------------------------------------------------


def test_orbit_keeps_target_and_distance_and_stays_off_the_pole():
    home = Camera(eye=(0.0, 1.0, 4.0), target=(0.2, 0.1, 0.0), fov_y=40.0)
    c = OrbitCamera(home)
    d = c.distance
    c.orbit(80.0, 30.0)
    assert c.camera.target == home.target
    assert c.distance == pytest.approx(d, rel=1e-12)
    assert c.camera.eye[0] < home.eye[0]  # dragging right moves the eye left
    for dy, limit in ((1e6, MIN_POLAR_ANGLE), (-1e6, math.pi - MIN_POLAR_ANGLE)):  # far past the top, bottom
        c.orbit(0.0, dy)
        offset = np.subtract(c.camera.eye, c.camera.target)
        assert math.acos(offset[1] / np.linalg.norm(offset)) == pytest.approx(limit, abs=1e-9)
        assert np.isfinite(c.camera.view_matrix()).all()  # look_at still well defined
        assert c.distance == pytest.approx(d, rel=1e-12)
    c.reset()
    assert c.camera == home


def test_pan_moves_the_target_with_the_cursor():
    c = OrbitCamera(Camera(eye=(0.0, 0.0, 4.0), fov_y=40.0))
    c.pan(-100.0, 0.0, viewport_height=200)  # drag left by half the viewport height
    per_pixel = 2 * 4.0 * math.tan(math.radians(20.0)) / 200
    np.testing.assert_allclose(c.camera.target, (100 * per_pixel, 0.0, 0.0), atol=1e-12)
    np.testing.assert_allclose(np.subtract(c.camera.eye, c.camera.target), (0.0, 0.0, 4.0), atol=1e-12)


def test_zoom_and_fit():
    scene = sphere_scene()
    c = OrbitCamera(scene.camera)
    d = c.distance
    c.zoom(3.0)
    assert c.distance == pytest.approx(d * 0.9**3)
    c.zoom(-1e6)
    assert c.distance == pytest.approx(d * 1e3)  # clamped
    center, radius = scene_bounds(scene)
    c.fit(center, radius, aspect=0.5)  # a tall window: the horizontal view is narrower
    cam = c.camera
    positions = scene.objects[0].geometry.positions
    m = scene.objects[0].model_matrix()
    world = positions @ m[:3, :3].T + m[:3, 3]
    clip = np.hstack([world, np.ones((len(world), 1))]) @ (cam.projection_matrix(0.5) @ cam.view_matrix()).T
    ndc = clip[:, :3] / clip[:, 3:]
    assert np.abs(ndc).max() < 1.0  # every vertex inside the view
    assert np.abs(ndc[:, 0]).max() > 0.6  # and it fills it


# --- picking and the vector overlay ---------------------------------------------------


@pytest.mark.parametrize("specular", ["phong", "blinn"])
def test_picked_terms_reproduce_the_reference_pixel(specular):
    """The ray through a pixel centre meets the surface where the rasteriser samples it, so
    the terms add up to the reference's pixel value (float64 both: 1e-9)."""
    scene = sphere_scene()
    size = (64, 48)
    features = derive_features(scene, specular=specular)
    ref = reference.render(scene, size=size, features=features, dtype=np.float64)
    image_float64 = reference.pipeline.render_frame(scene, *size, features, scene.camera, np.float64)
    checked = 0
    for row, col in [(24, 32), (14, 25), (30, 40), (20, 20)]:
        hit = pick(scene, scene.camera, size, (col + 0.5, row + 0.5))
        assert hit is not None and ref[row, col, 3] == 1.0
        report = surface_report(scene, scene.camera, hit, features)
        np.testing.assert_allclose(report.radiance, image_float64[row, col, :3], rtol=1e-9, atol=1e-12)
        total = report.eye_attenuation * (report.ambient + sum(t.diffuse + t.specular for t in report.lights))
        np.testing.assert_allclose(total, report.radiance, rtol=1e-12, atol=1e-15)
        for t in report.lights:
            assert np.linalg.norm(t.l) == pytest.approx(1.0)
            np.testing.assert_allclose(t.r, 2 * t.n_dot_l * report.n - t.l, atol=1e-12)
            np.testing.assert_allclose(t.h, (t.l + report.v) / np.linalg.norm(t.l + report.v), atol=1e-12)
        checked += 1
    assert checked == 4


def test_pick_misses_the_background_and_maps_view_vectors_to_world():
    scene = sphere_scene()
    assert pick(scene, scene.camera, (64, 48), (0.5, 0.5)) is None
    origin, direction = camera_ray(scene.camera, (64, 48), (32.0, 24.0))
    view_dir = np.subtract(scene.camera.target, scene.camera.eye)
    np.testing.assert_allclose(direction, view_dir / np.linalg.norm(view_dir), atol=1e-12)
    hit = pick(scene, scene.camera, (64, 48), (32.0, 24.0))
    report = surface_report(scene, scene.camera, hit, derive_features(scene))
    to_eye = np.subtract(scene.camera.eye, hit.point)
    np.testing.assert_allclose(report.world(report.v), to_eye / np.linalg.norm(to_eye), atol=1e-12)


# --- the error view ---------------------------------------------------------------------


def test_tiles_assemble_the_exact_reference_frame():
    scene = sphere_scene()
    size = (53, 37)  # odd sizes: uneven tiles
    phong, blinn = derive_features(scene, specular="phong"), derive_features(scene, specular="blinn")
    image, planes = render_reference(scene, scene.camera, size, [(phong, 0, 20), (blinn, 20, 33)], strips=5)
    full_phong, buffers = reference.render_buffers(scene, size=size, features=phong)
    full_blinn = reference.render(scene, size=size, features=blinn)
    np.testing.assert_array_equal(image[:, :20], full_phong[:, :20])
    np.testing.assert_array_equal(image[:, 20:], full_blinn[:, 20:])
    np.testing.assert_array_equal(planes["object"], buffers["object"])
    progress = []
    assert render_reference(scene, scene.camera, size, phong, strips=4, progress=progress.append) is not None
    assert progress == [0.25, 0.5, 0.75, 1.0]
    assert render_reference(scene, scene.camera, size, phong, cancelled=lambda: True) is None


def test_error_stats_and_heat_colours():
    scene = sphere_scene()
    size = (40, 30)
    ref, buffers = reference.render_buffers(scene, size=size)
    interior = (ref[..., 3] > 0) & ~reference.silhouette_mask(buffers)
    row, col = np.argwhere(interior)[interior.sum() // 2]
    gpu = ref.copy()
    gpu[row, col, 0] += 0.25  # one wrong pixel, inside the sphere
    stats = error_stats(gpu, ref, buffers)
    assert stats.worst_pixel == (row, col)
    assert stats.max_error == pytest.approx(0.25 / max(1.0, abs(ref[row, col, 0])), rel=1e-6)
    assert stats.max_off_silhouette == stats.max_error
    assert stats.rms_error == pytest.approx(stats.max_error / math.sqrt(stats.covered), rel=1e-6)
    assert stats.rms_off_silhouette == pytest.approx(stats.max_error / math.sqrt(interior.sum()), rel=1e-6)
    assert stats.edge_pixels_over == 0
    assert stats.summary == f"max {stats.max_error:.2g} RMS {stats.rms_off_silhouette:.2g}"
    edges = (ref[..., 3] > 0) & reference.silhouette_mask(buffers)
    edge_row, edge_col = np.argwhere(edges)[0]
    with_edge = gpu.copy()
    with_edge[edge_row, edge_col, 2] += 0.75  # a silhouette pixel: not in the figures, counted
    edged = error_stats(with_edge, ref, buffers)
    assert edged.max_off_silhouette == stats.max_off_silhouette and edged.edge_pixels_over == 1
    assert edged.summary == stats.summary and stats.edge_note == "" and edged.edge_note == "1 edge px differ"
    gpu[0, 0, 1] += 0.5  # a background pixel: counted, but it is not interior
    stats = error_stats(gpu, ref, buffers)
    assert stats.max_error == pytest.approx(0.5, rel=1e-6) and stats.max_off_silhouette < 0.5
    colours = heat_colors(np.array([[0.0, 1e-7, 1e-4, 1e-2, 1.0, 10.0]]))
    brightness = colours[0, :, :3].astype(int).sum(axis=-1)
    assert list(brightness) == sorted(brightness) and brightness[0] == 0 and brightness[-1] == 3 * 255
    assert heat_legend(16).shape == (1, 16, 4)


# --- controls ---------------------------------------------------------------------------


def test_controls_cover_every_editable_quantity():
    scene = sphere_scene()
    keys = {c.key for c in T.scene_controls(scene, S.ViewOptions())}
    assert {
        "render.specular",
        "render.shading",
        "view.uber",
        "ambient",
        "eye_attenuation.model",
        "eye_attenuation.coefficients",
    } <= keys
    for name in ("ka", "kd", "ks", "shininess"):
        assert f"objects[0].material.{name}" in keys
    for j in (0, 1):
        for name in ("enabled", "type", "color", "intensity", "position", "direction", "attenuation", "coefficients"):
            assert f"lights[{j}].{name}" in keys
    shininess = next(c for c in T.scene_controls(scene, S.ViewOptions()) if c.key.endswith("shininess"))
    assert shininess.logarithmic and shininess.minimum == 0.0 and shininess.maximum >= 1e4


def test_controls_apply_only_where_they_mean_something():
    scene = sphere_scene()
    controls = {c.key: c for c in T.scene_controls(scene, S.ViewOptions())}
    applies = {k for k, c in controls.items() if T.control_applies(c, scene)}
    assert "lights[0].position" in applies and "lights[0].direction" not in applies
    assert "lights[1].direction" in applies and "lights[1].attenuation" not in applies
    assert "lights[0].coefficients" not in applies  # physical: no F0 F1 F2
    controls["lights[0].attenuation"].set("plausible")
    assert T.control_applies(controls["lights[0].coefficients"], scene)
    assert "eye_attenuation.coefficients" in applies


def test_adding_and_removing_lights():
    scene = sphere_scene()
    light = L.add_light(scene, "directional")
    assert scene.lights[-1] is light and light.type == "directional"
    L.remove_light(scene, 0)
    assert len(scene.lights) == 2
    with pytest.raises(ValueError):
        L.remove_light(scene, 5)
    while len(scene.lights) < viewer.scene.MAX_LIGHTS:
        L.add_light(scene)
    with pytest.raises(ValueError, match="at most"):
        L.add_light(scene)


def _leaf_fields(obj, path=""):
    """(path, owner, field name, value) of every non-dataclass field under ``obj``."""
    import dataclasses

    items = (
        [(f"{path}[{i}]", v) for i, v in enumerate(obj)]
        if isinstance(obj, list)
        else [(f"{path}.{f.name}", getattr(obj, f.name)) for f in dataclasses.fields(obj)]
    )
    for where, value in items:
        if (
            dataclasses.is_dataclass(value) and type(value).__module__ in ("viewer.scene", "viewer.surface")
        ) or isinstance(value, list):
            yield from _leaf_fields(value, where)
        elif not isinstance(obj, list):
            yield where, obj, where.rsplit(".", 1)[1], value


def _changed(value):
    if isinstance(value, bool):
        return not value
    if isinstance(value, (int, float)):
        return value + 1
    if isinstance(value, str):
        return value + "-changed"
    if isinstance(value, tuple):
        return tuple(_changed(v) for v in value)
    if value is None:
        return "set"
    return object()  # a mesh: another object


def test_scene_signature_sees_a_change_of_every_field():
    scene = sphere_scene()
    before = S.scene_signature(scene)
    leaves = list(_leaf_fields(scene))
    assert len(leaves) > 30 and any(w.endswith(".geometry") for w, *_ in leaves)
    for where, _, name, value in leaves:
        copy = scene.copy()
        owner = next(o for w, o, n, _ in _leaf_fields(copy) if w == where)
        object.__setattr__(owner, name, _changed(value))  # any change, past the rules (viewer/rules.py)
        if where == ".path":
            assert S.scene_signature(copy) == before  # the file's name does not change the picture
        else:
            assert S.scene_signature(copy) != before, where
    assert S.scene_signature(scene.copy()) == before


@pytest.mark.parametrize("umask,mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_outputs_get_the_mode_an_ordinary_write_gives(tmp_path, umask, mode):
    from viewer.io.images import write_npy, write_png

    image = np.zeros((2, 3, 4), dtype=np.float32)
    previous = os.umask(umask)
    try:
        write_png(str(tmp_path / "a.png"), image)
        write_npy(str(tmp_path / "a.npy"), image)
        with open(tmp_path / "plain", "w"):
            pass
    finally:
        os.umask(previous)
    assert stat.S_IMODE(os.stat(tmp_path / "plain").st_mode) == mode
    for name in ("a.png", "a.npy"):
        assert stat.S_IMODE(os.stat(tmp_path / name).st_mode) == mode, name


def test_render_output_is_0644_under_umask_022(tmp_path):
    out = tmp_path / "out.png"
    scene = os.path.join(SCENES, "default.toml")
    result = subprocess.run(
        [sys.executable, "-m", "viewer", "render", scene, "-o", str(out), "--size", "16x12"],
        preexec_fn=lambda: os.umask(0o022),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    assert stat.S_IMODE(os.stat(out).st_mode) == 0o644


# (control key, the scene file's field for the same value, a value both must refuse)
SAME_RULES = [
    ("ambient", "ambient.color", (-0.5, 0.0, 0.0)),
    ("objects[0].material.kd", "objects[0].material.kd", (0.5, float("nan"), 0.5)),
    ("lights[1].direction", "lights[1].direction", (0.0, 0.0, 0.0)),
    ("lights[0].coefficients", "lights[0].coefficients", (0.0, 0.0, 0.0)),
    ("lights[0].position", "lights[0].position", (1.0, 2.0, "x")),
    ("render.specular", "render.specular", "cook"),
    ("eye_attenuation.coefficients", "eye_attenuation.coefficients", (1.0, -0.1, 0.0)),
]


def _set_field(data: dict, path: str, value):
    keys = [int(k) if k.isdigit() else k for k in re.findall(r"\w+", path)]
    for key in keys[:-1]:
        data = data[key]
    data[keys[-1]] = list(value) if isinstance(value, tuple) else value


@pytest.mark.parametrize("key,field,bad", SAME_RULES, ids=[k for k, _, _ in SAME_RULES])
def test_the_loader_and_the_controls_refuse_with_the_same_words(key, field, bad):
    """One rulebook (viewer/rules.py): the loader's "FILE: FIELD: message" and the control's
    "LABEL: message" end in the same message."""
    data = {
        "render": {},
        "eye_attenuation": {"model": "plausible", "coefficients": [1.0, 0.0, 0.1]},
        "ambient": {"color": 0.1},
        "lights": [
            {"type": "point", "attenuation": "plausible", "coefficients": [1.0, 0.1, 0.0]},
            {"type": "directional", "direction": [0.0, -1.0, 0.0]},
        ],
        "objects": [{"mesh": "builtin:sphere", "material": {"kd": [0.5, 0.5, 0.5]}}],
    }
    scene = viewer.scene_from_dict(data)
    control = next(c for c in T.scene_controls(scene, S.ViewOptions()) if c.key == key)
    with pytest.raises(ValueError) as refused:
        control.set(bad)
    _set_field(data, field, bad)
    with pytest.raises(viewer.SceneError) as loaded:
        viewer.scene_from_dict(data, file="scene.toml")
    assert str(loaded.value).startswith(f"scene.toml: {field}: ")
    loader_words = str(loaded.value).split(f"{field}: ", 1)[1]
    control_words = str(refused.value).split(": ", 1)[1]
    assert loader_words == control_words


def test_one_shininess_limit():
    from viewer import rules

    with pytest.raises(viewer.SceneError, match=re.escape(f"<= {rules.MAX_SHININESS:g}")):
        viewer.scene_from_dict({"objects": [{"mesh": "builtin:sphere", "material": {"shininess": 2e7}}]})
    scene = sphere_scene()
    control = next(c for c in T.scene_controls(scene, S.ViewOptions()) if c.key.endswith("shininess"))
    control.set(1e9)  # a drag past the limit stops at it
    assert scene.objects[0].material.shininess == rules.MAX_SHININESS


def test_help_rows_list_every_binding_once_and_merge_those_that_do_the_same():
    from viewer.app.input import keymap as K

    rows = K.help_rows()
    assert ("Ctrl+Shift+Z / Ctrl+Y", "redo") in rows
    assert len({what for _, what in rows}) == len(rows)
    listed = " / ".join(keys for keys, _ in rows).split(" / ")
    assert sorted(listed) == sorted(" / ".join(b.label for b in K.KEYMAP).split(" / "))
