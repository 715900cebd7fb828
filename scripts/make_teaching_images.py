"""Renders the teaching figures with the project's own commands, and times them:
docs/images/sweep.png (shininess by k_s, `python -m viewer sweep`), docs/images/terms.png
(ambient, diffuse, specular and the full image, `render --term`), docs/images/plots.png is
written by tests/test_plots_window.py under VIEWER_SCREENSHOT_DIR=docs/images.

    .venv/bin/python scripts/make_teaching_images.py
"""

import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from PIL import Image, ImageDraw

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
IMAGES = os.path.join(ROOT, "docs", "images")
SCENE = os.path.join(ROOT, "assets", "scenes", "blinn.toml")


def viewer(*args):
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "viewer", *args], check=True, cwd=ROOT, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


seconds = viewer(
    "sweep",
    SCENE,
    "--vary",
    "objects[0].material.shininess=4,16,64,256",
    "--vary",
    "objects[0].material.ks=0.2,0.5,1.0",
    "-o",
    os.path.join(IMAGES, "sweep.png"),
    "--size",
    "200x150",
)
print(f"sweep 4x3 cells of 200x150: {seconds:.2f} s (whole process)")

with tempfile.TemporaryDirectory() as scratch:
    tiles = []
    for term in ("ambient", "diffuse", "specular", "all"):
        out = os.path.join(scratch, f"{term}.png")
        viewer("render", SCENE, "--term", term, "-o", out, "--size", "200x150")
        tile = Image.open(out).convert("RGB")
        ImageDraw.Draw(tile).text((6, 4), "full" if term == "all" else term, fill=(230, 230, 230))
        tiles.append(np.asarray(tile))
    Image.fromarray(np.concatenate(tiles, axis=1)).save(os.path.join(IMAGES, "terms.png"))
    for frames in (36,):
        seconds = viewer(
            "render", SCENE, "--turntable", str(frames), "-o", os.path.join(scratch, "spin.gif"), "--size", "320x240"
        )
        print(f"turntable {frames} frames of 320x240 to GIF: {seconds:.2f} s (whole process)")
