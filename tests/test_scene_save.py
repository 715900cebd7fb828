"""viewer.save_scene: TOML that loads back equal and renders the same pixels, written into
the user's own text (comments, key order and layout kept where values did not change)."""

from __future__ import annotations

import difflib
import os
import shutil
from dataclasses import replace

import numpy as np
import pytest

import viewer
from viewer import SceneError
from viewer.errors import OutputError
from viewer.io.scene_load import validate_camera
from viewer.io.scene_save import save_scene, scene_toml
from viewer.scene import Camera, Light, SceneObject

from conftest import ROOT, SCENES, scene_id, shipped_scenes

SMALL = (64, 48)


@pytest.fixture
def assets_copy(tmp_path):
    """A copy of assets/ (scenes and the meshes they name by relative paths)."""
    shutil.copytree(os.path.join(ROOT, "assets"), tmp_path / "assets")
    return tmp_path / "assets" / "scenes"


def changed_lines(before: str, after: str) -> list[tuple[str, str]]:
    """(removed, added) line pairs of a diff whose changes are all one-line replacements."""
    removed, added = [], []
    for line in difflib.ndiff(before.splitlines(), after.splitlines()):
        if line.startswith("- "):
            removed.append(line[2:])
        elif line.startswith("+ "):
            added.append(line[2:])
    assert len(removed) == len(added), (removed, added)
    return list(zip(removed, added))


@pytest.mark.parametrize("path", shipped_scenes(), ids=scene_id)
def test_every_shipped_scene_saves_loads_equal_and_renders_identically(path, tmp_path, headless):
    scene = viewer.load_scene(path)
    saved = viewer.load_scene(viewer.save_scene(scene, tmp_path / "saved.toml"))
    assert saved == scene
    # the same GL context, the same variant: bit for bit
    np.testing.assert_array_equal(headless.render(saved, size=SMALL), headless.render(scene, size=SMALL))


@pytest.mark.parametrize("name", [scene_id(p) for p in shipped_scenes()])
def test_an_unchanged_scene_saved_over_its_file_keeps_the_text_byte_for_byte(name, assets_copy):
    path = assets_copy / f"{name}.toml"
    before = path.read_bytes()
    viewer.save_scene(viewer.load_scene(path), path)
    assert path.read_bytes() == before


def test_changed_values_replace_exactly_their_lines_and_keep_comments(assets_copy):
    path = assets_copy / "default.toml"
    before = path.read_text()
    scene = viewer.load_scene(path)
    scene.render.specular = "phong"
    scene.objects[1].material.shininess = 77.5
    scene.lights[0].color = (0.5, 0.25, 1.0)
    viewer.save_scene(scene, path)
    after = path.read_text()
    assert sorted(changed_lines(before, after)) == sorted(
        [
            ('specular = "blinn"', 'specular = "phong"'),
            ("shininess = 128.0", "shininess = 77.5"),
            ("color = [1.0, 0.92, 0.8]", "color = [0.5, 0.25, 1.0]"),
        ]
    )
    assert after.startswith("# The default scene:")
    assert viewer.load_scene(path) == scene


def test_a_grey_colour_written_as_one_number_stays_one_number(assets_copy):
    path = assets_copy / "default.toml"
    scene = viewer.load_scene(path)
    scene.ambient = (0.1, 0.1, 0.1)  # the file says color = 0.06
    scene.objects[0].material.ks = (0.2, 0.3, 0.4)
    viewer.save_scene(scene, path)
    text = path.read_text()
    assert "color = 0.1\n" in text and "ks = [0.2, 0.3, 0.4]" in text
    assert viewer.load_scene(path) == scene


def test_trailing_comments_inline_tables_and_dotted_keys_are_kept(tmp_path):
    text = (
        '# mine\nrender.specular = "phong"   # dotted\n\ncamera = { eye = [0, 0, 5] }\n\n'
        'lights = [ { type = "point", position = [1, 2, 3] },  # first\n'
        '           { type = "directional", direction = [0, -1, 0] } ]\n\n'
        '[[objects]]\nmesh = "builtin:sphere"   # the ball\nmaterial.kd = 0.5\n'
    )
    path = tmp_path / "s.toml"
    path.write_text(text)
    scene = viewer.load_scene(path)
    scene.render.specular = "blinn"
    scene.camera = replace(scene.camera, fov_y=30.0)
    scene.lights[0].color = (0.2, 0.2, 0.2)
    scene.objects[0].material.kd = (0.3, 0.3, 0.3)
    viewer.save_scene(scene, path)
    after = path.read_text()
    for kept in ("# mine", '"blinn"   # dotted', "# first", "# the ball", "material.kd = 0.3"):
        assert kept in after, after
    assert "camera = { eye = [0, 0, 5], fov_y = 30.0" in after
    assert viewer.load_scene(path) == scene


def test_a_light_that_changes_type_loses_the_keys_it_no_longer_uses(assets_copy):
    path = assets_copy / "default.toml"
    scene = viewer.load_scene(path)
    scene.lights[0].type = "directional"  # had position and attenuation
    scene.lights[1].type = "point"  # had a direction
    viewer.save_scene(scene, path)
    saved = viewer.load_scene(path)  # the loader refuses keys a type does not use
    assert saved == scene
    assert saved.lights[0].direction == scene.lights[0].direction
    assert saved.lights[1].position == scene.lights[1].position


def test_removed_and_added_lights_keep_the_other_lights_comments(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(
        "[[lights]]\nposition = [1.0, 1.0, 1.0]  # one\n\n[[lights]]\nposition = [2.0, 2.0, 2.0]  # two\n\n"
        '[[lights]]\nposition = [3.0, 3.0, 3.0]  # three\n\n[[objects]]\nmesh = "builtin:cube"  # box\n'
    )
    scene = viewer.load_scene(path)
    del scene.lights[1]
    scene.lights.append(Light("directional", direction=(0.0, 0.0, -1.0)))
    viewer.save_scene(scene, path)
    after = path.read_text()
    assert "# one" in after and "# three" in after and "# two" not in after and "# box" in after
    assert after.index("# three") < after.index('type = "directional"') < after.index("# box")
    assert viewer.load_scene(path) == scene


def test_the_mesh_path_is_rewritten_relative_to_where_the_scene_is_saved(tmp_path):
    scene = viewer.load_scene(os.path.join(ROOT, "assets", "scenes", "coloured_lights.toml"))
    elsewhere = tmp_path / "a" / "b"
    elsewhere.mkdir(parents=True)
    saved = viewer.load_scene(viewer.save_scene(scene, elsewhere / "s.toml"))
    spec = saved.objects[0].mesh
    assert not os.path.isabs(spec) and spec.endswith("trefoil.obj")
    assert saved.objects[0].mesh_file == os.path.join(ROOT, "assets", "meshes", "trefoil.obj")
    assert saved == scene and saved.objects[0].geometry.face_count == scene.objects[0].geometry.face_count


def test_a_scene_without_a_file_is_written_in_full_with_relative_mesh_paths(tmp_path):
    """As a dropped mesh is saved: the object names the mesh file by its absolute path."""
    mesh = os.path.join(ROOT, "assets", "meshes", "trefoil.obj")
    scene = viewer.load_scene(os.path.join(ROOT, "assets", "scenes", "default.toml"))
    scene = replace(
        scene,
        path=None,
        source_text=None,
        objects=[SceneObject(mesh=mesh, mesh_file=mesh, geometry=scene.objects[0].geometry)],
    )
    out = tmp_path / "new.toml"
    viewer.save_scene(scene, out)
    text = out.read_text()
    for section in (
        "[render]",
        "[camera]",
        "[ambient]",
        "[eye_attenuation]",
        "[[lights]]",
        "[[objects]]",
        "[objects.material]",
    ):
        assert section in text
    assert f'mesh = "{os.path.relpath(mesh, tmp_path)}"' in text
    assert viewer.load_scene(out) == scene


def test_equality_ignores_what_a_file_cannot_hold():
    a = Light("directional", position=(1.0, 2.0, 3.0), direction=(0.0, -1.0, 0.0))
    assert a == replace(a, position=(9.0, 9.0, 9.0)) and a != replace(a, direction=(0.0, 0.0, -1.0))
    p = Light("point", position=(1.0, 2.0, 3.0))
    assert p == replace(p, direction=(5.0, 5.0, 5.0)) and p != replace(p, position=(0.0, 0.0, 0.0))
    obj = SceneObject("meshes/x.obj", mesh_file="/m/meshes/x.obj")
    assert obj == SceneObject("../m/meshes/x.obj", mesh_file="/m/meshes/x.obj")
    assert obj != replace(obj, smooth=False) and obj != SceneObject("builtin:cube")


@pytest.mark.parametrize("where", ["missing folder", "directory in the way", "a file as the folder"])
def test_a_failed_save_is_one_line_and_writes_nothing(tmp_path, where):
    scene = viewer.load_scene(os.path.join(ROOT, "assets", "scenes", "default.toml"))
    (tmp_path / "dir.toml").mkdir()
    (tmp_path / "file").write_text("x")
    target = {
        "missing folder": tmp_path / "nope" / "s.toml",
        "directory in the way": tmp_path / "dir.toml",
        "a file as the folder": tmp_path / "file" / "s.toml",
    }[where]
    before = sorted(os.listdir(tmp_path))
    with pytest.raises(OutputError) as caught:
        viewer.save_scene(scene, target)
    message = str(caught.value)
    assert "\n" not in message and str(target) in message
    assert sorted(os.listdir(tmp_path)) == before and not any(tmp_path.glob("**/.tmp-*"))


def test_a_scene_no_file_may_hold_is_refused_and_the_old_file_kept(assets_copy):
    path = assets_copy / "default.toml"
    before = path.read_bytes()
    scene = viewer.load_scene(path)
    with pytest.raises(SceneError, match="^shininess: must be finite"):
        scene.objects[0].material.shininess = float("nan")  # refused when set (viewer/rules.py)
    object.__setattr__(scene.objects[0].material, "shininess", float("nan"))  # past the setter: save refuses too
    with pytest.raises(SceneError) as caught:
        viewer.save_scene(scene, path)
    assert "objects[0].material.shininess" in str(caught.value) and "\n" not in str(caught.value)
    assert path.read_bytes() == before


def test_scene_toml_is_what_save_writes(assets_copy):
    path = assets_copy / "blinn.toml"
    scene = viewer.load_scene(path)
    scene.render.shading = "vertex"
    text = scene_toml(scene, path)
    viewer.save_scene(scene, path)
    assert path.read_text() == text


def test_validate_camera_applies_the_loaders_rules():
    good = Camera()
    assert validate_camera(good) == good
    for change, field in (
        (dict(far=0.05), "camera.far"),
        (dict(near=0.0), "camera.near"),
        (dict(fov_y=180.0), "camera.fov_y"),
        (dict(up=(0.0, 0.0, 0.0)), "camera.up"),
        (dict(target=(0.0, 0.0, 4.0)), "camera.target"),
        (dict(up=(0.0, 0.0, 1.0)), "camera.up"),
        (dict(eye=(float("inf"), 0.0, 0.0)), "camera.eye"),
    ):
        with pytest.raises(SceneError) as caught:
            validate_camera(replace(good, **change))
        assert caught.value.field == field, (change, str(caught.value))


def test_file_materials_save_as_file_with_only_their_overrides(tmp_path, headless):
    """An object drawn with its file's materials saves as ``materials = "file"`` and writes only
    the fields that override the file's: a saved full table would override every one."""
    import tomllib

    scene = viewer.load_scene(os.path.join(ROOT, "assets", "scenes", "textured_obj.toml"))
    obj = scene.objects[0]
    assert obj.materials == "file"
    fresh = replace(scene, path=None, source_text=None)  # written in full, not into the old text
    fresh.objects = [replace(obj, material=replace(obj.material, shininess=7.0), material_overrides=("shininess",))]
    path = tmp_path / "sub" / "saved.toml"
    path.parent.mkdir()
    viewer.save_scene(fresh, path)
    table = tomllib.loads(path.read_text())["objects"][0]
    assert table["materials"] == "file" and table["material"] == {"shininess": 7.0}
    saved = viewer.load_scene(path)
    assert saved == fresh and saved.objects[0].material_overrides == ("shininess",)
    np.testing.assert_array_equal(headless.render(saved, size=SMALL), headless.render(fresh, size=SMALL))


# --- file materials edited per part; values written as set -------------------------------------


def _textured_obj(tmp_path):
    (tmp_path / "scenes").mkdir()
    shutil.copytree(os.path.join(ROOT, "assets", "meshes"), tmp_path / "meshes")
    path = tmp_path / "scenes" / "textured_obj.toml"
    shutil.copy(os.path.join(SCENES, "textured_obj.toml"), path)
    return path


def test_part_tables_load_override_one_part_and_save_back(tmp_path):
    path = _textured_obj(tmp_path)
    scene = viewer.load_scene(path)
    bricks, plinth = (m for _, m in scene.objects[0].drawables())
    scene.objects[0].part_materials = {"plinth": {"kd": (0.5, 0.25, 0.125)}}
    save_scene(scene, path)
    loaded = viewer.load_scene(path)
    assert loaded == scene and "[objects.parts.plinth]\nkd = [0.5, 0.25, 0.125]\n" in path.read_text()
    drawn = [m for _, m in loaded.objects[0].drawables()]
    assert drawn[0] == bricks and drawn[1] == replace(plinth, kd=(0.5, 0.25, 0.125))
    loaded.objects[0].set_material_field("kd", (0.1, 0.2, 0.3))  # every part: the part's own k_d gives way
    assert loaded.objects[0].part_materials == {}
    assert all(m.kd == (0.1, 0.2, 0.3) and m.kd_map is None for _, m in loaded.objects[0].drawables())


@pytest.mark.parametrize(
    "table, field, message",
    [
        (
            'materials = "file"\n[objects.parts.nosuch]\nkd = 0.5\n',
            "objects[0].parts.nosuch",
            "its parts: bricks, plinth",
        ),
        ("[objects.parts.bricks]\nkd = 0.5\n", "objects[0].parts", 'materials = "file"'),
        ('materials = "file"\n[objects.parts.bricks]\nkd = -0.5\n', "objects[0].parts.bricks.kd", ">= 0"),
        ('materials = "file"\n[objects.parts.bricks]\nglow = 1.0\n', "objects[0].parts.bricks.glow", "unknown field"),
    ],
)
def test_bad_part_tables_are_one_line_errors(tmp_path, table, field, message):
    path = _textured_obj(tmp_path)
    text = path.read_text().replace('materials = "file"\n', "")
    path.write_text(text + table)
    with pytest.raises(viewer.SceneError) as err:
        viewer.load_scene(path)
    assert err.value.field == field and message in str(err.value) and "\n" not in str(err.value)


def test_an_edited_array_keeps_the_text_of_its_untouched_elements_and_a_number_its_form(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(
        '[ambient]\ncolor = 0.03   # dim\n\n[[objects]]\nmesh = "builtin:sphere"\n'
        "[objects.material]\nkd = [ 0.80,0.3 , 0.6 ]  # warm\nshininess = 32\n"
    )
    scene = viewer.load_scene(path)
    scene.objects[0].material.kd = (0.80, 0.35, 0.6)
    scene.objects[0].material.shininess = 64.0
    scene.ambient = (0.05, 0.05, 0.05)
    save_scene(scene, path)
    assert path.read_text() == (
        '[ambient]\ncolor = 0.05   # dim\n\n[[objects]]\nmesh = "builtin:sphere"\n'
        "[objects.material]\nkd = [ 0.80,0.35 , 0.6 ]  # warm\nshininess = 64\n"
    )
    assert viewer.load_scene(path) == scene


def test_widget_values_come_back_as_set():
    from viewer.app.ui.widget_values import as_set, shortest

    f32 = lambda v: float(np.float32(v))  # noqa: E731 - what imgui hands back
    assert shortest(f32(0.9)) == 0.9 and shortest(f32(40.1)) == 40.1
    assert as_set([f32(0.9), f32(0.3), f32(0.6)], (0.2, 0.3, 0.6)) == (0.9, 0.3, 0.6)
    assert as_set([f32(0.1 + 1e-9), 1.0, 2.0], (0.1, 1.0, 2.0)) == (0.1, 1.0, 2.0)  # float32 alike: kept
    assert as_set(f32(48.0), 48) == 48 and type(as_set(f32(48.0), 48)) is int


def test_an_in_memory_mesh_saves_as_a_ply_beside_the_scene(tmp_path):
    import trimesh

    from viewer.inputs import as_scene
    from viewer.io.mesh_export import with_meshes_as_files, write_files

    sphere = trimesh.creation.icosphere(2)
    sphere.visual.vertex_colors = (np.abs(sphere.vertices) * 255).astype(np.uint8)
    scene = as_scene(sphere)
    target = str(tmp_path / "mine.toml")
    saved, files = with_meshes_as_files(scene, target)
    assert [os.path.basename(p) for p, _ in files] == ["mine.ply"] and saved.objects[0].mesh == "mine.ply"
    write_files(files)
    save_scene(saved, target)
    loaded = viewer.load_scene(target)
    ((_, mesh, drawn),) = scene.drawables()
    ((_, mesh2, drawn2),) = loaded.drawables()
    assert drawn2 == drawn and drawn.vertex_colors  # the colours, exactly, as k_d
    for name in ("positions", "indices", "normals", "colors"):
        np.testing.assert_array_equal(getattr(mesh2, name), getattr(mesh, name))
    two = as_scene(trimesh.Scene([sphere, trimesh.creation.box()]))  # two parts: refused, one line
    with pytest.raises(viewer.ViewerError, match="has 2 materials, a PLY holds one"):
        with_meshes_as_files(two, target)


def test_an_in_memory_mesh_never_overwrites_a_ply_of_the_users(tmp_path):
    """SCENE.ply of the user's own stays as it was: the mesh goes to SCENE-2.ply; a re-save
    replaces the viewer's own file (its header's comment says whose it is)."""
    import trimesh

    from viewer.inputs import as_scene
    from viewer.io.mesh_export import with_meshes_as_files, write_files

    theirs = tmp_path / "mine.ply"
    trimesh.creation.box().export(theirs)
    before = theirs.read_bytes()
    scene = as_scene(trimesh.creation.icosphere(1))
    target = str(tmp_path / "mine.toml")
    saved, files = with_meshes_as_files(scene, target)
    assert [os.path.basename(p) for p, _ in files] == ["mine-2.ply"] and saved.objects[0].mesh == "mine-2.ply"
    write_files(files)
    assert theirs.read_bytes() == before
    again, files = with_meshes_as_files(scene, target)  # the viewer's own file: replaced
    assert [os.path.basename(p) for p, _ in files] == ["mine-2.ply"]
