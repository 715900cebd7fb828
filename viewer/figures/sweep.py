"""Figure sweeps: ``python -m viewer sweep SCENE --vary PATH=V1,V2,... [--vary ...] -o GRID.png``.

One cell per combination of values: a row per value of the first ``--vary`` (with one
``--vary``, a single row whose columns are its values), a column per value of the second.
Each cell is a single ``render`` of the scene with those fields set: the values go into the
scene file's own data and the whole scene is validated again, so a sweep can set exactly
what a scene file can, with the same one-line errors.
"""

from __future__ import annotations

import copy
import itertools
import os
import re
import tomllib
from dataclasses import dataclass

import numpy as np

from ..errors import SceneError, ViewerError
from ..tonemap import TONEMAP_CODES

MAX_VARIED = 2
# One path step: a field name with any number of list indices, e.g. objects[0] or lights[1].
_STEP = re.compile(r"([A-Za-z_]\w*)((?:\[\d+\])*)$")
# Grid layout (pixels): the label font, the band of column labels, the gap between cells.
LABEL_FONT_SIZE = 14
LABEL_BAND = 24
CELL_GAP = 4
LABEL_COLOR = (230, 230, 230)
GRID_BACKGROUND = (24, 24, 24)


@dataclass(frozen=True)
class Variation:
    """One ``--vary PATH=V1,V2,...``: the path's steps (names and list indices) and the values."""

    text: str
    path: str
    steps: tuple
    values: tuple

    @property
    def name(self) -> str:
        """The field's own name, for labels (``objects[0].material.ks`` -> ``ks``)."""
        return str(next(s for s in reversed(self.steps) if isinstance(s, str)))


def parse_variation(text: str) -> Variation:
    """``PATH=V1,V2,...`` -> :class:`Variation`; a value is a number, ``[r,g,b]``, or a word
    (a choice such as ``phong``). Raises ViewerError naming the --vary at fault."""
    path, sep, values_text = text.partition("=")
    path = path.strip()
    if not sep or not path or not values_text.strip():
        raise ViewerError(f"--vary {text}: expected PATH=V1,V2,... e.g. objects[0].material.shininess=1,8,64")
    steps = []
    for part in path.split("."):
        m = _STEP.match(part)
        if not m:
            raise ViewerError(
                f"--vary {text}: {path!r} is not a field path (names, dots and [index], e.g. lights[1].color)"
            )
        steps.append(m.group(1))
        steps += [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    return Variation(text, path, tuple(steps), tuple(_parse_value(text, v) for v in _split_values(text, values_text)))


def _split_values(text: str, values: str) -> list[str]:
    """Top-level comma-separated items (commas inside [...] belong to a colour)."""
    items, depth, start = [], 0, 0
    for i, ch in enumerate(values):
        depth += {"[": 1, "]": -1}.get(ch, 0)
        if depth < 0:
            raise ViewerError(f"--vary {text}: unbalanced ']'")
        if ch == "," and depth == 0:
            items.append(values[start:i])
            start = i + 1
    if depth:
        raise ViewerError(f"--vary {text}: unbalanced '['")
    items.append(values[start:])
    if any(not item.strip() for item in items):
        raise ViewerError(f"--vary {text}: empty value in the list")
    return [item.strip() for item in items]


def _parse_value(text: str, value: str):
    if re.fullmatch(r"[A-Za-z_][\w-]*", value) and value not in ("true", "false", "inf", "nan"):
        return value  # a choice: phong, plausible, builtin:...
    try:
        return tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        raise ViewerError(f"--vary {text}: {value!r} is not a number, [r,g,b] or a word") from None


def apply_variation(data: dict, variation: Variation, value) -> None:
    """Set the field at ``variation``'s path in the scene document ``data`` (in place).

    Tables on the way that the file leaves out (e.g. an object's ``material``) are created;
    list indices must exist. What the value means is left to the scene's validation."""
    node, where = data, ""
    for step, following in zip(variation.steps, variation.steps[1:] + (None,)):
        label = f"{where}[{step}]" if isinstance(step, int) else (f"{where}.{step}" if where else step)
        if isinstance(step, int):
            if not isinstance(node, list) or step >= len(node):
                count = len(node) if isinstance(node, list) else 0
                raise ViewerError(f"--vary {variation.text}: {label}: no such entry (the scene has {count})")
        elif not isinstance(node, dict):
            raise ViewerError(f"--vary {variation.text}: {where}: is not a table")
        if following is None:
            node[step] = value
            return
        if isinstance(step, str) and step not in node:
            if isinstance(following, int):
                raise ViewerError(f"--vary {variation.text}: {label}: no such list in the scene")
            node[step] = {}
        node, where = node[step], label


def load_document(path: str) -> dict:
    """The scene file's TOML data (load_scene validates it first, so errors are the usual ones)."""
    from ..io.scene_load import load_scene

    load_scene(path)
    with open(path, "rb") as fh:
        return tomllib.load(fh)


def sweep_scenes(path: str, variations: list[Variation]):
    """The grid's scenes, row-major: [[Scene, ...] per row], each validated in full."""
    from ..io.scene_load import scene_from_dict

    if not 1 <= len(variations) <= MAX_VARIED:
        raise ViewerError(f"sweep: give one or two --vary (rows, then columns), got {len(variations)}")
    document = load_document(path)
    axes = [v.values for v in variations] if len(variations) == 2 else [(None,), variations[0].values]
    varied = variations if len(variations) == 2 else [None, variations[0]]
    base_dir = os.path.dirname(os.path.abspath(path))
    meshes: dict = {}  # (mesh, smooth) -> the first cell's Mesh: one upload to the GPU for all cells
    grid = []
    for row_value in axes[0]:
        row = []
        for col_value in axes[1]:
            data = copy.deepcopy(document)
            for variation, value in zip(varied, (row_value, col_value)):
                if variation is not None:
                    apply_variation(data, variation, value)
            try:
                scene = scene_from_dict(data, base_dir, path)
            except SceneError as exc:
                spec = ", ".join(
                    f"{v.path}={_label_value(x)}" for v, x in zip(varied, (row_value, col_value)) if v is not None
                )
                raise ViewerError(f"--vary {spec}: {exc}") from None
            for obj in scene.objects:
                obj.geometry = meshes.setdefault((obj.mesh, obj.smooth), obj.geometry)
            row.append(scene)
        grid.append(row)
    return grid


def _label_value(value) -> str:
    if isinstance(value, list):
        return "[" + ", ".join(_label_value(v) for v in value) + "]"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def render_grid(
    grid, size=None, reference: bool = False, progress=None, shader_dir: str | None = None, uniform_options=()
) -> np.ndarray:
    """The float images of every cell: (rows, cols, H, W, 4) float32, as ``render`` gives them.
    ``progress(label)`` is called after each cell; ``shader_dir`` as ``render --shader-dir``;
    ``uniform_options``: the names given as --uniform (their errors name the option)."""
    first = grid[0][0]
    width, height = tuple(size or first.render.size)
    out = np.empty((len(grid), len(grid[0]), height, width, 4), dtype=np.float32)
    cells = list(itertools.product(range(len(grid)), range(len(grid[0]))))
    if reference:
        from .. import reference as ref

        for i, j in cells:
            out[i, j] = ref.render(grid[i][j], size=(width, height))
            if progress:
                progress(f"cell {i + 1},{j + 1}")
        return out
    from ..renderer import HeadlessRenderer

    with HeadlessRenderer(shader_dir=shader_dir) as renderer:
        renderer.renderer.uniform_values.option_names = set(uniform_options)
        for i, j in cells:
            renderer.render(grid[i][j], size=(width, height), out=out[i, j])
            if progress:
                progress(f"cell {i + 1},{j + 1}")
    return out


def grid_layout(variations: list[Variation], width: int, height: int) -> dict:
    """Pixel layout of the grid picture for cells of ``width`` x ``height``: ``size`` (W, H) and
    ``cells[i][j]`` = (x, y) of each cell's top-left corner. A band of column labels on top;
    with two variations, row labels on the left, as wide as the longest."""
    rows = len(variations[0].values) if len(variations) == 2 else 1
    cols = len(variations[-1].values)
    left = CELL_GAP
    if len(variations) == 2:
        font = _font()
        left += int(max(font.getlength(_label(variations[0], v)) for v in variations[0].values)) + 2 * CELL_GAP
    cells = [
        [(left + j * (width + CELL_GAP), LABEL_BAND + i * (height + CELL_GAP)) for j in range(cols)]
        for i in range(rows)
    ]
    return {"size": (left + cols * (width + CELL_GAP), LABEL_BAND + rows * (height + CELL_GAP)), "cells": cells}


def _font():
    from PIL import ImageFont

    return ImageFont.load_default(size=LABEL_FONT_SIZE)


def _label(variation: Variation, value) -> str:
    return f"{variation.name} = {_label_value(value)}"


def grid_picture(images: np.ndarray, variations: list[Variation], exposure_stops: float = 0.0, tonemap: str = "clamp"):
    """A PIL image of the labelled grid (:func:`grid_layout`): each cell the PNG ``render`` would write."""
    from PIL import Image, ImageDraw

    from ..tonemap import display_pixels

    rows, cols, height, width = images.shape[:4]
    layout = grid_layout(variations, width, height)
    picture = Image.new("RGB", layout["size"], GRID_BACKGROUND)
    draw = ImageDraw.Draw(picture)
    font = _font()
    for i in range(rows):
        for j in range(cols):
            x, y = layout["cells"][i][j]
            picture.paste(
                Image.fromarray(display_pixels(images[i, j, ..., :3], exposure_stops, tonemap), "RGB"), (x, y)
            )
            if i == 0:
                draw.text(
                    (x + width // 2, LABEL_BAND // 2),
                    _label(variations[-1], variations[-1].values[j]),
                    fill=LABEL_COLOR,
                    font=font,
                    anchor="mm",
                )
        if len(variations) == 2:
            x, y = layout["cells"][i][0]
            draw.text(
                (x - 2 * CELL_GAP, y + height // 2),
                _label(variations[0], variations[0].values[i]),
                fill=LABEL_COLOR,
                font=font,
                anchor="rm",
            )
    return picture


def add_arguments(parser) -> None:
    """The ``sweep`` command's own options (viewer/cli.py adds --size, --reference and --shader-dir)."""
    parser.add_argument("scene")
    parser.add_argument(
        "--vary",
        action="append",
        required=True,
        metavar="PATH=V1,V2,...",
        help="a scene field and its values, e.g. objects[0].material.shininess=1,8,64 (first: rows, second: columns)",
    )
    parser.add_argument("-o", "--output", required=True, help="the labelled grid, a PNG")
    parser.add_argument("--npy", help="also write the float32 images stacked (rows, cols, H, W, 4)")
    parser.add_argument("--exposure", type=float, default=0.0, help="exposure of the grid's cells in stops")
    parser.add_argument("--tonemap", choices=tuple(TONEMAP_CODES), default="clamp")
    parser.add_argument(
        "--uniform",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set a user uniform in every cell (a --vary of uniforms.NAME wins)",
    )


def run(args, size) -> int:
    """``python -m viewer sweep``: validate everything, render every cell, then write."""
    from ..bench.progress import Progress
    from ..io.atomic import atomic_write
    from ..io.images import write_npy
    from ..renderer.user_uniforms import parse_option
    from ..tonemap import check_exposure

    exposure = check_exposure(args.exposure)
    if os.path.splitext(args.output)[1].lower() != ".png":
        raise ViewerError(f"{args.output}: the sweep grid is written as a PNG (.png)")
    variations = [parse_variation(text) for text in args.vary]
    grid = sweep_scenes(args.scene, variations)
    overrides = dict(parse_option(text) for text in args.uniform)
    varied = {v.path.split(".", 1)[1] for v in variations if v.path.startswith("uniforms.")}
    for scene in (scene for row in grid for scene in row):
        scene.uniforms.update({k: v for k, v in overrides.items() if k not in varied})
    shader_dir = args.shader_dir
    if shader_dir is not None and not os.path.isdir(shader_dir):
        raise ViewerError(f"--shader-dir {shader_dir}: not a directory")
    count = len(grid) * len(grid[0])
    with Progress(count, "sweep", summary=True) as bar:
        images = render_grid(grid, size, args.reference, bar.step, shader_dir, set(overrides) - varied)
    picture = grid_picture(images, variations, exposure, args.tonemap)
    atomic_write(args.output, lambda fh: picture.save(fh, format="PNG"), "an image")
    if args.npy:
        write_npy(args.npy, images)
    return 0
