"""The shader editor pane: ImGuiColorTextEdit (imgui-bundle) on the shader files in use.

Ctrl+S in the pane writes the file (atomically), and nothing else: the file watcher sees
the write and the one reload path compiles it, as for an edit in any other editor. The
compiler's errors are marked at their lines. A shipped file (the folder lacks it) is saved
into the --shader-dir under its name, which then takes its place; without a --shader-dir
the pane is read-only (the shipped shaders are never written).
"""

from __future__ import annotations

import os

from ... import resources
from ...errors import OutputError
from ...io.atomic import atomic_write_text
from .hud import DIM, ERROR_RED

ERROR_MARK = 0xFF3030E0  # ABGR: the line number and the text of a line with an error
PANE_SHARE = 0.55  # of the 3D view's width, at first


class EditorPane:
    def __init__(self, imgui):
        from imgui_bundle import imgui_color_text_edit

        self.imgui = imgui
        Editor = imgui_color_text_edit.TextEditor
        self.editor = Editor()
        self.editor.set_language(Editor.Language.glsl())
        self.editor.set_palette(Editor.get_dark_palette())
        self.editor.set_show_whitespaces_enabled(False)
        self.open = False
        self.path: str | None = None  # the file shown
        self.disk_text = ""  # its text on disk when read or saved
        self.focused = False  # the pane has the keyboard (the App's keys stay out)
        self.marked: list[int] = []  # 1-based lines marked with the compiler's errors
        self._marks_key = None
        self.last_save: str | None = None  # the path of the latest save, or an error

    # -- the file ---------------------------------------------------------------------------

    def show(self, path: str) -> None:
        """Open ``path`` in the pane (its text from disk)."""
        self.path = os.path.abspath(path)
        self._read()
        self.open = True

    def _read(self) -> None:
        try:
            with open(self.path, encoding="utf-8", newline="") as fh:
                self.disk_text = fh.read()
        except OSError as exc:
            self.disk_text = f"// cannot read {self.path}: {exc.strerror or exc}\n"
        self.editor.set_text(self.disk_text)
        self._marks_key = None

    @property
    def text(self) -> str:
        text = self.editor.get_text()
        return text + "\n" if self.disk_text.endswith("\n") and not text.endswith("\n") else text

    @property
    def modified(self) -> bool:
        return self.path is not None and self.text != self.disk_text

    def save_path(self, shader_dir: str | None) -> str | None:
        """Where Ctrl+S writes: the file itself if it is the user's, else a file of that name
        in the user's --shader-dir; None without one (the shipped shaders are read-only)."""
        if self.path is None:
            return None
        shipped = os.path.realpath(resources.shader_dir())
        if os.path.dirname(os.path.realpath(self.path)) != shipped:
            return self.path
        if shader_dir is None or os.path.realpath(shader_dir) == shipped:
            return None
        return os.path.join(shader_dir, os.path.basename(self.path))

    def save(self, shader_dir: str | None) -> str | None:
        """Write the pane's text (Ctrl+S in the pane); the path written, or None."""
        target = self.save_path(shader_dir)
        if target is None:
            self.last_save = "read-only: the shipped shaders (start with --shader-dir DIR to edit)"
            return None
        text = self.text
        try:  # a rename over the file (a failed write leaves the old one), keeping its mode
            atomic_write_text(target, text, "the shader", keep_mode=True)
        except OutputError as exc:  # one line: the path and why
            self.last_save = f"not saved: {exc}"
            return None
        self.path, self.disk_text, self.last_save = os.path.abspath(target), text, target
        return target

    # -- drawing ----------------------------------------------------------------------------

    def draw(self, panel, app) -> None:
        imgui = self.imgui
        files = app.playground.shader_files()
        if self.path is None and files:
            self.show(files[0])
        changed_on_disk = False
        if self.path is not None:
            try:
                with open(self.path, encoding="utf-8", newline="") as fh:
                    on_disk = fh.read()
            except OSError:
                on_disk = self.disk_text
            if on_disk != self.disk_text:
                if self.modified:
                    changed_on_disk = True  # edited here and elsewhere: say so, keep the pane's text
                else:
                    self._read()  # edited elsewhere: show what the file holds now
        x0, y0, x1, y1 = app.area.layout.view_window_rect
        width = (x1 - x0) * PANE_SHARE
        imgui.set_next_window_pos((x1 - width, y0), imgui.Cond_.first_use_ever)
        imgui.set_next_window_size((width, max(y1 - y0, 100)), imgui.Cond_.first_use_ever)
        title = f"Shader editor: {os.path.basename(self.path) if self.path else '(no file)'}"
        visible, still_open = imgui.begin(f"{title}{' *' if self.modified else ''}###editor", True)
        self.open = bool(still_open)
        if not visible:
            self.focused = False
            imgui.end()
            return
        lo, size = imgui.get_window_pos(), imgui.get_window_size()
        panel.rects["editor"] = (lo.x, lo.y, lo.x + size.x, lo.y + size.y)
        if files:
            names = [self._label(f, app) for f in files]
            current = files.index(self.path) if self.path in files else -1
            changed, index = imgui.combo("file", current, names)
            panel._track("editor.file")
            if changed and 0 <= index < len(files) and files[index] != self.path:
                self.show(files[index])
        user_dir = self._user_dir(app)
        target = self.save_path(user_dir)
        self.editor.set_read_only_enabled(target is None)
        if target is None:
            imgui.text_colored(DIM, "read-only: shipped shader (view --shader-dir DIR to edit; shaders --eject DIR)")
        elif target != self.path:
            imgui.text_colored(DIM, f"shipped file: Ctrl+S saves it into {user_dir}")
        else:
            imgui.text_colored(DIM, "Ctrl+S saves; the viewer reloads it")
        if changed_on_disk:
            imgui.text_colored(ERROR_RED, "the file changed on disk since: Ctrl+S here overwrites that edit")
        self._mark_errors(app.reloader.errors)
        for line in self.marked[:3]:
            message = next((m for p, n, m in app.reloader.errors if n == line and self._same(p)), "")
            imgui.text_colored(ERROR_RED, f"line {line}: {message}")
        self.editor.render("##glsl")
        panel._track("editor.text")
        self.focused = imgui.is_window_focused(imgui.FocusedFlags_.root_and_child_windows)
        if self.focused and imgui.is_key_chord_pressed(imgui.Key.mod_ctrl | imgui.Key.s):
            written = self.save(user_dir)
            app.messages.say(f"saved {written}" if written else self.last_save, "info" if written else "error")
        imgui.end()

    def _user_dir(self, app) -> str | None:
        folder = app.renderer.programs.shader_dir
        shipped = os.path.realpath(resources.shader_dir())
        return None if os.path.realpath(folder) == shipped else folder

    def _label(self, path: str, app) -> str:
        own = self._user_dir(app)
        if own is not None and os.path.dirname(os.path.realpath(path)) == os.path.realpath(own):
            return os.path.basename(path)
        return f"{os.path.basename(path)} (shipped)"

    def _same(self, path: str) -> bool:
        return self.path is not None and os.path.realpath(path) == os.path.realpath(self.path)

    def _mark_errors(self, errors) -> None:
        lines = sorted({line for path, line, _ in errors if line > 0 and self._same(path)})
        key = (self.path, tuple(lines), tuple(errors))
        if key == self._marks_key:
            return
        self._marks_key = key
        self.editor.clear_markers()
        for line in lines:
            message = "; ".join(m for p, n, m in errors if n == line and self._same(p))
            self.editor.add_marker(line - 1, ERROR_MARK, ERROR_MARK, message, message)
        if lines and lines != self.marked:
            self.editor.scroll_to_line(lines[0] - 1)
        self.marked = lines
