"""The start-up study's in-process side: ``python -m viewer view SCENE --size WxH`` as the
command runs it (viewer.app.window.run), with the time of each step written down.

    PYTHONPATH=CHECKOUT python viewer/bench/speed/startup_worker.py LAUNCH_TIME SCENE WxH REGIONS

Run by path (so nothing of the viewer is imported before the first mark) on a display, by
viewer/bench/speed/startup.py. LAUNCH_TIME is the parent's ``time.time()`` just before it started
this process. The steps are marked by wrapping the window's, the App's and the panel's
methods (the code is not changed); the process ends after the first frame that shows the
panel, printing one JSON object: {"steps": [[name, seconds], ...], "scene_on_screen": s,
"panel_on_screen": s, "scene_lit": share, "panel_text": share}, times from the launch.

The scene and the panel are on screen when the swap returns (Mesa's GLX on Xvfb puts the frame
to the X server within it); the screen is read once right after each, untimed, as a check:
REGIONS (JSON, from viewer/bench/speed/startup.py) names the band of the 3D view and the status
bar's line read, and the shares are what was found there (lit pixels, text pixels).
"""

from __future__ import annotations

import time

_marks = [("interpreter start-up", time.time())]


def _mark(name: str) -> None:
    _marks.append((name, time.time()))


def main() -> None:
    import json
    import sys

    launch, scene, size = float(sys.argv[1]), sys.argv[2], tuple(int(v) for v in sys.argv[3].split("x"))
    regions = json.loads(sys.argv[4])
    import viewer.cli  # noqa: F401  (what `python -m viewer` imports first)

    _mark("imports: viewer, NumPy, the command line")
    from viewer.app import app as app_module
    from viewer.app import window as window_module

    _mark("imports: the app's modules")
    App, GlfwWindow = app_module.App, window_module.GlfwWindow
    apps, shown = [], {}

    def wrap(cls, name, before=None, after=None):
        method = getattr(cls, name)

        def wrapped(self, *args, **kwargs):
            if before:
                _mark(before)
            result = method(self, *args, **kwargs)
            if after:
                _mark(after)
            return result

        setattr(cls, name, wrapped)

    def loaded() -> bool:
        return bool(apps) and apps[0].document.placeholder is None and apps[0].loader.job is None

    wrap(GlfwWindow, "__init__", before="scene file checked (before the window)", after="window: glfw, GL context")
    wrap(App, "__init__", after="App built: renderer, overlays (and the panel where it comes first)")
    if hasattr(App, "after_frame"):  # the code that defers work past the first frame
        after_frame = App.after_frame

        def first_after_frame(self):
            first = self.clock.frames == 1
            after_frame(self)
            if first:
                _mark("after the first frame: the uber fallback, the panel (imgui-bundle)")

        App.after_frame = first_after_frame
    init, frame, swap = App.__init__, App.frame, GlfwWindow.swap_buffers

    def app_init(self, *args, **kwargs):
        init(self, *args, **kwargs)
        apps.append(self)

    def counted_frame(self):
        had_panel = self.panel is not None  # the panel is drawn in this frame
        drawn = frame(self)
        if had_panel and "scene" in shown:
            shown["panel"] = shown["panel swap"]
            self.quit_requested = True
        return drawn

    def marked_swap(self):
        swap(self)
        if loaded() and "scene" not in shown:
            shown["scene"] = time.time()
            _mark("first frame of the scene: compile, upload, draw, present, swap")
            shown["scene_lit"] = _share(regions, "view")
            if apps[0].panel is not None:  # the panel came with the first frame
                shown["panel swap"], shown["panel_text"] = shown["scene"], _share(regions, "status")
            _marks.append(("(reading the screen, untimed)", time.time()))
        elif "scene" in shown and "panel swap" not in shown and apps[0].panel is not None:
            shown["panel swap"] = time.time()
            _mark("the next frame, with the panel")
            shown["panel_text"] = _share(regions, "status")
            _marks.append(("(reading the screen, untimed)", time.time()))

    App.__init__, App.frame, GlfwWindow.swap_buffers = app_init, counted_frame, marked_swap
    window_module.run(scene, size=size)
    steps, previous, readings = [], launch, []
    for name, at in _marks:
        if name.startswith("(reading"):
            readings.append((previous, at))
        else:
            steps.append([name, at - previous])
        previous = at
    scene_at = shown["scene"] - launch
    panel_at = shown["panel"] - launch - sum(end - start for start, end in readings if end <= shown["panel"])
    print(
        json.dumps(
            {
                "steps": steps,
                "scene_on_screen": scene_at,
                "panel_on_screen": panel_at,
                "scene_lit": shown["scene_lit"],
                "panel_text": shown["panel_text"],
            }
        )
    )


def _share(regions: dict, name: str) -> float:
    """The share of region ``name``'s pixels that are lit (the view's band: away from its corner
    pixel by more than ``step``) or text (the status bar: away from its median by more than it)."""
    import numpy as np
    from PIL import ImageGrab

    box, step = regions[name], regions["step"][name]
    pixels = np.asarray(ImageGrab.grab(xdisplay=regions["display"]).convert("RGB"), dtype=np.int16)
    x0, y0, x1, y1 = box
    part = pixels[y0:y1, x0:x1]
    reference = part[0, -1] if name == "view" else np.median(part.reshape(-1, 3), axis=0)
    return float((np.abs(part - reference).max(axis=2) > step).mean())


if __name__ == "__main__":
    main()
