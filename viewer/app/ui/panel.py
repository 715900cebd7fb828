"""The imgui control panel and the status bar (imgui-bundle, fed and drawn in the window's
context beside moderngl by :mod:`viewer.app.ui.imgui_backend`). UI only: every widget
reads and writes a :class:`~viewer.app.controls.Control` or calls an app action; what it
shows about the app's state comes from one :class:`~viewer.app.ui.status.StatusView`.

The panel is docked on the left (drag its right edge to change its width); the status
bar is pinned along the bottom, whatever the panel's scroll.

Each widget's screen rectangle is kept in :attr:`Panel.rects` (by control key or button
label), so tests can click exactly where a user would.
"""

from __future__ import annotations

import numpy as np

from .. import control_table as T
from .. import controls as S
from . import document_panel as workbench_ui
from . import hud, inspect_panel, uniform_panel
from .hud import DIM, ERROR_RED, OK_GREEN
from .layout import PANEL_MIN_WIDTH, STATUS_HEIGHT, panel_width_within
from .status import StatusView, mesh_label
from .widget_values import as_set, shortest

LABEL_WIDTH = 122  # room for a widget's label right of it: "exposure (stops)" (16 characters) and a gap
WINDOW_HOVER_PADDING = 4  # imgui's WINDOWS_HOVER_PADDING: a window's resize edge reaches this far out


class Panel:
    def __init__(self, app, glfw_window):
        from imgui_bundle import imgui

        from .imgui_backend import ImguiGlfwBackend

        self.imgui = imgui
        self.app = app
        self.context = imgui.create_context()
        imgui.set_current_context(self.context)
        io = imgui.get_io()
        io.set_ini_filename(None)  # no imgui.ini written into the user's folder
        imgui.style_colors_dark()
        self.impl = ImguiGlfwBackend(imgui, glfw_window)
        self.rects: dict[str, tuple[float, float, float, float]] = {}
        self.load_path = ""
        self.want_mouse = False
        self.want_keyboard = False
        self.text_field_has_keyboard = False
        self.item_active = False
        self.claims_everywhere = False
        self._refused: str | None = None  # the control whose value was refused in this interaction
        self._focus_save_as = False
        self.status = StatusView()
        self._built = False
        self._asked_width: float | None = None  # the width the panel was last set to
        self._open_lights: set[int] = set()  # light sections to open on the next frame
        from .plots import Plots

        self.plots = Plots(imgui)  # the Display and Plots sections (viewer/app/ui/plots.py)
        self.editor = None  # the shader editor pane, made when first opened (editor_pane.py)

    def open_editor(self, path: str | None = None) -> None:
        """Show the shader editor pane (on ``path``, else the first file of the program drawn)."""
        from .editor_pane import EditorPane

        if self.editor is None:
            self.editor = EditorPane(self.imgui)
        if path is not None:
            self.editor.show(path)
        self.editor.open = True

    def wants_press_at(self, x: float, y: float) -> bool:
        """Whether a press at (x, y) is imgui's: want_mouse is for the last frame's cursor, so a
        press just outside the panel and status bar is the view's (unless a widget is held, or
        a popup or centred window is open)."""
        if not self.want_mouse:
            return False
        if self.item_active or self.claims_everywhere:
            return True
        boxes = [self.rects[k] for k in ("panel", "status") if k in self.rects]
        pad = WINDOW_HOVER_PADDING
        return any(x0 - pad <= x < x1 + pad and y0 - pad <= y < y1 + pad for x0, y0, x1, y1 in boxes)

    @property
    def input_pending(self) -> bool:
        """imgui still holds input it has not applied (it trickles bursts one event a frame):
        the loop keeps drawing until this is False, so no key of a burst is applied late."""
        return len(self.context.input_events_queue) > 0 or self.impl.input_held

    def open_light(self, index: int) -> None:
        self._open_lights.add(index)

    def focus_save_as(self) -> None:
        """Put the keyboard in the "save as" field on the next frame."""
        self._focus_save_as = True

    # -- input (forwarded by the App) ------------------------------------------------

    def _io(self):
        self.imgui.set_current_context(self.context)
        return self.imgui.get_io()

    def mouse_pos(self, x: float, y: float) -> None:
        self._io().add_mouse_pos_event(float(x), float(y))

    def mouse_button(self, button: int, down: bool) -> None:
        if 0 <= button < 5:
            self._io().add_mouse_button_event(button, down)

    def scroll(self, dx: float, dy: float) -> None:
        self._io().add_mouse_wheel_event(float(dx), float(dy))

    def key(self, key: int, scancode: int, action: int, mods: int) -> None:
        self._io()
        self.impl.keyboard_callback(None, key, scancode, action, mods)

    def char(self, codepoint: int) -> None:
        if 0 < codepoint < 0x10000:
            self._io().add_input_character(codepoint)

    def focus(self, focused: bool) -> None:
        self._io().add_focus_event(bool(focused))

    # -- drawing -------------------------------------------------------------------------

    def _track(self, key: str) -> None:
        lo, hi = self.imgui.get_item_rect_min(), self.imgui.get_item_rect_max()
        self.rects[key] = (lo.x, lo.y, hi.x, hi.y)

    def build(self, status: StatusView | None = None, visible: bool = True) -> None:
        """Start an imgui frame and lay out the panel and the status bar (applies what the
        user changed)."""
        imgui = self.imgui
        self._io()
        self.impl.process_inputs()
        imgui.new_frame()
        self._built = True
        self.rects = {}
        if status is not None:
            self.status = status
        if visible:
            self._panel()
            hud.status_bar(self.imgui, self.status, self.app.area.window_size, self.rects)
        hud.labels(self.imgui, self.app.area.layout.view_window_rect, self.app.labels())
        if self.app.options.error_view and self.status.error_stats is not None:
            workbench_ui.heat_legend(self, self.app.area.layout.view_window_rect)
        if self.app.options.help:
            hud.help_window(self.imgui, self.app.area.window_size, self.app.options)
        if self.editor is not None and self.editor.open:
            self.editor.draw(self, self.app)
        workbench_ui.quit_question(self)
        io = imgui.get_io()
        self.want_mouse = bool(io.want_capture_mouse)
        editing = self.editor is not None and self.editor.open and self.editor.focused
        self.want_keyboard = bool(io.want_text_input) or editing
        self.text_field_has_keyboard = bool(io.want_text_input) and not editing  # the editor's Ctrl+S is its own
        self.item_active = bool(imgui.is_any_item_active())  # a widget held: the edit is not finished
        # a popup (an open combo) or a centred window takes any press; else only the panel's and status bar's
        self.claims_everywhere = bool(
            imgui.is_popup_open("", imgui.PopupFlags_.any_popup_id)
            or self.app.options.help
            or getattr(self.app, "quit_pending", False)
        )
        if not self.item_active:
            self._refused = None  # the interaction that was refused is over

    def render(self) -> None:
        if not self._built:
            return
        self._io()
        self.imgui.render()
        self.impl.render(self.imgui.get_draw_data())
        self._built = False

    def shutdown(self) -> None:
        self._io()
        if self._built:
            self.imgui.end_frame()
            self._built = False
        self.impl.shutdown()
        self.plots.release()
        self.imgui.destroy_context(self.context)

    # -- the panel -------------------------------------------------------------------------

    def _panel(self) -> None:
        imgui, app = self.imgui, self.app
        ww, wh = app.area.window_size
        height = max(wh - STATUS_HEIGHT, 1)
        width = app.area.panel_width
        upper = panel_width_within(1e9, ww)
        imgui.set_next_window_pos((0, 0), imgui.Cond_.always)
        imgui.set_next_window_size_constraints((PANEL_MIN_WIDTH, height), (upper, height))
        if self._asked_width is None or abs(width - self._asked_width) > 0.5:
            imgui.set_next_window_size((width, height), imgui.Cond_.always)
            self._asked_width = width
        imgui.set_next_window_bg_alpha(0.92)
        flags = imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_collapse | imgui.WindowFlags_.horizontal_scrollbar
        imgui.begin("Phong viewer  (H: help, Tab: hide)###panel", None, flags)
        dragged = imgui.get_window_width()
        if abs(dragged - self._asked_width) > 0.5:  # the user dragged the panel's edge: kept as a share
            self._asked_width = panel_width_within(dragged, ww)
            app.options.panel_share = self._asked_width / ww
            app.clock.wake()
        lo, hi = imgui.get_window_pos(), imgui.get_window_size()
        self.rects["panel"] = (lo.x, lo.y, lo.x + hi.x, lo.y + hi.y)
        imgui.push_item_width(-LABEL_WIDTH)  # every label whole, in the narrowest panel too (PANEL_MIN_WIDTH)
        self._shader_status()
        if imgui.collapsing_header("Scene file", imgui.TreeNodeFlags_.default_open):
            workbench_ui.scene_section(self)
        if imgui.collapsing_header("View", imgui.TreeNodeFlags_.default_open):
            self._view()
        if imgui.collapsing_header("Display", imgui.TreeNodeFlags_.default_open):
            self.plots.draw_display(self, app)
        if imgui.collapsing_header("Plots", imgui.TreeNodeFlags_.default_open if app.options.plots else 0):
            self.plots.draw_plots(self, app)
        camera_open = imgui.collapsing_header("Camera")
        self._track("header:camera")
        if camera_open:
            workbench_ui.camera_section(self)
        if imgui.collapsing_header("Shading", imgui.TreeNodeFlags_.default_open):
            for control in app.controls:
                if control.group == "Shading" and T.control_applies(control, app.scene):
                    self._control(control)
        uniform_panel.section(self)  # the user uniforms of a custom shader (viewer/app/ui/uniform_panel.py)
        for i, obj in enumerate(app.scene.objects):
            if imgui.collapsing_header(
                f"Object {i + 1}: {mesh_label(obj)}###object{i}", imgui.TreeNodeFlags_.default_open if i == 0 else 0
            ):
                self._program_line(f"objects[{i}]")  # the object's own variant (issue 30)
                for control in app.controls:
                    if control.key.startswith(f"objects[{i}]."):
                        self._control(control)
        if imgui.collapsing_header("Lights", imgui.TreeNodeFlags_.default_open):
            self._lights()
        if app.picking.report is not None and imgui.collapsing_header(
            "Vectors at the picked point", imgui.TreeNodeFlags_.default_open
        ):
            inspect_panel.vectors_section(self)
        error_title = "Your shader vs the reference" if self.status.custom_shader else "Error vs reference"
        if app.options.error_view and imgui.collapsing_header(
            error_title + "###errorview", imgui.TreeNodeFlags_.default_open
        ):
            inspect_panel.error_view_section(self)
        if imgui.collapsing_header("Files and screenshots", imgui.TreeNodeFlags_.default_open):
            workbench_ui.files_section(self)
        if self.status.messages:
            imgui.separator()
            for message in self.status.messages[-5:]:
                imgui.push_style_color(imgui.Col_.text, ERROR_RED if message.level == "error" else DIM)
                imgui.text_wrapped(message.text)
                imgui.pop_style_color()
        imgui.pop_item_width()
        imgui.end()

    def _shader_status(self) -> None:
        imgui, status = self.imgui, self.status
        if status.shader_errors:
            imgui.text_colored(ERROR_RED, "Shader errors (the last good program keeps drawing):")
            for line in status.shader_errors[:12]:
                imgui.text_wrapped(line)
        else:
            imgui.text_colored(
                OK_GREEN if status.reload_line.startswith("shaders reloaded") else DIM, status.reload_line
            )

    def _view(self) -> None:
        imgui, app, o = self.imgui, self.app, self.app.options
        if imgui.button("Reset view (R)"):
            app.orbit.reset()
        self._track("button:reset")
        imgui.same_line()
        if imgui.button("Fit (F)"):
            app.fit_view()
        self._track("button:fit")
        imgui.same_line()
        if imgui.button("Help (H)"):
            o.help = not o.help
        for attribute, label in (
            ("split", "split view Phong | Blinn (V)"),
            ("vectors", "vector overlay (N)"),
            ("error_view", "error vs reference (E)"),
            ("markers", "light markers (M)"),
            ("continuous", "continuous redraw (C)"),
        ):
            changed, value = imgui.checkbox(label, getattr(o, attribute))
            self._track(f"view.{attribute}")
            if changed:
                setattr(o, attribute, value)
        if o.split:
            changed, value = imgui.slider_float("divider", o.divider, 0.0, 1.0)
            if changed:
                o.divider = value
        changed, value = imgui.slider_float(
            "orbit speed", o.orbit_speed, 0.1, 4.0, "%.2f", imgui.SliderFlags_.logarithmic
        )
        self._track("view.orbit_speed")
        if changed:
            o.orbit_speed = value

    def _control(self, control: S.Control) -> None:
        imgui, app = self.imgui, self.app
        imgui.push_id(control.key)
        if control.section:  # a part's heading: wrapped, as its note on maps can be long
            imgui.push_style_color(imgui.Col_.text, DIM)
            imgui.push_text_wrap_pos(imgui.get_window_width() - 24)  # inside the scroll bar
            imgui.text_wrapped(control.section)
            imgui.pop_text_wrap_pos()
            imgui.pop_style_color()
            self._program_line(control.key.rpartition(".")[0])  # a part's own variant
        value = control.get()
        changed, new = False, value
        if control.kind == "choice":
            imgui.text(control.label)
            for option, label in zip(control.options, control.option_labels or control.options):
                imgui.same_line()
                if imgui.radio_button(label, value == option):
                    changed, new = value != option, option
                self._track(f"{control.key}={option}")
        elif control.kind == "bool":
            changed, new = imgui.checkbox(control.label, bool(value))
            self._track(control.key)
        elif control.kind == "color":
            mono = control.key in app.options.monochrome
            toggled, mono_now = imgui.checkbox("mono", mono)
            self._track(control.key + ":mono")
            if toggled:
                (app.options.monochrome.add if mono_now else app.options.monochrome.discard)(control.key)
                if mono_now:
                    grey = shortest(float(np.mean(value)))
                    changed, new = True, (grey, grey, grey)
            imgui.same_line()
            if mono_now:
                shown = value[0] if value[0] == value[1] == value[2] else float(np.mean(value))
                c, grey = imgui.slider_float(control.label, float(shown), 0.0, 1.0)
                if c:
                    grey = as_set(grey, shown)
                    changed, new = True, (grey, grey, grey)
            else:
                flags = imgui.ColorEditFlags_.float | imgui.ColorEditFlags_.hdr
                if imgui.calc_item_width() < 150:  # too narrow for three fields: the swatch opens a picker
                    flags |= imgui.ColorEditFlags_.no_inputs
                c, rgb = imgui.color_edit3(control.label, list(value), flags)
                if c:  # a negative component is the setter's to refuse, with its message
                    changed, new = True, as_set(list(rgb), value)
            self._track(control.key)
        elif control.kind == "float":
            if control.logarithmic:
                flags = imgui.SliderFlags_.logarithmic | imgui.SliderFlags_.no_round_to_format
                changed, new = imgui.slider_float(
                    control.label, float(value), control.minimum, control.maximum, "%.2f", flags
                )
            else:
                changed, new = imgui.drag_float(
                    control.label, float(value), control.speed, control.minimum, control.maximum, "%.3f"
                )
            new = as_set(new, value)
            self._track(control.key)
        elif control.kind == "vec3":
            changed, v = imgui.drag_float3(control.label, list(value), control.speed, control.minimum, 0.0, "%.3f")
            new = as_set(list(v), value)
            self._track(control.key)
        if changed and new == value and control.kind in ("color", "float", "vec3"):
            changed = False  # the widget's float32 of the same value: nothing was set
        if changed:
            # a drag past a limit is refused at every step: the message once per interaction
            if not app.controls.set(control.key, new, report=self._refused != control.key):
                self._refused = control.key
            else:
                self._refused = None
        imgui.pop_id()

    def _program_line(self, key: str) -> None:
        """The variant drawing object or part ``key`` (StatusView.object_programs), dim, if known."""
        imgui, label = self.imgui, self.status.object_programs.get(key)
        if label is not None:
            style = imgui.get_style()
            # the panel scrolls sideways, so text_wrapped alone wraps past its visible edge
            imgui.push_text_wrap_pos(imgui.get_window_width() - style.scrollbar_size - style.window_padding.x)
            imgui.push_style_color(imgui.Col_.text, DIM)
            imgui.text_wrapped(f"program: {label}")
            imgui.pop_style_color()
            imgui.pop_text_wrap_pos()
            self._track(f"program:{key}")

    def _lights(self) -> None:
        imgui, app = self.imgui, self.app
        if imgui.button("+ point light"):
            app.add_light("point")
        self._track("button:add_point")
        imgui.same_line()
        if imgui.button("+ directional light"):
            app.add_light("directional")
        self._track("button:add_directional")
        remove = None
        for j, light in enumerate(app.scene.lights):
            state = "on" if light.enabled else "off"
            if j in self._open_lights:
                imgui.set_next_item_open(True)
                self._open_lights.discard(j)
            if imgui.tree_node_ex(
                f"Light {j + 1}: {light.type}, {state}###light{j}", imgui.TreeNodeFlags_.default_open if j < 2 else 0
            ):
                for control in app.controls:
                    if control.key.startswith(f"lights[{j}].") and T.control_applies(control, app.scene):
                        self._control(control)
                imgui.push_id(f"remove{j}")
                if imgui.button("remove this light"):
                    remove = j
                self._track(f"button:remove_light{j}")
                imgui.pop_id()
                imgui.tree_pop()
        if remove is not None:
            app.remove_light(remove)
