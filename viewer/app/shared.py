"""The state the App's parts share, explicitly: when frames are drawn (:class:`FrameClock`)
and what the viewer has said (:class:`MessageLog`). The scene and its file are the other
shared piece, :class:`~viewer.app.document.document.Document`. Each part is given the ones it
needs; everything else a part holds is its own (docs/architecture.md, "The App's parts").
"""

from __future__ import annotations

import time
from collections import deque

from .ui.status import Message

REDRAW_AFTER_INPUT_S = 0.25  # imgui animates hover and active states for a moment after input


class FrameClock:
    """Whether a frame is due (``dirty``, the redraw deadline after input) and the frames drawn:
    their count, when each was drawn, and the last one's CPU and GPU time."""

    def __init__(self):
        self.dirty = True  # something changed: draw a frame
        self.last_input = time.perf_counter()
        self.redraw_until = 0.0
        self.frames = 0
        self.frame_times: deque[float] = deque(maxlen=120)  # perf_counter at each drawn frame
        self.last_draw_at = 0.0  # perf_counter after the last frame
        self.cpu_ms: float | None = None
        self.gpu_ms: float | None = None  # the last valid GPU time

    def wake(self, seconds: float = REDRAW_AFTER_INPUT_S) -> None:
        """Input came: frames for ``seconds`` (imgui settles)."""
        self.dirty = True
        self.last_input = time.perf_counter()
        self.redraw_until = max(self.redraw_until, self.last_input + seconds)

    def settling(self, now: float) -> bool:
        return now < self.redraw_until

    def drawn(self, started: float, gpu_ms: float | None) -> None:
        """A frame begun at perf_counter ``started`` was swapped."""
        self.last_draw_at = time.perf_counter()
        self.frames += 1
        self.frame_times.append(self.last_draw_at)
        self.cpu_ms = (self.last_draw_at - started) * 1e3
        self.gpu_ms = gpu_ms  # None until the first draw's time is read


class MessageLog(deque):
    """The status bar's latest messages (newest last); an error is printed to ``log`` too.
    A new message asks for a frame (the bar shows it)."""

    def __init__(self, log, clock: FrameClock, maxlen: int = 12):
        super().__init__(maxlen=maxlen)
        self.log, self._clock = log, clock

    def say(self, text: str, level: str = "info") -> None:
        self.append(Message(time.time(), level, text))
        if level == "error":
            print(f"error: {text}", file=self.log)
        self._clock.dirty = True
