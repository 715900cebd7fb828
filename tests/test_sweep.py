"""Figure sweeps: a labelled grid of single renders, the stacked float images, one-line errors."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image
from test_cli import run

import viewer
from viewer.errors import ViewerError
from viewer.figures.sweep import grid_layout, parse_variation
from viewer.tonemap import display_pixels

from conftest import SCENES

DEFAULT = f"{SCENES}/default.toml"
SHININESS = "objects[0].material.shininess=1,64"
COLOURS = "lights[0].color=[1,0.2,0.2],[0.2,0.2,1],0.5"


def test_two_parameters_give_a_grid_of_single_renders(tmp_path, headless):
    png, npy = tmp_path / "grid.png", tmp_path / "grid.npy"
    r = run(
        "sweep", DEFAULT, "--vary", SHININESS, "--vary", COLOURS, "-o", str(png), "--npy", str(npy), "--size", "48x36"
    )
    assert r.returncode == 0, r.stderr
    # not on a terminal (a pipe here): one summary line, not a line a cell
    assert r.stderr.startswith("sweep: 6/6 in ") and r.stderr.count("\n") == 1, r.stderr
    stack = np.load(npy)
    assert stack.shape == (2, 3, 36, 48, 4) and stack.dtype == np.float32
    variations = [parse_variation(SHININESS), parse_variation(COLOURS)]
    layout = grid_layout(variations, 48, 36)
    picture = np.asarray(Image.open(png))
    assert picture.shape[1::-1] == layout["size"]
    for i, shininess in enumerate((1.0, 64.0)):
        for j, colour in enumerate(((1, 0.2, 0.2), (0.2, 0.2, 1), (0.5, 0.5, 0.5))):
            scene = viewer.load_scene(DEFAULT)
            scene.objects[0].material.shininess = shininess
            scene.lights[0].color = colour
            single = headless.render(scene, size=(48, 36))
            np.testing.assert_array_equal(stack[i, j], single, err_msg=f"cell {i},{j}")
            x, y = layout["cells"][i][j]
            np.testing.assert_array_equal(picture[y : y + 36, x : x + 48], display_pixels(single[..., :3]))
    assert len({stack[i, j].tobytes() for i in range(2) for j in range(3)}) == 6  # all cells differ


def test_one_parameter_is_one_row(tmp_path):
    npy = tmp_path / "row.npy"
    r = run(
        "sweep",
        DEFAULT,
        "--vary",
        "render.specular=phong,blinn",
        "-o",
        str(tmp_path / "row.png"),
        "--npy",
        str(npy),
        "--size",
        "32x24",
        "--reference",
    )
    assert r.returncode == 0, r.stderr
    stack = np.load(npy)
    assert stack.shape == (1, 2, 24, 32, 4)
    assert not np.array_equal(stack[0, 0], stack[0, 1])


@pytest.mark.parametrize(
    "vary,words",
    [
        ("objects[0].material.shinyness=1,2", "objects[0].material.shinyness: unknown field"),
        ("objects[3].material.ks=0.5", "objects[3]: no such entry (the scene has 2)"),
        ("objects[0].material.shininess=1,abc", "objects[0].material.shininess"),
        ("objects[0].material.shininess=-1", "objects[0].material.shininess"),
        ("lights[0].color=[1,0", "unbalanced '['"),
        ("objects[0]..ks=1", "is not a field path"),
        ("shininess", "expected PATH=V1,V2"),
    ],
)
def test_a_bad_path_or_value_is_one_line_naming_it(tmp_path, vary, words):
    out = tmp_path / "grid.png"
    r = run("sweep", DEFAULT, "--vary", vary, "-o", str(out), "--size", "16x12")
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and words in r.stderr and "Traceback" not in r.stderr
    assert "--vary" in r.stderr
    assert not out.exists()


def test_at_most_two_parameters(tmp_path):
    r = run("sweep", DEFAULT, *["--vary", SHININESS] * 3, "-o", str(tmp_path / "g.png"))
    assert r.returncode == 2 and "one or two --vary" in r.stderr


def test_values_are_numbers_colours_or_words():
    v = parse_variation("lights[1].color=[1,0,0], 0.5 ,[0, 1, 0.25]")
    assert v.steps == ("lights", 1, "color") and v.name == "color"
    assert v.values == ([1, 0, 0], 0.5, [0, 1, 0.25])
    assert parse_variation("render.specular=phong,blinn").values == ("phong", "blinn")
    with pytest.raises(ViewerError, match="not a number"):
        parse_variation("objects[0].material.ks=1e")


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_is_redrawn_in_place_on_a_terminal_and_summed_up_elsewhere():
    from viewer.bench.progress import Progress

    terminal, log = _Terminal(), io.StringIO()
    for stream in (terminal, log):
        with Progress(3, "sweep", stream=stream, summary=True) as bar:
            for k in range(3):
                bar.step(f"cell {k}")
    assert terminal.getvalue().count("\r") == 3 and terminal.getvalue().count("\n") == 1
    assert "3/3" in terminal.getvalue().rsplit("\r", 1)[1]
    assert log.getvalue().startswith("sweep: 3/3 in ") and log.getvalue().count("\n") == 1
