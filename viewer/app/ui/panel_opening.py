"""When the App makes its panel (docs/viewer.md, "Start-up"): at once (tests, scripts), or from
the command line after the first frame, which then shows the scene alone; importing
imgui-bundle and making its context takes 0.2-0.4 s. Meanwhile the view is laid out where it
stays beside the panel (:attr:`PanelOpening.expected`).
"""

from __future__ import annotations


class PanelOpening:
    """A part of :class:`~viewer.app.app.App`: the panel, once made, and whether it is due.
    Given the App the :class:`~viewer.app.ui.panel.Panel` shows and its glfw window."""

    def __init__(self, app, window, with_panel: bool, after_first_frame: bool):
        self._app, self._window = app, window
        self.panel = None
        self.due = with_panel and after_first_frame  # to be made after the first frame
        if with_panel and not after_first_frame:
            self.open()

    @property
    def expected(self) -> bool:
        """The panel is there, or will be once made: the view keeps to its side of it."""
        return self.panel is not None or self.due

    def open(self) -> None:
        from .panel import Panel  # imgui-bundle: imported only when a panel is made

        self.panel = Panel(self._app, self._window.handle)
        self.due = False

    def open_if_due(self) -> bool:
        """After the first frame: the panel deferred until then. True if it was made."""
        if not self.due:
            return False
        self.open()
        return True

    def shutdown(self) -> None:
        if self.panel is not None:
            self.panel.shutdown()
            self.panel = None
