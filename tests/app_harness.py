"""Support for the desktop viewer's tests: a private Xvfb, a real glfw window, an App on it,
and a count of the live GL objects.

The private Xvfb is viewer/app/xvfb.py's (viewer/bench/reload.py uses it too).
"""

from __future__ import annotations

import collections
import contextlib
import os
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from viewer.app.xvfb import private_display  # noqa: F401  (the tests import it from here)


class Session:
    """A window (kept for a whole test module) and the App currently on it."""

    def __init__(self, display: str, size=(320, 240)):
        from viewer.app.window import GlfwWindow

        self.display = display
        self.window = GlfwWindow(size, visible=True, position=(0, 0))
        self.app = None

    def open(self, scene, scene_path=None, shader_dir=None, log=None, panel=True, frames=2, policy=None):
        """A fresh App on the window (the previous one is released first), under ``policy``
        (a RenderPolicy; None: the one chosen from the GL renderer)."""
        from viewer.app.app import App

        self.close_app()
        self.app = App(
            self.window, scene, scene_path=scene_path, shader_dir=shader_dir, log=log, with_panel=panel, policy=policy
        )
        self.window.attach(self.app)
        self.pump(frames)
        return self.app

    def pump(self, frames: int = 1) -> None:
        for _ in range(frames):
            self.window.poll_events()
            self.app.frame()

    def click(self, x: float, y: float, button: int = 0, mods: int = 0) -> None:
        """Move there, press, release, with a frame after each (as imgui needs)."""
        app = self.app
        app.input.on_cursor_pos(x, y)
        self.pump()
        app.input.on_mouse_button(button, 1, mods)
        self.pump()
        app.input.on_mouse_button(button, 0, mods)
        self.pump()

    def drag(self, start, end, button: int = 0, mods: int = 0, steps: int = 4) -> None:
        app = self.app
        app.input.on_cursor_pos(*start)
        self.pump()
        app.input.on_mouse_button(button, 1, mods)
        for k in range(1, steps + 1):
            t = k / steps
            app.input.on_cursor_pos(start[0] + t * (end[0] - start[0]), start[1] + t * (end[1] - start[1]))
        self.pump()
        app.input.on_mouse_button(button, 0, mods)
        self.pump()

    def run_loop(self, until=None, timeout: float = 20.0, stop_when_idle: bool = False) -> list:
        """Run the app's own event loop (App.run) with no input from the test, until
        ``until()`` holds after a frame, or the loop goes idle (``stop_when_idle``: it waits
        for events with nothing to draw), or ``timeout``. Returns [(perf_counter, StatusView)]
        of every frame drawn."""
        app, window = self.app, self.window
        frames, deadline = [], time.perf_counter() + timeout
        draw, wait = app.frame, window.wait_events

        def frame():
            drawn = draw()
            status = app.panel.status if app.panel is not None else None
            frames.append((time.perf_counter(), status))
            if (until is not None and until()) or time.perf_counter() > deadline:
                app.quit_requested = True
            return drawn

        def wait_events(seconds):
            if time.perf_counter() > deadline:
                app.quit_requested = True
            elif stop_when_idle:
                window.poll_events()  # what X has queued is input, not idleness
                if not (app.needs_frame() or app.poll()):
                    app.quit_requested = True
            else:
                wait(seconds)

        app.frame, window.wait_events = frame, wait_events
        try:
            app.quit_requested = False
            app.run()
        finally:
            del app.frame
            del window.wait_events
            app.quit_requested = False
        return frames

    def settle_input(self) -> None:
        """Frames until imgui has taken every queued event (it applies one a frame), and one more."""
        for _ in range(50):
            self.pump()
            if not self.app.panel.input_pending:
                break
        self.pump()

    def wait_for_error_view(self, timeout: float = 60.0) -> bool:
        """App.wait_for_error_view, with the reference waited for without drawing meanwhile:
        llvmpipe draws each frame on the CPU (~0.1 s at 1280x800 on 2 shared cores), so frames
        drawn while the reference thread runs only slow it down; the viewer's own loop draws
        nothing then either (it waits for the job's event). Then the frames that show it."""
        app, deadline = self.app, time.perf_counter() + timeout
        for _ in range(3):  # the frame that starts the job (the view settled)
            if app.errors.job is not None or app.errors.shows(app.signature):
                break
            self.pump()
        if app.errors.job is not None:
            app.errors.job.wait(max(0.0, deadline - time.perf_counter()))
        return app.wait_for_error_view(timeout=max(0.0, deadline - time.perf_counter()))

    def widget_rect(self, key: str) -> tuple:
        """The rectangle of panel widget ``key`` (see Panel.rects), the panel scrolled with the
        wheel over it until the widget is wholly inside, as a user would scroll to it."""
        for _ in range(40):
            rects = self.app.panel.rects
            assert key in rects, f"widget {key!r} not in the panel; visible: {sorted(rects)[:40]}"
            x0, y0, x1, y1 = rects[key]
            top, bottom = rects["panel"][1] + 20, rects["status"][1] - 4 if "status" in rects else rects["panel"][3] - 4
            if y0 >= top and y1 <= bottom:
                return rects[key]
            self.app.input.on_cursor_pos(rects["panel"][0] + 20, (rects["panel"][1] + rects["panel"][3]) / 2)
            self.app.input.on_scroll(0.0, -1.0 if y1 > bottom else 1.0)
            self.pump(2)
        raise AssertionError(f"cannot scroll {key!r} into view")

    def click_widget(self, key: str) -> None:
        """Click the centre of the panel widget ``key``, scrolled into view first."""
        x0, y0, x1, y1 = self.widget_rect(key)
        self.click((x0 + x1) / 2, (y0 + y1) / 2)

    def screen(self) -> np.ndarray:
        """The window's back buffer as shown: (H, W, 3) uint8, row 0 = top."""
        ctx = self.app.ctx
        width, height = self.app.area.framebuffer_size
        rb = ctx.renderbuffer((width, height), 4)
        fbo = ctx.framebuffer([rb])
        try:
            ctx.copy_framebuffer(fbo, ctx.screen)  # ctx.screen.read() raises a GL error on Mesa
            pixels = np.frombuffer(fbo.read(components=3), np.uint8).reshape(height, width, 3)
        finally:
            fbo.release()
            rb.release()
        return pixels[::-1]

    def resize(self, size) -> None:
        """A real window resize: waits (bounded) for X to apply it, and for the App's callbacks."""
        size = tuple(size)
        self.window.glfw.set_window_size(self.window.handle, *size)
        for _ in range(400):
            self.window.poll_events()
            if self.window.window_size() == size:
                break
            time.sleep(0.005)
        assert self.window.window_size() == size, f"window did not resize to {size}: {self.window.window_size()}"
        if self.app is not None:
            self.pump(3)
            area = self.app.area
            assert area.window_size == size and area.framebuffer_size == size, (area.window_size, area.framebuffer_size)

    def after_test(self, size=None, close_app: bool = False) -> None:
        """What every window test leaves: no GL error; the App released (``close_app``); the
        window back at ``size`` (None: as the test left it)."""
        if self.app is not None:
            assert self.app.ctx.error == "GL_NO_ERROR"
            if close_app:
                self.close_app()
        if size is not None and self.window.window_size() != tuple(size):
            self.resize(size)

    def close_app(self) -> None:
        if self.app is not None:
            self.app.release()
            self.app = None

    def close(self) -> None:
        self.close_app()
        self.window.close()


@contextlib.contextmanager
def session(size=(320, 240)):
    with private_display() as display:
        s = Session(display, size)
        try:
            yield s
        finally:
            s.close()


def window_fixtures(size, name: str = "bench", close_app: bool = False, restore_size: bool = False):
    """The two fixtures a real-window module needs (each module wrote them out): ``name``, one
    Session (a private Xvfb and a glfw window of ``size``) kept for the whole module, and an
    autouse one that after each test calls Session.after_test. In the module:
    ``bench, _bench_checks = window_fixtures(WINDOW)``."""

    @pytest.fixture(scope="module", name=name)
    def window_session():
        with session(size) as s:
            yield s

    @pytest.fixture(autouse=True, name=f"_{name}_checks")
    def window_checks(request):
        s = request.getfixturevalue(name)
        yield
        s.after_test(size if restore_size else None, close_app=close_app)

    return window_session, window_checks


class StageGate:
    """Makes a LoadJob's reading thread wait, at each stage it reports, until the window has
    drawn ``frames`` frames showing that stage (the test calls :meth:`drawn` after each
    frame): a window that waited for the load would stop the load itself, with no timing
    involved. ``frames_in`` counts the frames drawn in each stage (None: no load)."""

    def __init__(self, monkeypatch, frames: int):
        from viewer.app.document.loading import LoadJob

        self.frames_in = collections.Counter()
        self._seen = threading.Condition()
        report = LoadJob._progress

        def progress(job, stage, fraction):
            report(job, stage, fraction)
            with self._seen:
                self._seen.wait_for(lambda: self.frames_in[stage] >= frames, timeout=60)

        monkeypatch.setattr(LoadJob, "_progress", progress)

    def drawn(self, stage) -> None:
        with self._seen:
            self.frames_in[stage] += 1
            self._seen.notify_all()


@contextlib.contextmanager
def viewer_process(args, cwd):
    """``python -m viewer ARGS`` as a user starts it, in a private Xvfb: yields (env, process)
    once its window is mapped (xdotool finds it); the process is killed if still running after."""
    with private_display() as display:
        env = dict(os.environ, DISPLAY=display)
        process = subprocess.Popen(
            [sys.executable, "-m", "viewer", *args],
            env=env,
            cwd=cwd,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        try:
            found = subprocess.run(
                ["xdotool", "search", "--sync", "--onlyvisible", "--name", "Phong viewer"],
                env=env,
                capture_output=True,
                text=True,
                timeout=60,
            )
            assert found.returncode == 0, found.stderr
            yield env, process
        finally:
            if process.poll() is None:
                process.kill()
                process.wait()


def render_cli(path, size, tmp_path) -> np.ndarray:
    """The float frame ``python -m viewer render PATH --size WxH`` writes (--npy), run from the
    repository: what the window's screenshots are compared with, bit for bit."""
    out = tmp_path / "cli.npy"
    r = subprocess.run(
        [sys.executable, "-m", "viewer", "render", str(path), "-o", str(tmp_path / "cli.png"), "--npy", str(out)]
        + ["--size", f"{size[0]}x{size[1]}"],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
    )
    assert r.returncode == 0, r.stderr
    return np.load(out)


def xdotool(env, *args) -> None:
    subprocess.run(["xdotool", *args], env=env, check=True, timeout=20)


def live_gl_objects() -> dict[str, int]:
    """Live objects of each kind in the current context, asked of GL itself (glIs* over
    every name up to a freshly generated one; Mesa hands out names in increasing order)."""
    import OpenGL.GL as gl

    def bound(gen, delete):
        name = int(np.ravel(gen())[0])
        delete(name)
        return name + 64

    kinds = {
        "program": (gl.glIsProgram, bound(gl.glCreateProgram, gl.glDeleteProgram)),
        "shader": (gl.glIsShader, bound(gl.glCreateProgram, gl.glDeleteProgram)),  # same namespace
        "buffer": (gl.glIsBuffer, bound(lambda: gl.glGenBuffers(1), lambda n: gl.glDeleteBuffers(1, [n]))),
        "vertex array": (
            gl.glIsVertexArray,
            bound(lambda: gl.glGenVertexArrays(1), lambda n: gl.glDeleteVertexArrays(1, [n])),
        ),
        "texture": (gl.glIsTexture, bound(lambda: gl.glGenTextures(1), lambda n: gl.glDeleteTextures([n]))),
        "framebuffer": (
            gl.glIsFramebuffer,
            bound(lambda: gl.glGenFramebuffers(1), lambda n: gl.glDeleteFramebuffers(1, [n])),
        ),
        "renderbuffer": (
            gl.glIsRenderbuffer,
            bound(lambda: gl.glGenRenderbuffers(1), lambda n: gl.glDeleteRenderbuffers(1, [n])),
        ),
        "query": (gl.glIsQuery, bound(lambda: gl.glGenQueries(1), lambda n: gl.glDeleteQueries(1, [n]))),
    }
    return {kind: sum(1 for name in range(1, limit) if is_kind(name)) for kind, (is_kind, limit) in kinds.items()}


def rss_bytes() -> int:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
