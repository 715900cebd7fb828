"""A plain-text progress bar on stderr: redrawn in place on a terminal; elsewhere (a log, a
pipe) one line a step, or with ``summary=True`` one line at the end (sweep, turntable)."""

from __future__ import annotations

import sys
import time


class Progress:
    """``with Progress(total, "accuracy") as bar: bar.step("what was just done")``."""

    WIDTH = 30

    def __init__(self, total: int, title: str, stream=None, summary: bool = False):
        self.total, self.title = max(1, total), title
        self.summary = summary  # off a terminal: no line a step, one "TITLE: N steps in S s" at the end
        self.stream = stream or sys.stderr
        self.done = 0
        self.start = time.perf_counter()
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def __enter__(self):
        return self

    def __exit__(self, exc_type, *exc):
        if self.tty:
            self.stream.write("\n")
        elif self.summary and exc_type is None:
            self.stream.write(f"{self.title}: {self.done}/{self.total} in {time.perf_counter() - self.start:.1f} s\n")
        self.stream.flush()

    def line(self, label: str) -> str:
        elapsed = time.perf_counter() - self.start
        filled = round(self.WIDTH * self.done / self.total)
        eta = elapsed / self.done * (self.total - self.done) if self.done else 0.0
        bar = "#" * filled + "." * (self.WIDTH - filled)
        return f"{self.title} [{bar}] {self.done}/{self.total} {elapsed:5.0f} s, ~{eta:.0f} s left  {label}"

    def step(self, label: str = "") -> None:
        self.done = min(self.total, self.done + 1)
        if self.tty:
            columns = 120
            self.stream.write("\r" + self.line(label)[:columns].ljust(columns))
        elif not self.summary:
            self.stream.write(self.line(label) + "\n")
        else:
            return
        self.stream.flush()
