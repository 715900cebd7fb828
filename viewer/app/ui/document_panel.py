"""The panel's document sections (the scene file, loading files and screenshots), the camera
section, the unsaved-changes question, and the error view's legend (imgui). UI only: each
widget calls a part's action (:class:`~viewer.app.document.editing.Editor`, the loader, the
screenshots) or sets a control; the panel (:mod:`viewer.app.ui.panel`) calls these functions
where the sections sit.
"""

from __future__ import annotations

import os

from ..errorview.legend import draw_legend, legend_layout
from .camera_controls import GROUP as CAMERA_GROUP

DIM = (0.7, 0.7, 0.7, 1.0)
WARN = (1.0, 0.8, 0.35, 1.0)
FULL_WIDTH = 1e-30  # imgui's item width -FLT_MIN: to the window's right edge


def path_field(imgui, key: str, hint: str, value: str, flags: int = 0) -> tuple[bool, str]:
    """A text field for a file path across the panel's whole width (no label beside it: the
    button under it names it), so a typical path shows whole; ``hint`` shows while empty."""
    imgui.set_next_item_width(-FULL_WIDTH)
    return imgui.input_text_with_hint(f"##{key}", hint, value, flags)


def _button(panel, label: str, key: str, action, enabled: bool = True, same_line: bool = False) -> None:
    """A button (greyed out when not ``enabled``) whose rectangle goes into ``panel.rects[key]``."""
    imgui = panel.imgui
    if same_line:
        imgui.same_line()
    imgui.begin_disabled(not enabled)
    if imgui.button(label):
        action()
    panel._track(key)
    imgui.end_disabled()


def scene_section(panel) -> None:
    """Save (Ctrl+S), save as, undo / redo, revert to file, and whether anything is unsaved."""
    imgui, app = panel.imgui, panel.app
    history = app.editor.history
    if app.editor.unsaved:
        imgui.text_colored(WARN, "unsaved changes")
    else:
        imgui.text_colored(DIM, "saved" if app.document.path else "not saved yet")
    hint = "(Ctrl+Z undo, Ctrl+Shift+Z / Ctrl+Y redo)"
    style = imgui.get_style()
    visible = imgui.get_window_width() - style.scrollbar_size - style.window_padding.x  # the panel scrolls sideways
    imgui.same_line()
    if imgui.get_cursor_pos_x() + imgui.calc_text_size(hint).x > visible:
        imgui.new_line()  # a narrow panel: on a line of its own, wrapped at the visible edge, not cut
    imgui.push_text_wrap_pos(visible)
    imgui.text_colored(DIM, hint)
    imgui.pop_text_wrap_pos()
    panel._track("text:undo_hint")
    _button(panel, "Save (Ctrl+S)", "button:save", app.editor.save)
    _button(
        panel, "Revert to file", "button:revert", app.editor.revert, enabled=bool(app.document.path), same_line=True
    )
    if app.recovery.recovered is not None and app.editor.unsaved:
        _button(panel, "Discard recovered edits", "button:discard_recovered", app.recovery.discard)
    _button(panel, f"Undo ({history.undo_steps})", "button:undo", app.editor.undo, enabled=history.undo_steps > 0)
    _button(
        panel,
        f"Redo ({history.redo_steps})",
        "button:redo",
        app.editor.redo,
        enabled=history.redo_steps > 0,
        same_line=True,
    )
    if getattr(panel, "_focus_save_as", False):
        imgui.set_keyboard_focus_here()
        panel._focus_save_as = False
    _, app.editor.save_as_path = path_field(imgui, "save_as", "a path to save the scene as", app.editor.save_as_path)
    panel._track("files.save_as")
    _button(panel, "Save as (Ctrl+Shift+S)", "button:save_as", app.editor.save_as)


def camera_section(panel) -> None:
    """eye, target, up, fov_y, near, far of the view (orbit and pan move the same numbers)."""
    for control in panel.app.controls:
        if control.group == CAMERA_GROUP:
            panel._control(control)
    panel.imgui.text_colored(DIM, "saved as the scene's [camera]; R returns to it")
    shown, own = panel.app.view_camera.fov_y, panel.app.orbit.camera.fov_y
    if shown != own:  # the view is narrower than the scene's image (viewer/app/view_camera.py)
        panel.imgui.text_colored(DIM, f"the view shows fov_y {shown:.4g}: narrower than [render] size")
        panel._track("text:framed_fov")


def quit_question(panel) -> None:
    """A window in the middle of the screen while quitting waits on unsaved changes."""
    imgui, app = panel.imgui, panel.app
    if not app.editor.quit_pending:
        return
    ww, wh = app.area.window_size
    imgui.set_next_window_pos((ww / 2, wh / 2), imgui.Cond_.always, (0.5, 0.5))
    flags = imgui.WindowFlags_.always_auto_resize | imgui.WindowFlags_.no_collapse | imgui.WindowFlags_.no_move
    imgui.begin("Unsaved changes###quit", None, flags)
    name = os.path.basename(app.document.path) if app.document.path else "this scene"
    imgui.text(f"{name} has changes that are not saved.")
    _button(panel, "Save and quit", "button:save_and_quit", lambda: app.editor.save() and app.request_quit())
    _button(panel, "Quit without saving", "button:quit_anyway", app.request_quit, same_line=True)
    _button(panel, "Cancel", "button:cancel_quit", app.editor.cancel_quit, same_line=True)
    imgui.end()


def heat_legend(panel, view_window_rect) -> None:
    """The error view's colour bar at the right edge of the 3D view (window units)."""
    x0, y0, x1, y1 = view_window_rect
    legend = legend_layout((x0, y0, x1 - x0, y1 - y0))
    if legend is not None:
        draw_legend(panel.imgui, panel.imgui.get_background_draw_list(), legend)


def files_section(panel) -> None:
    """Loading a file (typed, dropped, shipped) and taking screenshots (where, what size)."""
    imgui, app, o = panel.imgui, panel.app, panel.app.options
    imgui.text_wrapped(f"scene: {app.document.path or panel.status.scene_name}")
    panel._track("files.scene")
    entered, panel.load_path = path_field(
        imgui, "path", "a scene or mesh path", panel.load_path, imgui.InputTextFlags_.enter_returns_true
    )
    panel._track("files.path")
    if (imgui.button("Load scene or mesh (Enter)") or entered) and panel.load_path.strip():
        app.loader.load(os.path.expanduser(panel.load_path.strip()))
    panel._track("button:load")
    imgui.text_colored(DIM, "or drop a .toml / mesh file on the window")
    from ...resources import asset_path

    try:
        shipped = sorted(f for f in os.listdir(asset_path("scenes")) if f.endswith(".toml"))
    except OSError:
        shipped = []
    if shipped:
        changed, index = imgui.combo("shipped scenes", -1, shipped)
        if changed and index >= 0:
            app.loader.load(asset_path("scenes", shipped[index]))
    imgui.separator()
    changed, value = imgui.checkbox("at window size", o.screenshot_at_window_size)
    if changed:
        o.screenshot_at_window_size = value
    if not o.screenshot_at_window_size:
        changed, size = imgui.input_int2("size WxH", list(o.screenshot_size))
        if changed:
            o.screenshot_size = (max(1, size[0]), max(1, size[1]))
    changed, directory = imgui.input_text("folder", o.screenshot_dir)
    if changed:
        o.screenshot_dir = directory
    if imgui.button("Screenshot (S): PNG + .npy"):
        app.screenshots.take()
    panel._track("button:screenshot")
    if panel.status.last_screenshot:
        imgui.text_wrapped(f"last: {panel.status.last_screenshot}")
