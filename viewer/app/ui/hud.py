"""What imgui draws outside the panel: the pinned status bar, the overlay labels over the
3D view, and the help window. Functions of the status view-model, the layout and the
options (UI only).

The status bar shows :class:`~viewer.app.ui.status.StatusView`'s lines; to show something
new, add a field there and a line here.
"""

from __future__ import annotations

from ..input.keymap import help_rows
from .layout import STATUS_HEIGHT
from .status import loading_text

ERROR_RED = (1.0, 0.45, 0.4, 1.0)
OK_GREEN = (0.5, 0.9, 0.5, 1.0)
DIM = (0.7, 0.7, 0.7, 1.0)


def _track(imgui, rects: dict, key: str) -> None:
    lo, hi = imgui.get_item_rect_min(), imgui.get_item_rect_max()
    rects[key] = (lo.x, lo.y, hi.x, hi.y)


def status_bar(imgui, status, window_size, rects: dict) -> None:
    """Pinned along the bottom: the figures, the latest error or message, the last screenshot
    (or the scene's name). Each line's rectangle goes into ``rects`` (tests read them)."""
    ww, wh = window_size
    imgui.set_next_window_pos((0, max(wh - STATUS_HEIGHT, 0)), imgui.Cond_.always)
    imgui.set_next_window_size((max(ww, 1), STATUS_HEIGHT), imgui.Cond_.always)
    imgui.set_next_window_bg_alpha(0.96)
    flags = (
        imgui.WindowFlags_.no_decoration
        | imgui.WindowFlags_.no_move
        | imgui.WindowFlags_.no_saved_settings
        | imgui.WindowFlags_.no_focus_on_appearing
        | imgui.WindowFlags_.no_nav
    )
    imgui.begin("###status", None, flags)
    lo, hi = imgui.get_window_pos(), imgui.get_window_size()
    rects["status"] = (lo.x, lo.y, lo.x + hi.x, lo.y + hi.y)
    imgui.text(status.figures)
    _track(imgui, rects, "status.figures")
    latest = status.latest
    if status.loading and not status.shader_errors:  # a load in the background: stage and share
        imgui.progress_bar(
            status.loading_fraction,
            (min(ww * 0.5, 420), 0),
            loading_text(status.loading, status.loading_stage, status.loading_fraction),
        )
    elif latest is not None:
        imgui.text_colored(ERROR_RED if latest.level == "error" else DIM, latest.text)
    else:
        imgui.text_colored(OK_GREEN if status.reload_line.startswith("shaders reloaded") else DIM, status.reload_line)
    _track(imgui, rects, "status.latest")
    where = f"screenshot: {status.last_screenshot}" if status.last_screenshot else f"scene: {status.scene_name}"
    imgui.text_colored(DIM, f"{where} | {status.renderer}" if status.renderer else where)
    _track(imgui, rects, "status.where")
    imgui.end()


def labels(imgui, view_rect, items) -> None:
    """``items`` (x, y, rgba, text) behind every imgui window and clipped to ``view_rect``
    (x0, y0, x1, y1 in window units): no label is drawn over the panel."""
    draw = imgui.get_background_draw_list()
    x0, y0, x1, y1 = view_rect
    draw.push_clip_rect((x0, y0), (x1, y1), False)
    for x, y, rgba, text in items:
        draw.add_text((x, y), imgui.get_color_u32(tuple(rgba)), text)
    draw.pop_clip_rect()


def help_window(imgui, window_size, options) -> None:
    """The keymap's rows in a window at the centre; its close button or Esc closes it."""
    ww, wh = window_size
    imgui.set_next_window_pos((ww / 2, wh / 2), imgui.Cond_.always, (0.5, 0.5))
    imgui.set_next_window_bg_alpha(0.92)
    flags = imgui.WindowFlags_.always_auto_resize | imgui.WindowFlags_.no_collapse
    expanded, opened = imgui.begin("Keyboard and mouse (Esc closes)", True, flags)
    if expanded:
        for keys, what in help_rows():
            imgui.text_colored(OK_GREEN, f"{keys:>14}")
            imgui.same_line()
            imgui.text(what)
    imgui.end()
    if opened is False:
        options.help = False
