"""`python -m viewer export`: the page's contents and its errors (no browser; that is
tests/test_webfig_browser.py)."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import pytest

from conftest import ROOT, SCENES, scene_id, shipped_scenes


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "viewer", *args], capture_output=True, text=True, cwd=ROOT)


def page_data(html: str) -> dict:
    body = re.search(r'<script type="application/json" id="figure-data">(.*?)</script>', html, re.S).group(1)
    return json.loads(body.replace("<\\/", "</"))


def test_export_writes_one_self_contained_page(tmp_path):
    out = tmp_path / "figure.html"
    r = run_cli("export", os.path.join(SCENES, "textured_obj.toml"), "-o", str(out), "--size", "320x200")
    assert r.returncode == 0, r.stderr
    html = out.read_text()
    # nothing fetched: no URLs, no external scripts, styles, fonts or images
    assert not re.search(r"https?://|src\s*=|<link|@import|url\(", html)
    data = page_data(html)
    assert data["size"] == [320, 200]
    assert data["maps"] and all(part["maps"] for part in data["parts"][:1])
    assert oct(out.stat().st_mode & 0o777) == oct(0o666 & ~_umask())


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@pytest.mark.parametrize("scene_path", shipped_scenes(), ids=scene_id)
def test_the_page_holds_the_desktop_shaders_as_glsl_es(scene_path):
    """Every program of the page is `shaders` output with only the ES header changed, and
    glslang accepts it as GLSL ES 3.00."""
    from viewer.features import derive_features
    from viewer.figures.webfig import ES_HEADER, figure_data
    from viewer.inputs import as_scene
    from viewer.renderer.programs import program_sources

    scene = as_scene(scene_path, None)
    data = figure_data(scene, scene.render.size)
    model = derive_features(scene).specular
    pair = data["programs"][f"{model}/all"]
    vert, frag = program_sources(derive_features(scene))
    for es, desktop in ((pair["vert"], vert.text), (pair["frag"], frag.text)):
        assert es.startswith(ES_HEADER + "\n")
        desktop_body = desktop.split("\n", 1)[1]
        assert es.endswith(desktop_body)
        added = es[len(ES_HEADER) + 1 : -len(desktop_body)]
        assert re.fullmatch(r"(#ifndef (\w+)\n#define \2 0\n#endif\n)*\n?", added), added


def test_glslang_accepts_every_program_as_es(tmp_path):
    from viewer.figures.webfig import figure_data
    from viewer.inputs import as_scene

    scene = as_scene(os.path.join(SCENES, "many_lights.toml"), None)
    data = figure_data(scene, scene.render.size)
    pairs = list(data["programs"].items()) + [("present", data["present"])]
    for key, pair in pairs:
        for stage in ("vert", "frag"):
            path = tmp_path / f"x.{stage}"
            path.write_text(pair[stage])
            r = subprocess.run(["glslangValidator", str(path)], capture_output=True, text=True)
            assert r.returncode == 0, (key, stage, r.stdout[-2000:])


@pytest.mark.parametrize(
    "args, message",
    [
        (["no_such.toml"], "no_such.toml"),
        ([os.path.join(SCENES, "phong.toml"), "--size", "0x10"], "--size"),
    ],
)
def test_bad_input_one_line_exit_2_nothing_written(tmp_path, args, message):
    out = tmp_path / "figure.html"
    r = run_cli("export", args[0], "-o", str(out), *args[1:])
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert r.stderr.count("\n") == 1 and message in r.stderr
    assert list(tmp_path.iterdir()) == []


def test_not_html_is_refused(tmp_path):
    r = run_cli("export", os.path.join(SCENES, "phong.toml"), "-o", str(tmp_path / "figure.png"))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and ".html" in r.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_mesh_past_the_limit_is_refused_in_one_line(tmp_path, monkeypatch, capsys):
    import viewer.figures.webfig as webfig
    from viewer.cli import main

    monkeypatch.setattr(webfig, "MAX_FIGURE_FACES", 1000)
    out = tmp_path / "figure.html"
    assert main(["export", os.path.join(SCENES, "phong.toml"), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "at most 1,000" in err and "triangles" in err
    assert not out.exists()


def test_an_old_file_survives_a_failed_export(tmp_path):
    out = tmp_path / "figure.html"
    out.write_text("old")
    r = run_cli("export", "no_such.toml", "-o", str(out))
    assert r.returncode == 2 and out.read_text() == "old"


def test_the_page_orbits_with_the_viewers_rotation_sense():
    """The page turns the eye by Rodrigues' formula (right-handed) times ORBIT_ROTATION_SIGN;
    the viewer's orbit turns it with viewer.transforms.rotate_eye: they must turn the same way."""
    import numpy as np

    from viewer.figures.webfig import ORBIT_ROTATION_SIGN
    from viewer.scene import Camera
    from viewer.transforms import rotate_eye

    camera = Camera(eye=(1.0, 0.0, 0.0), target=(0.0, 0.0, 0.0), up=(0.0, 0.0, 1.0))
    turned = rotate_eye(camera, (0.0, 0.0, 1.0), np.pi / 2)
    np.testing.assert_allclose(turned.eye, [0.0, ORBIT_ROTATION_SIGN, 0.0], atol=1e-12)
