"""Prints GPU-against-reference errors on the textured fixtures and shipped textured scenes,
with the frame tolerance and its texture term (docs/materials.md's table). It lives beside the
tests because it measures their fixtures against their tolerances (run as a script, this folder
is on the path).

    .venv/bin/python tests/measure_texture_errors.py
"""

import os
import tempfile

import viewer
from viewer import reference
from viewer.renderer import HeadlessRenderer

from frames import compare, frame_tolerance, texture_tolerance
from material_fixtures import coloured_ply, scene_dict, textured_glb, three_group_obj

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

VIEWS = {"magnified": (1.0, (0.3, 0.4, 3.0)), "minified": (40.0, (0.3, 0.4, 4.5)), "grazing": (4.0, (0.0, 4.0, 0.7))}


def rows(folder):
    def load(mesh, **kw):
        return viewer.scene_from_dict(scene_dict(mesh, **kw), folder, os.path.join(folder, "scene.toml"))

    for shading in ("fragment", "vertex"):
        for view, (uv_scale, eye) in VIEWS.items():
            mesh = three_group_obj(folder, uv_scale, n=8 if shading == "fragment" else 24)
            yield f"obj {view}", shading, load(mesh, eye=eye, shading=shading)
        yield "glb", shading, load(textured_glb(folder), eye=(0.5, -0.3, 5.0), shading=shading)
        yield "ply", shading, load(coloured_ply(folder), eye=(0.0, 0.5, 3.5), shading=shading)
    for name in ("textured_obj", "textured_glb"):
        for shading in ("fragment", "vertex"):
            yield name, shading, viewer.load_scene(os.path.join(ROOT, "assets", "scenes", f"{name}.toml"))


with tempfile.TemporaryDirectory() as folder, HeadlessRenderer() as renderer:
    for name, shading, scene in rows(folder):
        gpu = renderer.render(scene, shading=shading).copy()
        ref, buffers = reference.render_buffers(scene, shading=shading)
        c = compare(gpu, ref, buffers, frame_tolerance(scene))
        print(
            f"{name:16s} {shading:8s} max error {c.interior_max_error:.2e}  tolerance {frame_tolerance(scene):.2e} "
            f"(texture term {texture_tolerance(scene):.2e})  pixels {c.interior_pixels}"
        )
