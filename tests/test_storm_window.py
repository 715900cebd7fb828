"""The viewer under a storm of input (issue 28): a real window in a private Xvfb, a seeded
random storm of keys, drags (orbit, pan, lights, panel widgets), wheel turns and panel
clicks from xdotool for a bounded time, then: the viewer lives and answers, resident memory
stays flat, the undo history walks back to the file's scene exactly, its recovery file holds
the storm's end state, and a save loads as the scene shown.

PHONG_STORM_SECONDS (default 60) and PHONG_STORM_SEED (default 28) set the run; the soak in
docs/reliability.md is the same test run for 600 s (the command is there).
"""

from __future__ import annotations

import ctypes
import gc
import os
import random
import shutil
import subprocess
import time
import tomllib
from dataclasses import replace

import pytest

import viewer
from viewer.app.document import recovery as R
from viewer.app.document.history import HISTORY_LIMIT, same_edits
from viewer.io.scene_load import scene_from_dict

from app_harness import rss_bytes, session
from conftest import SCENES

pytestmark = pytest.mark.slow  # a minute of input (the quick loop leaves it out)

STORM_SECONDS = float(os.environ.get("PHONG_STORM_SECONDS", "60"))
SEED = int(os.environ.get("PHONG_STORM_SEED", "28"))
WINDOW = (720, 540)  # small frames: llvmpipe draws each one on 2 shared cores
WARM_UP_SHARE = 0.2  # RSS is taken after this share of the storm (shader variants compiled, caches full)
# Keys a user presses while working: every toggle and view key, undo and redo. Not saves or
# Ctrl+Q (the test checks the walk back to the file), nor E (the error view's float64
# reference takes seconds a change at this size on 2 shared cores; its own tests cover it).
KEYS = [
    "p",
    "b",
    "g",
    "v",
    "n",
    "u",
    "m",
    "1",
    "2",
    "3",
    "r",
    "f",
    "plus",
    "minus",
    "h",
    "Escape",
    "Tab",
    "ctrl+z",
    "ctrl+z",
    "ctrl+shift+z",
    "ctrl+y",
    "s",
    "c",
]
NO_CLICK = ("button:save", "button:save_as", "button:save_and_quit", "button:quit_anyway", "files.save_as")


class Storm:
    def __init__(self, s, seed: int):
        self.s, self.rng = s, random.Random(seed)
        self.env = dict(os.environ, DISPLAY=s.display)
        self.events = {"key": 0, "drag": 0, "wheel": 0, "panel click": 0}

    def x(self, *args) -> None:
        subprocess.run(["xdotool", *args], env=self.env, check=True, timeout=20)

    def settle(self) -> None:
        self.s.settle_input()

    def point(self, rect) -> tuple[int, int]:
        x0, y0, x1, y1 = rect
        return int(self.rng.uniform(x0 + 1, x1 - 1)), int(self.rng.uniform(y0 + 1, y1 - 1))

    def panel_point(self) -> tuple[int, int] | None:
        app = self.s.app
        rects = app.panel.rects if app.area.ui_visible else {}
        if "panel" not in rects:
            return None
        for _ in range(20):
            at = self.point(rects["panel"])
            if not any(
                k in rects and rects[k][0] <= at[0] <= rects[k][2] and rects[k][1] <= at[1] <= rects[k][3]
                for k in NO_CLICK
            ):
                return at
        return None

    def step(self) -> None:
        app, rng = self.s.app, self.rng
        view = app.area.layout.view_window_rect
        kind = rng.choices(["key", "drag", "wheel", "panel click"], weights=[4, 3, 2, 3])[0]
        if kind == "key":
            self.x("mousemove", *map(str, self.point(view)))
            self.x("key", rng.choice(KEYS))
        elif kind == "drag":
            start = self.panel_point() if rng.random() < 0.4 else self.point(view)
            start = start or self.point(view)
            button = rng.choice(["1", "1", "3", "2"])
            self.x("mousemove", *map(str, start), "mousedown", button)
            for _ in range(rng.randint(2, 6)):
                to = (
                    min(max(start[0] + rng.randint(-120, 120), 0), WINDOW[0] - 1),
                    min(max(start[1] + rng.randint(-90, 90), 0), WINDOW[1] - 1),
                )
                self.x("mousemove", *map(str, to))
                self.s.pump()
            self.x("mouseup", button)
        elif kind == "wheel":
            at = self.panel_point() if rng.random() < 0.5 else self.point(view)
            self.x(
                "mousemove",
                *map(str, at or self.point(view)),
                "click",
                "--repeat",
                str(rng.randint(1, 4)),
                rng.choice(["4", "5"]),
            )
        else:
            at = self.panel_point()
            if at is None:
                self.x("key", "Tab")  # the panel is hidden: show it
                kind = "key"
            else:
                self.x("mousemove", *map(str, at), "click", "1")
        self.events[kind] += 1
        self.settle()


def assign_options(target, source) -> None:
    """``target`` (a ViewOptions) takes ``source``'s values, each copied (a set stays its own)."""
    import copy
    import dataclasses

    for f in dataclasses.fields(source):
        setattr(target, f.name, copy.copy(getattr(source, f.name)))


def settled_rss(s, options) -> tuple[int, int]:
    """(RSS, programs compiled) in one state whatever the storm did: the file's scene (undone all
    the way, then redone), the options the storm started with, freed heap handed back
    (malloc_trim). On llvmpipe render targets live in the process, so split view, MSAA or a
    bigger image alone move RSS by tens of MiB; compared in one state, what is left is growth."""
    app = s.app
    storm_options, steps = replace(app.options), 0
    assign_options(app.options, options)  # in place: the App's parts share its one ViewOptions
    while app.editor.history.undo_steps:
        assert app.editor.undo()
        steps += 1
    s.pump(3)
    gc.collect()
    ctypes.CDLL("libc.so.6").malloc_trim(0)
    rss = rss_bytes()
    for _ in range(steps):
        assert app.editor.redo()
    assign_options(app.options, storm_options)
    s.pump()
    return rss, len(app.renderer.programs._by_text)


def differences(a, b, where="scene") -> list[str]:
    """The fields where two scenes differ (the camera aside): what a failed comparison names."""
    import dataclasses

    if dataclasses.is_dataclass(a) and type(a) is type(b):
        out = []
        for f in dataclasses.fields(a):
            if f.compare and not (where == "scene" and f.name == "camera"):
                out += differences(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
        return out
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)) and len(a) == len(b):
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in differences(x, y, f"{where}[{i}]")]
    return [] if a == b else [f"{where}: {a!r} != {b!r}"]


def test_a_seeded_storm_of_input_leaves_the_viewer_alive_flat_and_undoable(tmp_path):
    path = tmp_path / "phong.toml"
    shutil.copy(os.path.join(SCENES, "phong.toml"), path)
    original = path.read_text()
    with session(WINDOW) as s:
        app = s.open(viewer.load_scene(path), scene_path=str(path))
        app.options.screenshot_dir = str(tmp_path / "shots")
        os.makedirs(app.options.screenshot_dir)
        options = replace(app.options)
        storm = Storm(s, SEED)
        start = time.monotonic()
        rss_start = recorded = None
        while time.monotonic() - start < STORM_SECONDS:
            storm.step()
            if rss_start is None and time.monotonic() - start >= WARM_UP_SHARE * STORM_SECONDS:
                rss_start, programs_start = settled_rss(s, options)
            assert app.ctx.error == "GL_NO_ERROR"
            assert not app.quit_requested and not app.editor.quit_pending
            recorded = max(recorded or 0, app.editor.history.undo_steps)
        rss_end, programs_end = settled_rss(s, options)
        app.options.continuous = False
        events = sum(storm.events.values())

        # it answers: a key in the view does what it says
        app.options.panel = True
        s.pump(2)
        storm.x(
            "mousemove", *map(str, storm.point(app.area.layout.view_window_rect)), "click", "1"
        )  # a field loses focus
        storm.settle()
        want = "phong" if app.scene.render.specular == "blinn" else "blinn"
        storm.x("key", want[0])
        storm.settle()
        assert app.scene.render.specular == want
        storm.x("key", "ctrl+z")
        storm.settle()

        # nothing lost: the recovery file holds the state shown (<= 2 s behind). The state is
        # taken once the X events already sent have landed (a key still queued when the state
        # was read would change it afterwards, and the file would rightly follow it).
        drained = time.monotonic() + 0.5
        while time.monotonic() < drained:
            s.pump()
            time.sleep(0.02)
        end_state = app.scene.copy()
        deadline = time.monotonic() + 2.0
        while time.monotonic() < deadline:
            s.pump()
            time.sleep(0.02)
        if app.editor.unsaved:
            kept = R.read_recovery(R.recovery_path(str(path)))
            back = scene_from_dict(tomllib.loads(kept.scene_text), str(tmp_path), str(path), load_meshes=False)
            assert same_edits(back, end_state), differences(back, end_state)
        # the undo history walks back to the file's scene exactly (the storm stayed within its limit)
        assert recorded < HISTORY_LIMIT, f"{recorded} steps: the walk back would stop at the limit"
        steps = 0
        while app.editor.history.undo_steps:
            assert app.editor.undo()
            steps += 1
        assert steps > 0 and same_edits(app.scene, viewer.load_scene(path)) and not app.editor.unsaved
        assert path.read_text() == original
        for _ in range(steps):  # and forward again to where the storm left it
            assert app.editor.redo()
        assert same_edits(app.scene, end_state)
        # a save loads as the scene shown
        assert app.editor.save(), app.messages[-1].text
        assert viewer.load_scene(path) == replace(app.scene, camera=app.orbit.camera)
        assert not os.path.exists(R.recovery_path(str(path)))
    # Bound: the history holds at most HISTORY_LIMIT snapshots of a 2-object scene (a few KB each,
    # the meshes shared), the messages 12 lines, the frame times 120; screenshots are written, not
    # kept. What may stay is Mesa's: each shader variant first compiled after the warm-up (llvmpipe's
    # JIT code, the shader cache). Measured in one state (settled_rss): +9.1 and +9.8 MiB over 60 s
    # with 3 programs compiled after the warm-up; 32 MiB is over three times that (docs/reliability.md).
    growth = rss_end - rss_start
    print(
        f"\nstorm seed {SEED}, {STORM_SECONDS:.0f} s: {events} events {storm.events}, {steps} undo steps "
        f"walked back (most {recorded}), RSS {rss_start / 2**20:.1f} -> {rss_end / 2**20:.1f} MiB, "
        f"programs {programs_start} -> {programs_end}"
    )
    assert growth < 32 * 2**20, f"RSS grew {growth / 2**20:.1f} MiB during the storm"
