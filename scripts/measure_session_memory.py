"""Peak memory of an interactive viewer session on a big mesh, for docs/viewer.md: a real
window (1280x800 under a private Xvfb), the default scene, then SCENE opened from the
viewer (reading, normals, upload), the background analyses swapped in, an orbit drag held
until the stand-in is drawn, released, the exact frame again.

    .venv/bin/python scripts/measure_session_memory.py SCENE.toml

Prints one line, MiB: the viewer process's VmHWM at the end; the largest VmRSS sampled
(every 10 ms) in each phase; the stand-in child process's largest private memory
(smaps_rollup, every 50 ms) and the largest sum of the two.
"""

from __future__ import annotations

import os
import sys
import threading
import time

from viewer.app.xvfb import private_display

phase = ["start"]
peaks: dict[str, float] = {}
child_peak = [0.0, 0.0]  # the child's largest private memory; own RSS + child private


def status_mib(key: str) -> float:
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith(key + ":")) / 1024.0


def child_private_mib() -> float:
    """Private memory of this process's children but Xvfb (any thread may have started them)."""
    me, total, kids = os.getpid(), 0.0, []
    for task in os.listdir(f"/proc/{me}/task"):
        try:
            with open(f"/proc/{me}/task/{task}/children") as f:
                kids += f.read().split()
        except OSError:
            pass
    for pid in kids:
        try:
            with open(f"/proc/{pid}/comm") as f:
                if "Xvfb" in f.read():
                    continue
            with open(f"/proc/{pid}/smaps_rollup") as f:
                total += (
                    sum(int(line.split()[1]) for line in f if line.startswith(("Private_Clean:", "Private_Dirty:")))
                    / 1024.0
                )
        except OSError:
            pass
    return total


def sample() -> None:
    count = 0
    while True:
        rss = status_mib("VmRSS")
        peaks[phase[0]] = max(peaks.get(phase[0], 0.0), rss)
        count += 1
        if count % 5 == 0:
            child = child_private_mib()
            child_peak[0] = max(child_peak[0], child)
            child_peak[1] = max(child_peak[1], rss + child)
        time.sleep(0.01)


def run_until(app, window, until, timeout: float) -> None:
    """The app's own loop (App.run's body) until ``until()`` holds."""
    deadline = time.perf_counter() + timeout
    while not until():
        if time.perf_counter() > deadline:
            raise SystemExit(f"timed out after {timeout:.0f} s")
        window.poll_events()
        if app.poll() or app.needs_frame():
            app.frame()
        else:
            window.wait_events(app.POLL_INTERVAL_S)


class Session:
    """The viewer on a real window: the App, and a pump of the window's events."""

    def __init__(self, app, window):
        self.app, self.window = app, window

    def pump(self, frames: int = 1) -> None:
        for _ in range(frames):
            self.window.poll_events()

    def run_loop(self, until, timeout: float) -> None:
        run_until(self.app, self.window, until, timeout)


def main(path: str) -> None:
    from viewer.app.app import App
    from viewer.app.window import DEFAULT_SIZE, GlfwWindow
    from viewer.io.scene_load import default_scene_path, load_scene

    threading.Thread(target=sample, daemon=True).start()
    with private_display():
        window = GlfwWindow(DEFAULT_SIZE, visible=True, position=(0, 0))
        app = App(window, load_scene(default_scene_path()))
        window.attach(app)
        s = Session(app, window)
        s.pump(2)
        phase[0] = "load"
        app.loader.load(path)
        s.run_loop(until=lambda: app.loader.job is None, timeout=600)
        phase[0] = "analyses"
        s.run_loop(until=lambda: not (app.renderer._analyses or app.renderer.analyses_ready()), timeout=600)
        phase[0] = "stand-in"
        app.options.panel = False
        s.pump()
        w, h = app.area.window_size
        app.input.on_cursor_pos(w / 2, h / 2)
        s.pump()
        app.input.on_mouse_button(0, 1, 0)
        deadline = time.perf_counter() + 600
        step = 0
        while app.view.drawn_simplified is None and time.perf_counter() < deadline:
            step += 1
            app.input.on_cursor_pos(w / 2 + step % 40, h / 2)
            s.pump()
            time.sleep(0.05)
        assert app.view.drawn_simplified is not None, "no stand-in within 600 s"
        phase[0] = "still"
        app.input.on_mouse_button(0, 0, 0)
        s.pump(3)
        assert app.view.drawn_simplified is None
        faces = app.scene.objects[0].geometry.face_count
        app.release()
        window.close()
    print(
        f"{os.path.basename(path)}: {faces:,} faces; VmHWM {status_mib('VmHWM'):.0f} MiB; phase peaks "
        + ", ".join(f"{k} {v:.0f}" for k, v in peaks.items())
        + f"; stand-in child private {child_peak[0]:.0f}; viewer + child {child_peak[1]:.0f}",
        flush=True,
    )


if __name__ == "__main__":
    main(sys.argv[1])
