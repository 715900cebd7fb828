"""The window of ``viewer.show(x, block=False)``: a child process running the ordinary
viewer (viewer/app/window.py's ``run``), driven by its parent over a pipe.

Why a process and not a thread: GLFW must run on the main thread on macOS (Cocoa's rule),
and a script or IPython owns its main thread, so a window on a background thread of the
user's process works on Linux only. A child process has a main thread of its own on every
OS, cannot be stalled by the user's code (nor stall it), and a crash in it leaves the
user's session alive. See docs/python.md.

The wire (stdin: commands, a duplicate of stdout: replies; the child's own prints go to
stderr): each message is an 8-byte big-endian length and a pickle of ``(kind, payload)``.
Both ends are this package, on one machine, over a private pipe. Commands: ``update``
(a Scene), ``screenshot`` (a path or None), ``close``. Replies: ``ready`` once the window
is up, ``ok`` (payload: the result), ``error`` (a one-line message), ``closed`` when the
window has closed (by ``close`` or by the user).
"""

from __future__ import annotations

import os
import pickle
import queue
import struct
import sys
import threading

_LENGTH = struct.Struct(">Q")


def send(stream, kind: str, payload=None) -> None:
    data = pickle.dumps((kind, payload), protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(_LENGTH.pack(len(data)) + data)
    stream.flush()


def _read_exactly(stream, count: int) -> bytes | None:
    chunks, left = [], count
    while left:
        chunk = stream.read(left)
        if not chunk:
            return None
        chunks.append(chunk)
        left -= len(chunk)
    return b"".join(chunks)


def receive(stream):
    """(kind, payload), or None at the end of the stream (buffered or raw: a raw one may
    return fewer bytes per read)."""
    header = _read_exactly(stream, _LENGTH.size)
    if header is None:
        return None
    data = _read_exactly(stream, _LENGTH.unpack(header)[0])
    return None if data is None else pickle.loads(data)


def serve(app, commands: queue.SimpleQueue, replies) -> None:
    """Answer the commands queued so far (the frame loop's thread: it owns the GL context)."""
    from ..errors import ViewerError

    while True:
        try:
            kind, payload = commands.get_nowait()
        except queue.Empty:
            return
        try:
            if kind == "update":
                _update(app, payload)
                send(replies, "ok")
            elif kind == "screenshot":
                send(replies, "ok", _screenshot(app, payload))
            elif kind == "close":
                app.quit_requested = True  # no question about unsaved edits: the script asked
                return
            else:
                send(replies, "error", f"unknown command {kind!r}")
        except ViewerError as exc:
            send(replies, "error", str(exc))


def _settled(app) -> None:
    """Whatever is loading loaded and drawn, so what follows sees the scene shown."""
    if app.loader.job is not None:
        app.loader.wait_for_load()
    app.frame()


def _update(app, scene) -> None:
    """Show ``scene``; the user's view stays where the new scene's camera did not change."""
    _settled(app)
    app.set_scene(scene, scene.path, keep_camera=scene.camera == app.scene.camera)
    app.frame()


def _screenshot(app, path):
    """The view as rendered now (float32 (H, W, 4)); written to ``path`` if given, in the
    format its extension names (PNG as the window shows it: its exposure and tone map)."""
    from ..io.images import image_writer, write_npy

    _settled(app)
    image = app.view_image()
    if path is not None:
        if str(path).lower().endswith(".npy"):
            write_npy(path, image)
        else:
            image_writer(path, app.options.exposure, app.options.tonemap)(image)
    return image


def main() -> int:
    from ..errors import ViewerError
    from . import require_display
    from .window import run

    # Unbuffered: the reading thread may still wait in read() when the process ends, and a
    # buffered reader's lock held then is a fatal error at interpreter shutdown.
    commands_in = os.fdopen(os.dup(0), "rb", buffering=0)
    replies = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # a print anywhere in the viewer must not land on the reply pipe
    hello = receive(commands_in)
    if hello is None:
        return 0
    options = hello[1]
    commands: queue.SimpleQueue = queue.SimpleQueue()

    def attach(app):
        def read():
            while True:
                message = receive(commands_in)
                commands.put(message if message is not None else ("close", None))  # parent gone: close
                app.events.post("remote")
                if message is None:
                    return

        threading.Thread(target=read, name="show-commands", daemon=True).start()
        poll = app.poll

        def poll_and_serve():
            changed = poll()
            if not commands.empty():
                serve(app, commands, replies)
                changed = True
            return changed

        app.poll = poll_and_serve
        send(replies, "ready")

    try:
        require_display()
        run(options["source"], shader_dir=options.get("shader_dir"), size=options.get("size"), attach=attach)
    except ViewerError as exc:
        send(replies, "error", str(exc))
        return 2
    send(replies, "closed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
