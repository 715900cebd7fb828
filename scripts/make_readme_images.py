"""Renders the docs' pictures: docs/images/default.png (docs/commands.md), the scene gallery
docs/images/scenes.png (docs/teaching.md) and docs/images/textured.png (docs/materials.md)."""

import os

from PIL import Image, ImageDraw

import viewer
from viewer.io.images import write_png
from viewer.tonemap import display_pixels

ROOT = os.path.join(os.path.dirname(__file__), "..")
NAMES = [
    "diffuse_only",
    "diffuse_specular",
    "phong",
    "blinn",
    "coloured_lights",
    "many_lights",
    "attenuation_physical",
    "attenuation_plausible",
    "eye_attenuation",
    "gouraud",
    "default",
]
TILE = (256, 192)

with viewer.HeadlessRenderer() as renderer:
    write_png(
        os.path.join(ROOT, "docs/images/default.png"),
        renderer.render(viewer.load_scene(os.path.join(ROOT, "assets/scenes/default.toml"))),
    )
    columns = 4
    rows = -(-len(NAMES) // columns)
    canvas = Image.new("RGB", (TILE[0] * columns, TILE[1] * rows))
    for i, name in enumerate(NAMES):
        scene = viewer.load_scene(os.path.join(ROOT, f"assets/scenes/{name}.toml"))
        scene.render.samples = 4
        tile = Image.fromarray(display_pixels(renderer.render(scene, size=TILE)[..., :3]))
        ImageDraw.Draw(tile).text((6, 4), name, fill=(230, 230, 230))
        canvas.paste(tile, ((i % columns) * TILE[0], (i // columns) * TILE[1]))
    canvas.save(os.path.join(ROOT, "docs/images/scenes.png"))

# docs/images/textured.png: the shipped textured models (OBJ + MTL maps, GLB), file materials.
TEXTURED = ["textured_obj", "textured_glb"]
with viewer.HeadlessRenderer() as renderer:
    tiles = []
    for name in TEXTURED:
        scene = viewer.load_scene(os.path.join(ROOT, f"assets/scenes/{name}.toml"))
        scene.render.samples = 4
        tiles.append(Image.fromarray(display_pixels(renderer.render(scene, size=(360, 270))[..., :3])))
    canvas = Image.new("RGB", (360 * len(tiles), 270))
    for i, tile in enumerate(tiles):
        canvas.paste(tile, (360 * i, 0))
    canvas.save(os.path.join(ROOT, "docs/images/textured.png"))
