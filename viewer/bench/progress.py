"""A plain-text progress bar on stderr: redrawn in place on a terminal, one line a step elsewhere."""

from __future__ import annotations

import sys
import time


class Progress:
    """``with Progress(total, "accuracy") as bar: bar.step("what was just done")``."""

    WIDTH = 30

    def __init__(self, total: int, title: str, stream=None):
        self.total, self.title = max(1, total), title
        self.stream = stream or sys.stderr
        self.done = 0
        self.start = time.perf_counter()
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.tty:
            self.stream.write("\n")
        self.stream.flush()

    def line(self, label: str) -> str:
        elapsed = time.perf_counter() - self.start
        filled = round(self.WIDTH * self.done / self.total)
        eta = elapsed / self.done * (self.total - self.done) if self.done else 0.0
        bar = "#" * filled + "." * (self.WIDTH - filled)
        return (f"{self.title} [{bar}] {self.done}/{self.total} {elapsed:5.0f} s, "
                f"~{eta:.0f} s left  {label}")

    def step(self, label: str = "") -> None:
        self.done = min(self.total, self.done + 1)
        if self.tty:
            columns = 120
            self.stream.write("\r" + self.line(label)[:columns].ljust(columns))
        else:
            self.stream.write(self.line(label) + "\n")
        self.stream.flush()
