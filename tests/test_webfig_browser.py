"""The web figure (`python -m viewer export`) in a real browser: Debian's Chromium, headless,
WebGL2 on SwiftShader, driven by Playwright's Python package (no browser download).

Per shipped scene the page's canvas is compared with what `render` writes (the float frame
through viewer/tonemap.py's display transform, as the PNG), on the pixels both cover, and
the page's float target with the float frame itself. Rasterisers place triangle edges
alike only up to their own rules, so edge pixels are left to the percentile.
"""

from __future__ import annotations

import base64
import os

import numpy as np
import pytest

from conftest import scene_id, shipped_scenes

CHROMIUM = "/usr/bin/chromium"
# ANGLE on SwiftShader (Chromium's software GL): WebGL2 with no GPU, no window.
CHROMIUM_ARGS = ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--use-gl=angle"]
PAGE_TIMEOUT_MS = 120_000
# 8-bit: the PNG's sRGB bytes against the canvas, per pixel the largest channel difference, at
# the 99th percentile of the pixels both cover: 1 LSB. The two rasterisers snap vertices to
# different grids (WebGL on SwiftShader: SUBPIXEL_BITS 4, 1/16 px; llvmpipe: 8, 1/256 px), so
# every varying is taken up to ~1/32 px from where llvmpipe takes it. On smooth shading that
# is below a level; across a texture's sharp edges (the brick maps' mortar lines, a texel or two
# wide) it is not: there the 99th percentile is 2 LSB and the 98th is 1 (docs/teaching.md).
CANVAS_LSB_P99 = 1
TEXTURED_LSB = {98: 1, 99: 2}
# float: |L_web - L_gl| / max(L_gl, 1/255) per channel, the median over covered pixels: the
# same sub-pixel shift, measured 1.9e-5..2.8e-4 over the shipped scenes (docs/teaching.md); a
# shading code that differed (a term, a model, a guard) shows at 1e-2 and above.
FLOAT_RELATIVE_P50 = 5e-4

SCENES = shipped_scenes()


@pytest.fixture(scope="module")
def browser():
    """One headless Chromium for the module; a missing /usr/bin/chromium fails (scripts/setup.sh --test)."""
    os.environ.setdefault("PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD", "1")
    from playwright.sync_api import sync_playwright

    assert os.path.exists(CHROMIUM), f"{CHROMIUM} missing: run sh scripts/setup.sh --test"
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        yield browser
        browser.close()


class Figure:
    """One exported page open in the browser, with its console messages."""

    def __init__(self, browser, path: str):
        self.page = browser.new_page()
        self.messages = []
        self.page.on("console", lambda m: self.messages.append(f"{m.type}: {m.text}"))
        self.page.on("pageerror", lambda e: self.messages.append(f"pageerror: {e}"))
        self.page.goto("file://" + path)
        self.page.wait_for_function(
            "window.figure !== undefined || document.getElementById('status').textContent !== 'Loading...'",
            timeout=PAGE_TIMEOUT_MS,
        )
        status = self.page.text_content("#status")
        assert self.page.evaluate("window.figure !== undefined"), f"the page failed: {status}; {self.messages}"
        self.size = tuple(
            self.page.evaluate("[document.getElementById('figure').width, document.getElementById('figure').height]")
        )

    def canvas(self) -> np.ndarray:
        width, height = self.size
        raw = base64.b64decode(self.page.evaluate("window.figure.canvasPixels()"))
        return np.frombuffer(raw, np.uint8).reshape(height, width, 4)

    def float_frame(self) -> np.ndarray:
        width, height = self.size
        raw = base64.b64decode(self.page.evaluate("window.figure.floatPixels()"))
        return np.frombuffer(raw, "<f4").reshape(height, width, 4)

    def errors(self) -> list[str]:
        return [m for m in self.messages if m.startswith(("error", "pageerror"))]

    def close(self) -> None:
        self.page.close()


def export(scene_path: str, out: str, *extra) -> None:
    from viewer.cli import main

    assert main(["export", scene_path, "-o", out, *extra]) == 0


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    folder = tmp_path_factory.mktemp("figures")

    def make(scene_path: str) -> str:
        out = str(folder / (scene_id(scene_path) + ".html"))
        if not os.path.exists(out):
            export(scene_path, out)
        return out

    return make


def agreement(web_bytes, web_float, image) -> tuple[np.ndarray, float, int]:
    """(per pixel the largest channel's LSB difference, the median relative float difference,
    covered pixels) on the pixels both cover."""
    from viewer.tonemap import display_pixels

    png = display_pixels(image)  # what `render -o x.png` writes
    covered = (image[..., 3] > 0.5) & (web_float[..., 3] > 0.5)
    lsb = np.abs(web_bytes[..., :3].astype(int) - png[..., :3].astype(int)).max(axis=-1)[covered]
    relative = (np.abs(web_float[..., :3] - image[..., :3]) / np.maximum(np.abs(image[..., :3]), 1 / 255))[covered]
    return lsb, float(np.median(relative)), int(covered.sum())


@pytest.mark.parametrize("scene_path", SCENES, ids=scene_id)
def test_page_draws_what_render_draws(browser, exported, headless, scene_path):
    from viewer.features import derive_features
    from viewer.inputs import as_scene

    figure = Figure(browser, exported(scene_path))
    try:
        scene = as_scene(scene_path, None)
        assert figure.size == tuple(scene.render.size)
        image = headless.render(scene)
        lsb, relative, covered = agreement(figure.canvas(), figure.float_frame(), image)
        p98, p99 = np.percentile(lsb, [98, 99])
        print(
            f"{scene_id(scene_path)}: covered {covered} px, LSB p98 {p98:g} p99 {p99:g} max {lsb.max()}, "
            f"median relative {relative:.1e}, {os.path.getsize(exported(scene_path)):,} bytes"
        )
        assert covered > 0.05 * image.shape[0] * image.shape[1]
        if derive_features(scene).maps:
            assert p98 <= TEXTURED_LSB[98] and p99 <= TEXTURED_LSB[99]
        else:
            assert p99 <= CANVAS_LSB_P99
        assert relative <= FLOAT_RELATIVE_P50
        assert figure.errors() == []
    finally:
        figure.close()


def changed_share(before: np.ndarray, after: np.ndarray) -> float:
    return float((np.abs(before.astype(int) - after.astype(int)).max(axis=-1) > 2).mean())


@pytest.fixture(scope="module")
def phong_figure(browser, exported):
    from conftest import SCENES as folder

    figure = Figure(browser, exported(os.path.join(folder, "phong.toml")))
    yield figure
    figure.close()


def set_range(figure, element_id: str, value: float) -> None:
    figure.page.eval_on_selector(
        f"#{element_id}", "(e, v) => { e.value = v; e.dispatchEvent(new Event('input')); }", value
    )
    figure.page.evaluate("new Promise(requestAnimationFrame)")


@pytest.mark.parametrize(
    "control, value", [("shininess", 4), ("kd_r", 1.0), ("ks_g", 0.0), ("light_x", 3.0), ("light_g", 0.2)]
)
def test_a_slider_changes_the_picture(phong_figure, control, value):
    before = phong_figure.canvas()
    old = phong_figure.page.eval_on_selector(f"#{control}", "e => e.value")
    set_range(phong_figure, control, value)
    try:
        assert changed_share(before, phong_figure.canvas()) > 0.002
    finally:
        set_range(phong_figure, control, old)
    assert np.array_equal(before, phong_figure.canvas())  # back where it was: the same picture
    assert phong_figure.errors() == []


def test_switches_change_the_picture(phong_figure):
    before = phong_figure.canvas()
    for element_id, value in (("specular", "blinn"), ("term", "diffuse"), ("term", "ambient")):
        phong_figure.page.select_option(f"#{element_id}", value)
        phong_figure.page.evaluate("new Promise(requestAnimationFrame)")
        assert changed_share(before, phong_figure.canvas()) > 0.002, (element_id, value)
    phong_figure.page.select_option("#term", "all")
    phong_figure.page.select_option("#specular", "phong")
    phong_figure.page.evaluate("new Promise(requestAnimationFrame)")
    assert np.array_equal(before, phong_figure.canvas())
    assert phong_figure.errors() == []


def test_drag_and_wheel_move_the_camera(phong_figure):
    page = phong_figure.page
    before = phong_figure.canvas()
    box = page.locator("#figure").bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + 120, y + 30, steps=6)
    page.mouse.up()
    page.evaluate("new Promise(requestAnimationFrame)")
    dragged = phong_figure.canvas()
    assert changed_share(before, dragged) > 0.05
    page.mouse.wheel(0, -100)  # one notch towards the target
    page.evaluate("new Promise(requestAnimationFrame)")
    assert changed_share(dragged, phong_figure.canvas()) > 0.05
    page.dblclick("#figure")  # home view
    page.evaluate("new Promise(requestAnimationFrame)")
    assert np.array_equal(before, phong_figure.canvas())
    assert phong_figure.errors() == []
