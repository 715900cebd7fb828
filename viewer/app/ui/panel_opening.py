"""When the App makes its panel (docs/viewer.md, "Start-up"): at once (tests, scripts), or from
the command line after the first frame, which then shows the scene alone; importing
imgui-bundle and making its context takes 0.2-0.4 s. Meanwhile the view is laid out where it
stays beside the panel. The uber shader (the fallback of a broken edit) is compiled after the
first frame too, so the first frame compiles only the program it draws with.
"""

from __future__ import annotations

from ...features import derive_features
from .layout import ui_fits


class PanelOpening:
    """A mixin of :class:`~viewer.app.app.App`."""

    def _init_panel(self, with_panel: bool, after_first_frame: bool) -> None:
        self.panel = None
        self._panel_due = with_panel and after_first_frame
        self._first_frame_done = False
        if with_panel and not after_first_frame:
            self._open_panel()

    def _panel_laid_out(self) -> bool:
        """The panel shown, or to be shown once made: the view keeps to its side of it."""
        return (self.panel is not None or self._panel_due) and self.options.panel and ui_fits(self.window_size)

    def _open_panel(self) -> None:
        from .panel import Panel

        self.panel = Panel(self, self.window.handle)
        self._panel_due = False
        self._dirty = True

    def after_frame(self) -> None:
        """Called at the end of every frame: the first one's is followed by the deferred work."""
        if self._first_frame_done:
            return
        self._first_frame_done = True
        self.reloader.warm_fallback(derive_features(self.scene, uber=True))
        if self._panel_due:
            self._open_panel()
