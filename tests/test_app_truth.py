"""The viewer tells the truth in every layout (issue 23, the view half), in a real window
(a private Xvfb; llvmpipe through GLX) at the size a user gets, 1280x800:

- the error view (E) agrees with the reference in the default layout (panel and status bar
  beside a view narrower than the scene's image, whose field the view widens), after Tab
  (the whole window) and at 700x500, on every shipped scene: the heat map on screen is dark
  and the figures are the frames tolerance's (tests/frames.py);
- a screenshot at a chosen size is ``python -m viewer render --size`` of the saved scene,
  bit for bit (viewer/app/view_camera.py states the rule);
- the panel's width follows the window: after 1280x800 -> 700x500 the view keeps at least
  half of it.
"""

from __future__ import annotations

import os
import re
import shutil
import time

import numpy as np
import pytest

import viewer
from viewer.app.errorview.comparison import heat_colors
from viewer.app.errorview.legend import BAR_MARGIN, BAR_WIDTH, LABEL_WIDTH
from viewer.app.gl.present import srgb_display
from viewer.app.input import keymap as K
from viewer.app.ui.layout import PANEL_SHARE
from viewer.app.view_camera import ViewCamera
from viewer.app.window import DEFAULT_SIZE

from app_harness import render_cli, window_fixtures
from conftest import SCENES, scene_id, shipped_scenes
from frames import COVERAGE_MISMATCH_LIMIT, compare, frame_tolerance

# A heat-map pixel this red or redder shows an error of about 5e-4 or more (heat_colors: red
# is 1e-3); the frames tolerance is 2e-5 plus 6e-7 per unit of shininess, far below it.
BRIGHT_RED = 200
BRIGHT_ERROR = 5e-4


window, _window_checks = window_fixtures(DEFAULT_SIZE, name="window", close_app=True, restore_size=True)


def resize(s, size) -> None:
    s.resize(size)


def open_scene(s, path):
    app = s.open(viewer.load_scene(path), scene_path=path, frames=3)
    app.options.markers = False  # the heat map alone in the view (markers are drawn over it)
    app.errors.settle_s = 0.0  # no wait for the view to settle: nothing moves here
    return app


def check_error_view(s, layout: str) -> str:
    """E's result for the current view: GPU = reference by the frames rule, and dark on screen."""
    app = s.app
    assert s.wait_for_error_view(timeout=120), f"{layout}: no result"
    s.pump()
    job, stats = app.errors.finished, app.errors.stats()
    camera = app.view_camera
    assert job.camera == camera.at(job.camera.size)  # the view's camera, at 1/k of its size
    c = compare(job.gpu_image, job.reference, job.planes, frame_tolerance(app.scene))
    where = f"{layout} {app.area.view_size}: {c}"
    assert c.interior_pixels >= 100, where  # as assert_frames_agree asks
    assert c.interior_max_error <= c.tolerance, where
    assert c.coverage_mismatch_off_silhouette == 0 and c.coverage_mismatch <= COVERAGE_MISMATCH_LIMIT, where
    covered = (job.gpu_image[..., 3] > 0) | (job.reference[..., 3] > 0)
    assert (stats.error > BRIGHT_ERROR).sum() <= COVERAGE_MISMATCH_LIMIT * covered.sum(), where
    # the status bar shows these figures
    figures = app.panel.status.figures if app.area.ui_visible else None
    if figures is not None:
        shown = re.search(r"vs reference: max (\S+) RMS (\S+) \|", figures)
        assert shown and shown.group(0) == f"vs reference: {stats.summary} |", figures
        # the silhouette pixels that differ are counted at the line's end
        assert figures.endswith(f" | {stats.edge_note}") if stats.edge_note else "edge px" not in figures, figures
        # the figures are those off silhouettes: float32 rounding, within the frame tolerance
        assert float(shown.group(1)) <= c.tolerance and float(shown.group(2)) <= c.tolerance, figures
    # on screen: the heat map, dark (left of the legend's bar and its labels)
    x0, y0, w, h = app.area.view_rect
    fh = app.area.framebuffer_size[1]
    legend = BAR_WIDTH + LABEL_WIDTH + 2 * BAR_MARGIN + 8
    screen = s.screen()[fh - y0 - h : fh - y0, x0 : x0 + w - legend]
    assert (screen[..., 0] >= BRIGHT_RED).sum() <= COVERAGE_MISMATCH_LIMIT * covered.sum() * (
        w * h
    ) / stats.error.size, where
    # what is shown is this heat map, stretched over the view (nearest texel at each pixel centre)
    hh, hw = stats.error.shape
    rows = ((np.arange(h) + 0.5) * hh / h).astype(int)
    cols = ((np.arange(screen.shape[1]) + 0.5) * hw / w).astype(int)
    expected = heat_colors(stats.error)[rows][:, cols, :3]
    assert (screen == expected).all(axis=-1).mean() > 0.99, where
    return (
        f"{layout} {app.area.view_size[0]}x{app.area.view_size[1]}: max {stats.max_error:.2g} "
        f"(off silhouettes {stats.max_off_silhouette:.2g}) RMS {stats.rms_error:.2g}"
    )


def waiting_line(app) -> list[str]:
    """The view's line saying the error view waits for its reference (only while the status bar is hidden)."""
    return [text for *_, text in app.labels() if text.startswith("error view: computing the reference")]


@pytest.mark.parametrize("path", shipped_scenes(), ids=scene_id)
def test_the_error_view_agrees_in_every_layout(window, path):
    app = open_scene(window, path)
    assert app.area.ui_visible and app.area.view_size[0] < DEFAULT_SIZE[0]  # the default layout
    app.input.on_key(ord("E"))
    lines = [check_error_view(window, "default layout")]
    app.input.on_key(K.KEY_TAB)  # the whole window
    window.pump(2)
    assert not app.area.ui_visible and app.area.view_size == app.area.framebuffer_size
    # a bigger view: a new reference, the live picture meanwhile, and no status bar to say so
    assert waiting_line(app), app.labels()
    lines.append(check_error_view(window, "Tab"))
    assert not waiting_line(app)
    app.input.on_key(K.KEY_TAB)
    resize(window, (700, 500))
    assert app.area.ui_visible
    lines.append(check_error_view(window, "700x500"))
    print(f"{scene_id(path)}: " + "; ".join(lines))


def test_the_default_layout_frames_its_narrow_view(window):
    """The case the bug hid in: the view (window minus panel) is narrower than the scene's
    image, so its camera's field is wider than the scene's; the error view uses that camera."""
    app = open_scene(window, os.path.join(SCENES, "default.toml"))
    camera = app.view_camera
    assert camera.size == app.area.view_size and camera.fov_y > app.orbit.camera.fov_y
    app.input.on_key(ord("E"))
    check_error_view(window, "default layout")
    assert app.errors.finished.camera.fov_y == camera.fov_y
    window.click_widget("header:camera")  # the Camera section says what the view shows
    window.pump(2)
    assert "text:framed_fov" in app.panel.rects


def test_a_screenshot_at_a_chosen_size_is_render_size_of_the_saved_scene(window, tmp_path):
    path = tmp_path / "default.toml"
    shutil.copy(os.path.join(SCENES, "default.toml"), path)
    app = open_scene(window, str(path))
    window.drag((900, 300), (960, 260))  # a view only the window has, then saved
    assert app.editor.save()
    size = app.area.view_size  # 819x739: the size the issue compared
    assert app.view_camera.fov_y > app.orbit.camera.fov_y  # the window widens its narrow view ...
    app.options.screenshot_at_window_size = False
    app.options.screenshot_size = size
    png, npy = app.screenshots.take(stem=str(tmp_path / "chosen"))
    shot = np.load(npy)
    np.testing.assert_array_equal(shot, render_cli(path, size, tmp_path))  # ... a chosen size does not
    assert ViewCamera.for_image(viewer.load_scene(path).camera, size) == app.screenshots.image_camera(size)
    # another shape too, and the window-size screenshot is the view as shown
    np.testing.assert_array_equal(
        np.load(app.screenshots.take(stem=str(tmp_path / "wide"), size=(320, 120))[1]),
        render_cli(path, (320, 120), tmp_path),
    )
    app.options.screenshot_at_window_size = True
    np.testing.assert_array_equal(np.load(app.screenshots.take(stem=str(tmp_path / "window"))[1]), app.view_image())


def test_the_panel_gives_the_view_back_when_the_window_shrinks(window):
    app = open_scene(window, os.path.join(SCENES, "default.toml"))
    assert app.area.panel_width == round(PANEL_SHARE * DEFAULT_SIZE[0])
    assert app.options.panel_share is None  # nothing was dragged at launch
    resize(window, (700, 500))
    x0, _, w, _ = app.area.view_rect
    assert w >= 0.5 * 700 and x0 == round(app.panel.rects["panel"][2])
    # by its pixels: the panel ends where the view begins (the view's background starts there)
    window.pump(2)
    row = window.screen()[100]
    background = np.round(np.asarray(srgb_display(app.scene.render.background)) * 255)
    assert (np.abs(row[x0 + 2].astype(int) - background) <= 1).all()
    assert not (np.abs(row[x0 - 4].astype(int) - background) <= 1).all()
    # and back: the same share of the larger window
    resize(window, DEFAULT_SIZE)
    assert app.area.panel_width == round(PANEL_SHARE * DEFAULT_SIZE[0])


# -- smaller things a new user hits ---------------------------------------------------------


def test_nothing_holds_focus_at_launch_and_the_idle_window_stops_drawing(window):
    app = open_scene(window, os.path.join(SCENES, "default.toml"))
    frames = window.run_loop(timeout=20, stop_when_idle=True)
    assert len(frames) < 10  # the loop went idle by itself
    assert not app.panel.want_keyboard and not app.panel.item_active and not app.needs_frame()
    # by its pixels: the exposure field shows its value and nothing that reads as a cursor
    # (a slider's grab sat on the centred "0.000"), and stays the same while idle
    imgui = app.panel.imgui
    x0, y0, x1, y1 = (int(round(v)) for v in window.widget_rect("view.exposure"))
    window.pump(2)
    field = window.screen()[y0:y1, x0:x1].astype(int)
    for colour in (imgui.Col_.slider_grab, imgui.Col_.slider_grab_active):
        c = imgui.get_style().color_(colour)
        assert not (np.abs(field - np.round(np.array([c.x, c.y, c.z]) * 255)) <= 24).all(axis=-1).any()
    time.sleep(0.7)  # a text cursor blinks every 0.6 s
    window.pump()
    assert (window.screen()[y0:y1, x0:x1] == field).all()


def test_a_press_just_after_leaving_the_panel_reaches_the_view(window):
    app = open_scene(window, os.path.join(SCENES, "default.toml"))
    x0, y0, x1, y1 = window.widget_rect("view.exposure")
    app.input.on_cursor_pos((x0 + x1) / 2, (y0 + y1) / 2)  # over a panel widget: imgui wants the mouse
    window.pump(2)
    assert app.panel.want_mouse
    before = window.screen()
    vx0, _, vx1, vy1 = app.area.layout.view_window_rect
    start = ((vx0 + vx1) / 2, vy1 / 2)
    app.input.on_cursor_pos(*start)  # out of the panel, and pressed at once
    app.input.on_mouse_button(K.MOUSE_LEFT, K.PRESS)
    assert app.input.drag is not None and app.input.drag.kind == "orbit"
    app.input.on_cursor_pos(start[0] + 80, start[1])
    app.input.on_mouse_button(K.MOUSE_LEFT, K.RELEASE)
    window.pump(2)
    assert app.orbit.camera != app.scene.camera
    x, y, w, h = app.area.view_rect
    fh = app.area.framebuffer_size[1]
    assert (window.screen()[fh - y - h : fh - y, x : x + w] != before[fh - y - h : fh - y, x : x + w]).any(
        axis=-1
    ).mean() > 0.02


def test_labels_are_whole_in_the_narrowest_panel(window):
    resize(window, (640, 480))
    app = open_scene(window, os.path.join(SCENES, "default.toml"))
    assert app.area.panel_width == 270  # PANEL_MIN_WIDTH
    _, _, px1, _ = app.panel.rects["panel"]
    visible = px1 - app.panel.imgui.get_style().scrollbar_size
    keys = ("view.exposure", "view.term", "view.tonemap", "text:undo_hint", "objects[0].material.shininess")
    for key in (*keys, "program:objects[0]"):  # "program: ambient + diffuse + blinn lobe", wrapped
        x0, y0, x1, y1 = window.widget_rect(key)
        assert x1 <= visible, f"{key} ends at {x1}, the panel shows up to {visible}"


def test_a_window_too_small_for_the_panel_says_so(window):
    app = open_scene(window, os.path.join(SCENES, "default.toml"))
    assert not any("panel hidden" in text for *_, text in app.labels())
    resize(window, (400, 300))
    assert not app.area.ui_visible and app.area.view_size == app.area.framebuffer_size
    hint = [(x, y, text) for x, y, _, text in app.labels() if "panel hidden" in text or "for it" in text]
    assert hint and " ".join(t for *_, t in hint).startswith("panel hidden: the window needs 430x181")
    window.pump(2)
    # by its pixels: the hint's amber text in the view's top-left corner
    corner = window.screen()[:40, :240].astype(int)
    assert (np.abs(corner - (255, 217, 77)) <= 40).all(axis=-1).sum() > 30
    app.input.on_key(K.KEY_TAB)  # hidden on purpose: no hint
    window.pump()
    assert not any("panel hidden" in text for *_, text in app.labels())
