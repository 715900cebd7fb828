"""Background events for the frame loop: one queue that any thread posts to.

Reload results, finished scene or mesh loads and finished error-view references are
posted here; posting wakes the loop at once (``wake``: glfw's ``post_empty_event``, which
is safe from any thread), and the loop drains the queue and draws the frame. So nothing
that happens in the background waits for the next mouse move.
"""

from __future__ import annotations

import queue
import time
from dataclasses import dataclass, field


@dataclass
class Event:
    kind: str  # "reload" | "load" | "error-view" | "message"
    payload: object = None
    at: float = field(default_factory=time.perf_counter)


class EventQueue:
    def __init__(self, wake=None):
        self._queue: queue.SimpleQueue[Event] = queue.SimpleQueue()
        self.wake = wake or (lambda: None)

    def post(self, kind: str, payload=None) -> None:
        """Queue an event (any thread) and wake the loop."""
        self._queue.put(Event(kind, payload))
        try:
            self.wake()
        except Exception:  # a window already closed: the loop is ending anyway
            pass

    def drain(self) -> list[Event]:
        """Every event posted so far, oldest first (the frame loop's thread)."""
        out = []
        while True:
            try:
                out.append(self._queue.get_nowait())
            except queue.Empty:
                return out
