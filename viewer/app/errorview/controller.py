"""The error view's controller: when to start the reference, what to show meanwhile.

The reference starts once the view has been still for ``settle_s`` (a drag would
otherwise restart it every frame); a finished job posts an ``"error-view"`` event, so its
figures and heat map reach the screen without waiting for input.
"""

from __future__ import annotations

import time

from ..gl.view import halves
from .comparison import ErrorJob, heat_colors

ERROR_VIEW_SETTLE_S = 0.25  # the reference waits until the view is still this long


def error_job_for(app, key) -> ErrorJob:
    """The reference job of ``app``'s view at 1/k of its size (k = the panel's error_scale): the
    GPU image and the reference are both drawn with the view's camera at that size
    (ViewCamera.at), so they show one view."""
    scale = max(1, int(app.options.error_scale))
    w, h = app.area.view_size
    camera = app.view_camera.at((max(1, w // scale), max(1, h // scale)))
    gpu = app.render_image(camera)
    columns = [
        (app.features(specular), x, width)
        for specular, x, width in halves(app.scene, app.options, camera.size[0])
        if width > 0
    ]
    return ErrorJob(app.scene, camera, columns, gpu, signature=key, specialise=app.renderer.specialise)


class ErrorViewController:
    """A part of :class:`~viewer.app.app.App` (``app.errors``): the reference job under way and
    the result shown. Given the presenter (it holds the heat map), the event queue (a finished
    job wakes the loop) and ``message(text, level)`` (a reference that failed says why, once)."""

    def __init__(self, presenter, events=None, message=None, settle_s: float = ERROR_VIEW_SETTLE_S):
        self.presenter = presenter
        self.events = events
        self._message = message
        self.settle_s = settle_s
        self.job: ErrorJob | None = None
        self.finished: ErrorJob | None = None  # the job whose result is shown (its images, for tests)
        self.result = None  # (key, ErrorStats or None) shown; key = (signature, scale)
        self.failure: str | None = None  # the last failed job's error message (said once, when it failed)
        self._wanted_since = None

    @property
    def running(self) -> bool:
        return self.job is not None and not self.job.done

    def stats(self):
        return self.result[1] if self.result is not None else None

    def forget(self) -> None:
        self.result = None

    def cancel(self) -> None:
        if self.job is not None:
            self.job.cancel()
            self.job = None
        self._wanted_since = None

    def update(self, enabled: bool, signature, scale: int, start_job) -> None:
        """Called once a frame. ``start_job(key)`` makes the ErrorJob for the current view."""
        if not enabled:
            self.cancel()
            return
        key = (signature, scale)
        if self.result is not None and self.result[0] == key:
            return
        job = self.job
        if job is not None:
            if job.signature != key:
                job.cancel()
                self.job = None
            elif job.done:
                self.job = None
                if job.error:
                    self.failure = f"reference: {job.error}"
                    if self._message is not None:
                        self._message(self.failure, "error")
                    self.result = (key, None)
                elif job.result is not None:
                    self.result = (key, job.result)
                    self.finished = job
                    self.presenter.set_heat(heat_colors(job.result.error))
                return
            else:
                return
        now = time.perf_counter()
        if self._wanted_since is None or self._wanted_since[0] != key:
            self._wanted_since = (key, now)
        if now - self._wanted_since[1] < self.settle_s:
            return  # still moving: start when the view has settled
        self.job = start_job(key)
        if self.job is not None:
            self.job.on_done = self._finished
            self.job.start()

    def _finished(self, job) -> None:
        if self.events is not None:
            self.events.post("error-view", job)

    def settle_deadline(self) -> float | None:
        """When a wanted reference would start (the loop wakes then), or None."""
        if self._wanted_since is None or self.job is not None:
            return None
        return self._wanted_since[1] + self.settle_s

    def wants_frame(self, enabled: bool, now: float) -> bool:
        """A reference runs (its progress shows), or one wanted is due to start (``enabled``: the
        error view is on)."""
        settle = self.settle_deadline() if enabled else None
        return self.running or (settle is not None and now >= settle)

    def heat_texture(self, enabled: bool, signature):
        if not enabled or self.result is None or self.result[1] is None:
            return None
        if self.result[0][0] != signature:
            return None  # stale: the view changed since; show the live picture meanwhile
        return self.presenter.heat

    def shows(self, signature) -> bool:
        return self.result is not None and self.result[0][0] == signature

    def wait_until_shown(self, draw_frame, signature, timeout: float = 60.0) -> bool:
        """Call ``draw_frame()`` until the error view shows the result for ``signature()`` (the
        view drawn last): scripts and tests. False after ``timeout`` seconds."""
        deadline = time.perf_counter() + timeout
        while time.perf_counter() < deadline:
            draw_frame()
            if self.shows(signature()):
                return True
            if self.job is not None:
                self.job.wait(min(0.05, max(0.0, deadline - time.perf_counter())))
        return False
