"""User uniforms and one-file shader folders, headless: the shader writer's playground
(viewer/renderer/user_uniforms.py, renderer/programs.py program_sources, `shaders --eject`)."""

from __future__ import annotations

import io
import os
import subprocess
import sys

import numpy as np
import pytest

from viewer import resources
from viewer.errors import SceneError
from viewer.renderer import HeadlessRenderer

from conftest import SCENES

DEFAULT = os.path.join(SCENES, "default.toml")
SHADE = "frag_color = vec4(shade_surface(v_position, n), 1.0);"


def shipped(name: str) -> str:
    with open(os.path.join(resources.shader_dir(), name), encoding="utf-8") as fh:
        return fh.read()


def tinted_frag(declaration: str = "uniform float u_tint;", factor: str = "u_tint") -> str:
    """The shipped mesh.frag with its radiance multiplied by ``factor``."""
    text = shipped("mesh.frag")
    assert SHADE in text
    text = text.replace('#include "material.glsl"\n', f'#include "material.glsl"\n\n{declaration}\n', 1)
    return text.replace(SHADE, f"frag_color = vec4(shade_surface(v_position, n) * {factor}, 1.0);")


def one_file_folder(tmp_path, name="mesh.frag", text=None) -> str:
    folder = tmp_path / "mine"
    folder.mkdir(exist_ok=True)
    (folder / name).write_text(text if text is not None else tinted_frag(), encoding="utf-8")
    return str(folder)


def run(*args):
    env = dict(os.environ)
    env.pop("DISPLAY", None)
    return subprocess.run([sys.executable, "-m", "viewer", *args], capture_output=True, text=True, env=env, timeout=120)


def scene_text(uniforms: str = "", size=(96, 64)) -> str:
    return (
        f"[render]\nsize = [{size[0]}, {size[1]}]\nbackground = [0.0, 0.0, 0.0]\n"
        '[[lights]]\ntype = "point"\nposition = [2.0, 2.0, 3.0]\n'
        '[[objects]]\nmesh = "builtin:sphere"\n[objects.material]\nkd = [0.8, 0.4, 0.2]\nks = 0.5\n'
        + (f"[uniforms]\n{uniforms}\n" if uniforms else "")
    )


# -- one-file folders ---------------------------------------------------------------------


@pytest.mark.parametrize("name", ["mesh.frag", "mesh.vert", "lighting.glsl"])
def test_a_one_file_folder_renders_like_the_shipped_shaders(gl_ctx, tmp_path, name):
    """A folder holding one unchanged shipped file: the rest comes from shaders/, bit for bit
    (the default scene, whose two lights and torus take every fast path it can)."""
    from viewer import load_scene

    folder = one_file_folder(tmp_path, name, shipped(name))
    scene = load_scene(DEFAULT)
    with HeadlessRenderer(ctx=gl_ctx) as stock, HeadlessRenderer(ctx=gl_ctx, shader_dir=folder) as mine:
        expected = stock.render(scene, size=(160, 120))
        got = mine.render(scene, size=(160, 120))
        assert mine.renderer.programs.changed == []  # the same text: nothing turned off
    np.testing.assert_array_equal(got, expected)


def test_the_folder_comes_first_for_includes_of_shipped_files(tmp_path):
    """Only lighting.glsl in the folder: the shipped mesh.frag includes the folder's one."""
    lighting = shipped("lighting.glsl") + "\n// MINE: the folder's lighting\n"
    folder = one_file_folder(tmp_path, "lighting.glsl", lighting)
    r = run("shaders", DEFAULT, "--shader-dir", folder)
    assert r.returncode == 0, r.stderr
    assert "// MINE: the folder's lighting" in r.stdout
    assert "void main()" in r.stdout  # mesh.frag itself, the shipped one


def test_a_changed_lighting_file_turns_off_deferred_shading(gl_ctx, tmp_path):
    from viewer import load_scene
    from viewer.features import derive_features

    scene = load_scene(DEFAULT)
    features = derive_features(scene)
    folder = one_file_folder(tmp_path, "lighting.glsl", shipped("lighting.glsl") + "\n// edited\n")
    with HeadlessRenderer(ctx=gl_ctx, shader_dir=folder) as mine, mine.renderer.using(deferred=True):
        assert mine.renderer.programs.changed_in(features) == ["lighting.glsl"]
        assert not mine.renderer.deferrable(scene, features, (160, 120))
    with HeadlessRenderer(ctx=gl_ctx) as stock, stock.renderer.using(deferred=True):
        assert stock.renderer.deferrable(scene, features, (160, 120))


def test_eject_copies_the_shipped_shaders_and_never_overwrites(tmp_path):
    target = tmp_path / "start"
    r = run("shaders", "--eject", str(target))
    assert r.returncode == 0, r.stderr
    names = sorted(os.listdir(resources.shader_dir()))
    assert sorted(os.listdir(target)) == names
    assert (target / "mesh.frag").read_text() == shipped("mesh.frag")
    (target / "mesh.frag").write_text("// my edits\n")
    r = run("shaders", "--eject", str(target))
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "already there" in r.stderr and "Traceback" not in r.stderr
    assert (target / "mesh.frag").read_text() == "// my edits\n"  # nothing lost


# -- values: --uniform, [uniforms], the initializer -------------------------------------------


def test_uniform_option_halves_and_the_table_quarters_the_image(tmp_path):
    """u_tint multiplies the radiance: 0.5 and 0.25 are exact in float32, so each covered
    pixel is exactly half (a quarter) of the u_tint = 1 picture; the background is untouched."""
    folder = one_file_folder(tmp_path)
    scene = tmp_path / "s.toml"
    scene.write_text(scene_text())
    quarter_scene = tmp_path / "q.toml"
    quarter_scene.write_text(scene_text("u_tint = 0.25"))
    images = {}
    for label, path, extra in (
        ("one", scene, ["--uniform", "u_tint=1"]),
        ("half", scene, ["--uniform", "u_tint=0.5"]),
        ("quarter", quarter_scene, []),
        ("option wins", quarter_scene, ["--uniform", "u_tint=1"]),
    ):
        out = tmp_path / f"{label}.npy"
        r = run(
            "render", str(path), "-o", str(tmp_path / f"{label}.png"), "--npy", str(out), "--shader-dir", folder, *extra
        )
        assert r.returncode == 0, r.stderr
        images[label] = np.load(out)
    one = images["one"]
    covered = one[..., 3] == 1.0
    assert covered.sum() > 1000 and one[covered][:, :3].max() > 0.2
    np.testing.assert_array_equal(images["half"][..., :3], one[..., :3] * 0.5)
    np.testing.assert_array_equal(images["quarter"][..., :3], one[..., :3] * 0.25)
    np.testing.assert_array_equal(images["option wins"], one)
    np.testing.assert_array_equal(images["half"][..., 3], one[..., 3])


def test_a_misspelt_name_is_one_line_and_exit_2(tmp_path):
    folder = one_file_folder(tmp_path)
    scene = tmp_path / "s.toml"
    scene.write_text(scene_text())
    out = tmp_path / "out.png"
    r = run("render", str(scene), "-o", str(out), "--shader-dir", folder, "--uniform", "u_tnit=0.5")
    assert r.returncode == 2
    assert r.stderr == "error: --uniform u_tnit: the shader declares no such uniform (its uniforms: u_tint)\n"
    assert not out.exists()
    scene.write_text(scene_text("u_tnit = 0.5"))
    r = run("render", str(scene), "-o", str(out), "--shader-dir", folder)
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert f"{scene}: uniforms.u_tnit: the shader declares no such uniform (its uniforms: u_tint)" in r.stderr
    assert not out.exists()


@pytest.mark.parametrize(
    "option, message",
    [
        ("u_tint", "must be NAME=VALUE"),
        ("u_tint=abc", "'abc' is not a number or true/false"),
        ("u_tint=1,2", "u_tint is a float (needs value), got 2 values"),
        ("u_tint=true", "u_tint is a float: give numbers, got true"),
    ],
)
def test_bad_uniform_options_are_one_line(tmp_path, option, message):
    folder = one_file_folder(tmp_path)
    scene = tmp_path / "s.toml"
    scene.write_text(scene_text())
    r = run("render", str(scene), "-o", str(tmp_path / "o.png"), "--shader-dir", folder, "--uniform", option)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert message in r.stderr and "Traceback" not in r.stderr


@pytest.mark.parametrize(
    "table, field, message",
    [
        ('u_tint = "red"', "uniforms.u_tint", "must be a finite number, true/false, or a list"),
        ("u_tint = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17]", "uniforms.u_tint", "list of 2 to 16"),
        ("gl_Thing = 1.0", "uniforms.gl_Thing", "is not a GLSL uniform name"),
        ("u_tint = [1.0, true]", "uniforms.u_tint", "must be a finite number"),
    ],
)
def test_the_loader_checks_the_uniforms_table(tmp_path, table, field, message):
    from viewer import load_scene

    path = tmp_path / "s.toml"
    path.write_text(scene_text(table))
    with pytest.raises(SceneError) as info:
        load_scene(path)
    assert info.value.field == field and message in info.value.message
    assert str(path) in str(info.value)


def test_the_table_loads_and_saves_back_equal(tmp_path):
    from viewer import load_scene, save_scene

    path = tmp_path / "s.toml"
    path.write_text(scene_text("u_gain = 1.5\nu_tint = [1.0, 0.8, 0.6]\nu_on = true\nu_steps = 3"))
    scene = load_scene(path)
    assert scene.uniforms == {"u_gain": 1.5, "u_tint": [1.0, 0.8, 0.6], "u_on": True, "u_steps": 3}
    scene.uniforms["u_gain"] = 0.9
    out = save_scene(scene, tmp_path / "out.toml")
    text = open(out).read()
    assert "u_gain = 0.9" in text and "u_tint = [1.0, 0.8, 0.6]" in text
    assert load_scene(out) == scene
    scene.uniforms.clear()
    assert "[uniforms]" not in open(save_scene(scene, tmp_path / "out.toml")).read()


def test_types_counts_and_initializers(gl_ctx, tmp_path):
    """Every kind of declaration: the initializer is the default; values of the wrong type
    are refused naming the uniform; bools and ints and vectors reach the shader."""
    from viewer import scene_from_dict

    declaration = (
        "uniform vec3 u_color = vec3(1.0, 0.5, 0.25); // color\n"
        "uniform float u_gain = 2.0; // range 0 4\n"
        "uniform bool u_on = true;\nuniform int u_steps = 1;"
    )
    folder = one_file_folder(tmp_path, text=tinted_frag(declaration, "u_color * u_gain * float(u_on) * float(u_steps)"))
    data = {"render": {"size": [48, 32], "background": [0.0, 0.0, 0.0]}, "objects": [{"mesh": "builtin:sphere_coarse"}]}
    with HeadlessRenderer(ctx=gl_ctx, shader_dir=folder) as mine:
        defaults = mine.render(scene_from_dict(data))
        declared = mine.renderer.declared_uniforms
        assert [(d.name, d.type, d.initialized) for d in declared.values()] == [
            ("u_color", "vec3", True),
            ("u_gain", "float", True),
            ("u_on", "bool", True),
            ("u_steps", "int", True),
        ]
        assert declared["u_gain"].hints.range == (0.0, 4.0) and declared["u_color"].hints.color
        assert declared["u_color"].default == (1.0, 0.5, 0.25)
        set_values = mine.render(
            scene_from_dict(
                {**data, "uniforms": {"u_color": [0.5, 0.5, 0.5], "u_gain": 0.5, "u_on": True, "u_steps": 2}}
            )
        )
        off = mine.render(scene_from_dict({**data, "uniforms": {"u_on": False}}))
        with pytest.raises(SceneError, match=r"uniforms\.u_steps: u_steps is a int: give whole numbers"):
            mine.render(scene_from_dict({**data, "uniforms": {"u_steps": 1.5}}))
        with pytest.raises(SceneError, match=r"u_color is a vec3 \(needs 3 values\), got 2 values"):
            mine.render(scene_from_dict({**data, "uniforms": {"u_color": [1.0, 2.0]}}))
        again = mine.render(scene_from_dict(data))  # values set before do not stick: the initializers again
    covered = defaults[..., 3] == 1.0
    base = defaults[covered][:, :3] / np.array([2.0, 1.0, 0.5])  # the radiance x 1 (exact: powers of two)
    np.testing.assert_array_equal(set_values[covered][:, :3], base * 0.5)
    assert not off[covered][:, :3].any()
    np.testing.assert_array_equal(again, defaults)


def test_a_uniform_nothing_sets_is_named_once(tmp_path):
    folder = one_file_folder(tmp_path)
    scene = tmp_path / "s.toml"
    scene.write_text(scene_text())
    r = run("render", str(scene), "-o", str(tmp_path / "t.gif"), "--turntable", "3", "--shader-dir", folder)
    assert r.returncode == 0, r.stderr
    assert r.stderr.count("u_tint is 0: no value set") == 1


def test_builtins_resolution_matches_the_pixel_grid(gl_ctx, tmp_path):
    """u_resolution is the target's size: gl_FragCoord.xy / u_resolution is the pixel centre's
    position in [0, 1], so the red channel steps by exactly 1/W across each row. The frame is
    drawn flipped (in the window too: viewer/app/gl/view.py), so gl_FragCoord.y counts from the top row."""
    from viewer import scene_from_dict

    text = tinted_frag("uniform vec2 u_resolution;\nuniform float u_time;\nuniform int u_frame;", "1.0")
    text = text.replace(
        "frag_color = vec4(shade_surface(v_position, n) * 1.0, 1.0);",
        "frag_color = vec4(gl_FragCoord.xy / u_resolution, u_time + float(u_frame), 1.0);",
    )
    folder = one_file_folder(tmp_path, text=text)
    data = {
        "render": {"size": [64, 40]},
        "camera": {"eye": [0.0, 0.0, 1.2]},
        "objects": [{"mesh": "builtin:plane", "scale": 8.0, "rotate": [90.0, 0.0, 0.0]}],
    }
    with HeadlessRenderer(ctx=gl_ctx, shader_dir=folder) as mine:
        image = mine.render(scene_from_dict(data))
        for size in ((64, 40), (33, 17)):
            image = mine.render(scene_from_dict(data), size=size)
            assert (image[..., 3] == 1.0).all()
            w, h = size
            x = (np.arange(w) + 0.5) / w
            y = (np.arange(h) + 0.5) / h  # row 0, the image's top: gl_FragCoord.y = 0.5
            np.testing.assert_allclose(image[..., 0], np.broadcast_to(x, (h, w)), rtol=0, atol=1e-7)
            np.testing.assert_allclose(image[..., 1], np.broadcast_to(y[:, None], (h, w)), rtol=0, atol=1e-7)
            assert not image[..., 2].any()  # u_time, u_frame: 0 headless
        mine.renderer.uniform_values.builtins.update(u_time=0.25, u_frame=2)
        image = mine.render(scene_from_dict(data))
        assert (image[..., 2] == 2.25).all()
        image = mine.render(scene_from_dict({**data, "uniforms": {"u_time": 1.5}}))
        assert (image[..., 2] == 3.5).all()  # given: the value wins over the clock


def test_sweep_varies_a_user_uniform(tmp_path):
    folder = one_file_folder(tmp_path)
    scene = tmp_path / "s.toml"
    scene.write_text(scene_text("u_tint = 1.0"))
    npy = tmp_path / "grid.npy"
    r = run(
        "sweep",
        str(scene),
        "--vary",
        "uniforms.u_tint=0.5,1,2",
        "-o",
        str(tmp_path / "g.png"),
        "--npy",
        str(npy),
        "--shader-dir",
        folder,
    )
    assert r.returncode == 0, r.stderr
    grid = np.load(npy)
    np.testing.assert_array_equal(grid[0, 0, ..., :3], grid[0, 1, ..., :3] * 0.5)
    np.testing.assert_array_equal(grid[0, 2, ..., :3], grid[0, 1, ..., :3] * 2.0)


def test_shipped_shaders_declare_no_user_uniforms(gl_ctx, tmp_path):
    """A [uniforms] table with the shipped shaders is an error naming it (they declare none)."""
    from viewer import scene_from_dict

    with HeadlessRenderer(ctx=gl_ctx) as stock:
        stock.render(scene_from_dict({"render": {"size": [16, 16]}, "objects": [{"mesh": "builtin:cube"}]}))
        assert stock.renderer.declared_uniforms == {}
        with pytest.raises(
            SceneError, match=r"uniforms\.u_gain: the shader declares no such uniform \(its uniforms: none\)"
        ):
            stock.render(
                scene_from_dict(
                    {"render": {"size": [16, 16]}, "objects": [{"mesh": "builtin:cube"}], "uniforms": {"u_gain": 1.0}}
                )
            )


@pytest.mark.parametrize("command", ["turntable", "sweep"])
def test_a_misspelt_option_names_the_option_in_turntables_and_sweeps(tmp_path, command):
    folder = one_file_folder(tmp_path)
    scene = tmp_path / "s.toml"
    scene.write_text(scene_text("u_tint = 1.0"))
    if command == "turntable":
        args = ["render", str(scene), "-o", str(tmp_path / "t.gif"), "--turntable", "2"]
    else:
        args = ["sweep", str(scene), "--vary", "uniforms.u_tint=0.5,1", "-o", str(tmp_path / "g.png")]
    r = run(*args, "--shader-dir", folder, "--uniform", "u_tnit=2")
    assert r.returncode == 2
    assert (
        r.stderr.splitlines()[-1]
        == "error: --uniform u_tnit: the shader declares no such uniform (its uniforms: u_tint)"
    )
    assert not (tmp_path / "t.gif").exists() and not (tmp_path / "g.png").exists()


def test_the_editor_pane_saves_a_shipped_file_into_the_folder_and_never_the_shipped_one(tmp_path):
    """The pane's Ctrl+S (viewer/app/ui/editor_pane.py), without a window: the user's file is
    written in place, atomically, keeping its mode; a shipped file goes into the --shader-dir
    under its name; with no --shader-dir nothing is written."""
    from imgui_bundle import imgui

    from viewer.app.ui.editor_pane import EditorPane

    pane = EditorPane(imgui)
    shipped_lighting = os.path.join(resources.shader_dir(), "lighting.glsl")
    before = shipped("lighting.glsl")
    pane.show(shipped_lighting)
    assert not pane.modified and pane.text == before
    pane.editor.set_text(before + "// mine\n")
    assert pane.modified
    assert pane.save(None) is None and "read-only" in pane.last_save
    assert shipped("lighting.glsl") == before
    folder = tmp_path / "mine"
    folder.mkdir()
    written = pane.save(str(folder))
    assert written == str(folder / "lighting.glsl") and pane.path == written and not pane.modified
    assert (folder / "lighting.glsl").read_text() == before + "// mine\n"
    assert shipped("lighting.glsl") == before
    os.chmod(written, 0o640)
    pane.editor.set_text(before)
    assert pane.save(str(folder)) == written
    assert (folder / "lighting.glsl").read_text() == before and os.stat(written).st_mode & 0o777 == 0o640
    assert sorted(os.listdir(folder)) == ["lighting.glsl"]  # no temporary left behind


def test_what_a_custom_folder_turns_off_is_named_with_why(gl_ctx, tmp_path):
    from viewer import load_scene
    from viewer.app.playground import disabled_paths
    from viewer.features import derive_features

    scene = load_scene(DEFAULT)
    features = derive_features(scene)
    # mesh.vert includes lighting.glsl (Gouraud): an edit there is an edit of the vertex stage too
    cases = {
        "mesh.vert": ["deferred shading", "the covering filter"],
        "lighting.glsl": ["deferred shading", "the covering filter"],
        "flat.frag": [],
    }
    for name, expected in cases.items():
        folder = tmp_path / name.replace(".", "_")
        folder.mkdir()
        (folder / name).write_text(shipped(name) + "\n// edited\n")
        with HeadlessRenderer(ctx=gl_ctx, shader_dir=str(folder)) as mine:
            program = mine.renderer.programs.get(features)
            paths = disabled_paths(mine.renderer, program)
            assert [what for what, _, _ in paths] == expected, name
            assert all(brief == f"{name} edited" for _, brief, _ in paths)
    with HeadlessRenderer(ctx=gl_ctx) as stock:
        assert disabled_paths(stock.renderer, stock.renderer.programs.get(features)) == []


SHINY_AND_MATTE = {  # the matte sphere first: the frame's first program is the variant without the lobe
    "render": {"size": [64, 32], "background": [0.0, 0.0, 0.0]},
    "lights": [{"type": "point", "position": [2.0, 3.0, 4.0]}],
    "objects": [
        {"mesh": "builtin:sphere", "translate": [-0.8, 0.0, 0.0], "scale": 0.6, "material": {"ks": 0.0}},
        {"mesh": "builtin:sphere", "translate": [0.8, 0.0, 0.0], "scale": 0.6, "material": {"ks": 0.5}},
    ],
}


def test_a_uniform_only_the_lobe_variant_declares_gets_its_control_and_drives_the_shiny_object(gl_ctx, tmp_path):
    """Per-object variants: the frame's user uniforms are the union over every object's program,
    each set where declared. u_gloss exists only under SPECULAR_MODEL != 0: its control exists
    (the playground's, though the matte sphere's program comes first) and 0.5 halves the shiny
    sphere's pixels (a power of two: exact) while the matte one's stay as they were."""
    from types import SimpleNamespace

    from viewer import scene_from_dict
    from viewer.app.playground import Playground

    declaration = (
        "#if SPECULAR_MODEL != 0\nuniform float u_gloss = 1.0;  // range 0 2\n#define GLOSS u_gloss\n"
        "#else\n#define GLOSS 1.0\n#endif"
    )
    folder = one_file_folder(tmp_path, text=tinted_frag(declaration, "GLOSS"))
    with HeadlessRenderer(ctx=gl_ctx, shader_dir=folder) as mine:
        renderer = mine.renderer
        clock = SimpleNamespace(dirty=False, last_draw_at=0.0, frames=0)
        document = SimpleNamespace(scene=scene_from_dict(SHINY_AND_MATTE))
        playground = Playground(renderer, None, document, clock, lambda *a: None, io.StringIO(), lambda: None)
        renderer.uniform_values.strict = True  # headless: a name no program declares is an error
        before = mine.render(document.scene)
        assert len(set(renderer.variants.in_use())) == 2
        assert list(renderer.declared_uniforms) == ["u_gloss"] and list(playground.declared) == ["u_gloss"]
        assert playground.declared["u_gloss"].hints.range == (0.0, 2.0) and clock.dirty
        assert playground.set_value("u_gloss", 0.5)
        after = mine.render(document.scene)  # set on the shiny sphere's program; the matte one's has none
    left, right = slice(0, 32), slice(32, 64)
    assert (before[:, right, 3] == 1.0).sum() > 100 and (before[:, left, 3] == 1.0).sum() > 100
    np.testing.assert_array_equal(after[:, left], before[:, left])
    np.testing.assert_array_equal(after[:, right, :3], before[:, right, :3] * 0.5)
