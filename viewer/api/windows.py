"""``viewer.show``: the interactive window, blocking or not.

``show(x)`` opens the window in this process and returns None when it closes.
``show(x, block=False)`` starts the window in a child process (viewer/app/remote.py says
why) and returns a :class:`ShowHandle` as soon as the window is up:

    h = viewer.show(scene, block=False)
    scene.objects[0].material.kd = [0.2, 0.4, 0.9]
    h.update(scene)              # the window shows the scene as it is now
    img = h.screenshot("shot.png")   # the view as drawn (float32 (H, W, 4)); the PNG as the window shows it
    h.close()                    # or h.wait(): until the user closes the window
"""

from __future__ import annotations

import atexit
import os
import subprocess
import sys
import threading
import weakref

from ..errors import ViewerError

CLOSE_TIMEOUT_S = 30.0  # for the window's process to end once its pipe is closed

_open_handles: weakref.WeakSet[ShowHandle] = weakref.WeakSet()


def show(x=None, shader_dir: str | None = None, size=None, block: bool = True):
    """Open the interactive viewer on ``x`` (anything :func:`viewer.render` accepts; None: the
    default scene). ``block``: return None when the window closes; ``block=False``: return a
    :class:`ShowHandle` at once. Needs a display; raises ViewerError without one."""
    from ..app import require_display

    require_display()
    if block:
        from ..app import run_viewer

        run_viewer(x, shader_dir=shader_dir, size=size)
        return None
    return ShowHandle(x, shader_dir=shader_dir, size=size)


def _sent(x):
    """What the child gets for ``x``: a path as a path (the window loads, watches and saves
    it), anything else as the validated Scene with its meshes."""
    if x is None or (isinstance(x, (str, os.PathLike)) and not os.fspath(x).startswith("builtin:")):
        return None if x is None else os.path.abspath(os.fspath(x))
    from ..inputs import as_scene

    return _wire_copy(as_scene(x))


def _wire_copy(scene):
    """``scene`` as it goes down the pipe (a copy: later edits wait for the next update),
    less what a pickle cannot carry: an in-memory mesh's rebuild closure (the window's
    smooth toggle then rebuilds it from the geometry it has, as for a saved mesh)."""
    scene = scene.copy()
    for obj in scene.objects:
        obj.rebuild = None
    return scene


class ShowHandle:
    """A viewer window in a child process, driven from this one (see :func:`show`)."""

    def __init__(self, x=None, shader_dir: str | None = None, size=None):
        from ..app.remote import receive, send

        self._send, self._receive = send, receive
        self._lock = threading.Lock()
        self.closed = False
        source = _sent(x)
        package_root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        env = dict(
            os.environ,
            PYTHONPATH=os.pathsep.join(
                [package_root] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
            ),
        )
        self.process = subprocess.Popen(
            [sys.executable, "-m", "viewer.app.remote"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env
        )
        _open_handles.add(self)
        try:
            send(
                self.process.stdin,
                "hello",
                {"source": source, "size": size, "shader_dir": os.path.abspath(shader_dir) if shader_dir else None},
            )
        except OSError:
            pass  # the child already ended: its reply (or its end) says why
        reply = self._next()
        if reply[0] != "ready":
            self._finish()
            raise ViewerError(reply[1] if reply[0] == "error" else "the viewer's window did not open")

    def _next(self):
        """The child's next message; ("closed", None) at the end of its output."""
        message = self._receive(self.process.stdout)
        if message is None or message[0] == "closed":
            self.closed = True
            return ("closed", None)
        return message

    def _call(self, kind: str, payload=None):
        with self._lock:
            if self.closed:
                raise ViewerError("the viewer's window is closed")
            try:
                self._send(self.process.stdin, kind, payload)
            except OSError:
                self.closed = True
                raise ViewerError("the viewer's window is closed") from None
            reply = self._next()
        if reply[0] == "closed":
            self._finish()
            raise ViewerError("the viewer's window is closed")
        if reply[0] == "error":
            raise ViewerError(reply[1])
        return reply[1]

    def update(self, x) -> None:
        """Show ``x`` (a Scene as it is now, or anything :func:`show` takes) in the window. The
        user's view is kept while the scene's camera is the one it had; a new camera is shown."""
        self._call("update", _sent(x) if not isinstance(x, (str, os.PathLike)) else _loaded(x))

    def screenshot(self, path=None):
        """The view as drawn now: float32 (H, W, 4) (linear L_e, alpha = coverage, row 0 on
        top), written to ``path`` too if given (.png as the window shows it, .exr or .npy floats)."""
        return self._call("screenshot", os.path.abspath(os.fspath(path)) if path is not None else None)

    def wait(self) -> None:
        """Return when the window has closed (the user closed it, or :meth:`close`)."""
        with self._lock:
            while not self.closed:
                self._next()
        self._finish()

    def close(self) -> None:
        """Close the window and end its process (nothing to do if it is closed already)."""
        with self._lock:
            if not self.closed:
                try:
                    self._send(self.process.stdin, "close")
                except OSError:
                    self.closed = True
                while not self.closed:
                    self._next()
        self._finish()

    def _finish(self) -> None:
        self.closed = True
        _open_handles.discard(self)
        for stream in (self.process.stdin, self.process.stdout):
            try:
                stream.close()
            except OSError:
                pass
        try:
            self.process.wait(CLOSE_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait(CLOSE_TIMEOUT_S)

    @property
    def returncode(self) -> int | None:
        """The window process's exit status once it has ended (0: closed cleanly)."""
        return self.process.poll()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _loaded(path):
    from ..inputs import as_scene

    return _wire_copy(as_scene(os.fspath(path)))


@atexit.register
def _close_all() -> None:
    """Windows still open when the script ends close with it (h.wait() keeps one up)."""
    for handle in list(_open_handles):
        try:
            handle.close()
        except Exception:
            pass
