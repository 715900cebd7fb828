"""The panel's document and camera sections, the unsaved-changes question, and the error
view's legend (imgui). UI only: each widget calls a
:class:`~viewer.app.workbench.SceneEditing` action or sets a control; the panel
(:mod:`viewer.app.panel`) calls these functions where the sections sit.
"""

from __future__ import annotations

import os

from .camera_controls import GROUP as CAMERA_GROUP
from .legend import draw_legend, legend_layout

DIM = (0.7, 0.7, 0.7, 1.0)
WARN = (1.0, 0.8, 0.35, 1.0)


def scene_section(panel) -> None:
    """Save (Ctrl+S), save as, undo / redo, revert to file, and whether anything is unsaved."""
    imgui, app = panel.imgui, panel.app
    history = app.history
    if app.unsaved:
        imgui.text_colored(WARN, "unsaved changes")
    else:
        imgui.text_colored(DIM, "saved" if app.scene_path else "not saved yet")
    imgui.same_line()
    imgui.text_colored(DIM, "(Ctrl+Z undo, Ctrl+Shift+Z / Ctrl+Y redo)")
    if imgui.button("Save (Ctrl+S)"):
        app.save()
    panel._track("button:save")
    imgui.same_line()
    imgui.begin_disabled(not app.scene_path)
    if imgui.button("Revert to file"):
        app.revert()
    panel._track("button:revert")
    imgui.end_disabled()
    imgui.begin_disabled(history.undo_steps == 0)
    if imgui.button(f"Undo ({history.undo_steps})"):
        app.undo()
    panel._track("button:undo")
    imgui.end_disabled()
    imgui.same_line()
    imgui.begin_disabled(history.redo_steps == 0)
    if imgui.button(f"Redo ({history.redo_steps})"):
        app.redo()
    panel._track("button:redo")
    imgui.end_disabled()
    if getattr(panel, "_focus_save_as", False):
        imgui.set_keyboard_focus_here()
        panel._focus_save_as = False
    _, app.save_as_path = imgui.input_text("save as", app.save_as_path)
    panel._track("files.save_as")
    if imgui.button("Save as (Ctrl+Shift+S)"):
        app.save_as()
    panel._track("button:save_as")


def camera_section(panel) -> None:
    """eye, target, up, fov_y, near, far of the view (orbit and pan move the same numbers)."""
    for control in panel.app.controls:
        if control.group == CAMERA_GROUP:
            panel._control(control)
    panel.imgui.text_colored(DIM, "saved as the scene's [camera]; R returns to it")


def quit_question(panel) -> None:
    """A window in the middle of the screen while quitting waits on unsaved changes."""
    imgui, app = panel.imgui, panel.app
    if not app.quit_pending:
        return
    ww, wh = app.window_size
    imgui.set_next_window_pos((ww / 2, wh / 2), imgui.Cond_.always, (0.5, 0.5))
    flags = imgui.WindowFlags_.always_auto_resize | imgui.WindowFlags_.no_collapse | imgui.WindowFlags_.no_move
    imgui.begin("Unsaved changes###quit", None, flags)
    name = os.path.basename(app.scene_path) if app.scene_path else "this scene"
    imgui.text(f"{name} has changes that are not saved.")
    if imgui.button("Save and quit"):
        if app.save():
            app.request_quit()
    panel._track("button:save_and_quit")
    imgui.same_line()
    if imgui.button("Quit without saving"):
        app.request_quit()
    panel._track("button:quit_anyway")
    imgui.same_line()
    if imgui.button("Cancel"):
        app.cancel_quit()
    panel._track("button:cancel_quit")
    imgui.end()


def heat_legend(panel, view_window_rect) -> None:
    """The error view's colour bar at the right edge of the 3D view (window units)."""
    x0, y0, x1, y1 = view_window_rect
    legend = legend_layout((x0, y0, x1 - x0, y1 - y0))
    if legend is not None:
        draw_legend(panel.imgui, panel.imgui.get_background_draw_list(), legend)
