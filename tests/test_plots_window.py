"""The teaching instruments in the viewer: the plots' data, and in a real window under Xvfb the
plots drawn, the term selector and the display transform (exposure, tone map) on screen."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from PIL import Image

import viewer
from viewer.app.input import keymap as K
from viewer.app.ui.plots import attenuation_curves, lobe_curves, radiance_histogram
from viewer.features import derive_features
from viewer.reference import lighting as L
from viewer.renderer import HeadlessRenderer
from viewer.tonemap import display_pixels

from app_harness import session
from conftest import SCENES

DEFAULT = os.path.join(SCENES, "default.toml")


# -- the plots' data (no window) ------------------------------------------------------------


@pytest.mark.parametrize("incidence", [0.0, 30.0, 70.0])
def test_lobe_curves_are_cos_alpha_and_cos_half_alpha(incidence):
    s = 24.0
    lobe = lobe_curves(s, incidence)
    alpha = np.radians(lobe["alpha_deg"])

    # The reference's lobe near its peak sums ln(1 - k) to k^5: relative error below
    # shininess k^6 / (6 (1 - k)) for k < LOBE_SERIES_LIMIT; elsewhere float64 rounding.
    def series_error(shininess):
        k = L.LOBE_SERIES_LIMIT
        return shininess * k**6 / (6.0 * (1.0 - k)) + 1e-13

    np.testing.assert_allclose(lobe["phong"], np.maximum(np.cos(alpha), 0.0) ** s, rtol=series_error(s), atol=1e-15)
    # in the plane of incidence h lies at alpha/2 from n: (n.h)^s = cos^s(alpha/2)
    np.testing.assert_allclose(lobe["blinn"], np.cos(alpha / 2.0) ** s, rtol=series_error(s), atol=1e-15)
    np.testing.assert_allclose(lobe["blinn_4s"], np.cos(alpha / 2.0) ** (4 * s), rtol=series_error(4 * s), atol=1e-15)
    peak = np.argmin(np.abs(alpha))
    assert lobe["phong"][peak] == pytest.approx(1.0, abs=1e-3)
    near = np.abs(alpha) < 0.2  # cos^4s(a/2) ~ cos^s(a) near the mirror direction
    assert np.abs(lobe["blinn_4s"][near] - lobe["phong"][near]).max() < 0.02
    assert (np.abs(np.radians(incidence) + alpha) < math.pi / 2).all()  # v above the surface only


def test_attenuation_curves_and_the_inverse_square():
    curves = attenuation_curves((1.0, 0.09, 0.032), 20.0)
    d = curves["d"]
    np.testing.assert_allclose(curves["f_att"], 1.0 / (1.0 + 0.09 * d + 0.032 * d * d), rtol=1e-15)
    shown = np.isfinite(curves["inverse_square"])
    np.testing.assert_allclose(curves["inverse_square"][shown], 1.0 / d[shown] ** 2, rtol=1e-15)
    assert shown.mean() > 0.9 and not shown[0]
    np.testing.assert_allclose(attenuation_curves((0.0, 0.0, 1.0), 5.0)["f_att"][-1], 1.0 / 25.0)


def test_radiance_histogram_counts_covered_pixels_above_one():
    image = np.zeros((4, 5, 4), np.float32)
    image[:2, :, 3] = 1.0
    image[0, :, 0] = [0.5, 1.5, 2.0, 3.0, 0.9]  # 3 of the 10 covered pixels exceed 1
    image[3, :, 0] = 9.0  # background: not counted
    h = radiance_histogram(image)
    assert h["pixels"] == 10 and h["counts"].sum() == 10 and h["above_one"] == pytest.approx(0.3)


# -- in a real window ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def big_session():
    with session((900, 1000)) as s:
        yield s


def test_the_plots_are_drawn_in_the_panel(big_session, tmp_path):
    app = big_session.open(viewer.load_scene(DEFAULT), scene_path=DEFAULT)
    before = big_session.screen()
    app.options.plots = True
    x0, y0, width, height = app.area.view_rect
    top = app.area.window_size[1] - (y0 + height)  # the view's top row in window coordinates
    rows, cols = np.nonzero(app.view_image()[..., 3] > 0.5)
    k = np.argsort(cols)[len(cols) // 4]  # a covered pixel, left of the middle (the torus)
    big_session.click(x0 + cols[k] + 0.5, top + rows[k] + 0.5, mods=K.MOD_CONTROL)
    big_session.pump(4)
    assert app.picking.report is not None
    plots = app.panel.plots
    point_lights = [i for i, light in enumerate(app.scene.lights) if light.type == "point" and light.enabled]
    assert plots.drawn == ["lobe"] + [f"attenuation{i}" for i in point_lights] + ["histogram"]
    after = big_session.screen()
    Image.fromarray(after).save(tmp_path / "plots.png")
    if os.environ.get("VIEWER_SCREENSHOT_DIR"):  # to look at: scripts write it there
        Image.fromarray(after).save(os.path.join(os.environ["VIEWER_SCREENSHOT_DIR"], "plots.png"))
    panel = app.panel.rects["panel"]
    region = (slice(int(panel[1]), int(panel[3])), slice(int(panel[0]), int(panel[2])))
    assert (after[region] != before[region]).any(axis=-1).mean() > 0.1  # the plots fill the panel
    assert app.ctx.error == "GL_NO_ERROR"


def test_the_term_selector_draws_one_term(big_session):
    app = big_session.open(viewer.load_scene(DEFAULT), scene_path=DEFAULT)
    app.options.term = "specular"
    big_session.pump(2)
    with HeadlessRenderer(ctx=app.ctx) as headless:
        expected = headless.render(
            app.scene, size=app.area.view_size, features=derive_features(app.scene, term="specular"), camera=app.camera
        )
    np.testing.assert_array_equal(app.view_image(), expected)
    assert "view.term" in app.panel.rects and "view.exposure" in app.panel.rects


@pytest.mark.parametrize("operator,stops", [("aces", 1.0), ("reinhard", -0.5), ("clamp", 2.0)])
def test_the_window_shows_the_png_display_transform(big_session, operator, stops):
    app = big_session.open(viewer.load_scene(DEFAULT), scene_path=DEFAULT, panel=False)
    app.options.exposure, app.options.tonemap = stops, operator
    app.input.on_key(ord("M"))  # no light markers
    big_session.pump(2)
    shown = big_session.screen().astype(int)
    expected = display_pixels(app.view_image()[..., :3], stops, operator).astype(int)
    # float32 GLSL (exp2, pow) against float64: at most 1 of 255, and rarely
    assert np.abs(shown - expected).max() <= 1
    assert (shown != expected).mean() < 0.01
