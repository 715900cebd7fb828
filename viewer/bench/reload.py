"""Hot-reload latency of the viewer: from a shader save to the first frame drawn with the new
program; and the cost of switching shader variants from the panel.

    python -m viewer bench --study reload [--quick]   # 40 saves (quick: 10), the default window (1280x800)
    python -m viewer.bench.reload --saves 20 --size 640x480

The viewer runs its real event loop (App.run: it sleeps in glfw's event wait and checks
the watched files every 5 ms). A separate "editor" process saves mesh.frag of a copy of
shaders/ at random moments 0.4-0.7 s apart, alternating two versions that draw
differently, and records the time right after each save closed the file. Both sides use
CLOCK_MONOTONIC, so the times compare across processes. A frame's time is taken after
its buffer swap. Starts a private Xvfb when DISPLAY is not set.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time

from .. import resources
from ..app.xvfb import private_display

FRAG_OUTPUT = "    frag_color = vec4(shade_surface(v_position, n), 1.0);"
EDITOR = r"""
import random, sys, time
path, saves, mode, versions = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4:]
texts = [open(v).read() for v in versions]
random.seed(7)
time.sleep(1.0)                       # the viewer settles
for i in range(saves):
    time.sleep(random.uniform(0.4, 0.7))
    marker = f"// save {i}" if mode == "new" else f"// save {i % 2}"
    with open(path, "w") as fh:       # an editor's plain save: truncate, write
        fh.write(texts[i % len(texts)].replace("// SAVE", marker))
    print(time.monotonic(), flush=True)
"""


def percentile(values, q):
    values = sorted(values)
    return values[min(len(values) - 1, int(round(q * (len(values) - 1))))]


def measure(saves: int, size: tuple[int, int], mode: str) -> None:
    """``mode`` "new": every save is a text never compiled (typing); "revisit": the saves
    alternate between two texts (undo / redo, reverting a broken edit)."""
    import viewer
    from viewer.app.app import App
    from viewer.app.window import GlfwWindow

    work = tempfile.mkdtemp(prefix="reload-bench-")
    shaders = os.path.join(work, "shaders")
    shutil.copytree(resources.shader_dir(), shaders)
    frag = os.path.join(shaders, "mesh.frag")
    original = open(frag).read()
    versions = []
    for k, scale in enumerate(("1.0", "0.8")):
        text = original.replace(FRAG_OUTPUT, f"    frag_color = vec4({scale} * shade_surface(v_position, n), 1.0);")
        versions.append(os.path.join(work, f"v{k}.frag"))
        with open(versions[-1], "w") as fh:
            fh.write(text + "\n// SAVE\n")

    scene_path = resources.asset_path("scenes", "default.toml")
    window = GlfwWindow(size, visible=True)
    app = App(window, viewer.load_scene(scene_path), scene_path=scene_path, shader_dir=shaders, log=sys.stderr)
    window.attach(app)
    frames: list[tuple[float, float, int, bool]] = []  # (start, end after swap, save marker drawn, 3D re-rendered)
    draw = app.frame
    marker = re.compile(r"// save (\d+)")

    def timed_frame():
        start = time.monotonic()
        renders = app.view.renders
        drew = draw()
        if drew and app.view.drawn_features:
            sources = app.renderer.programs.sources_of(app.view.drawn_features[0])
            found = marker.search(sources[1].text) if sources else None
            frames.append((start, time.monotonic(), int(found.group(1)) if found else -1, app.view.renders > renders))
        return drew

    app.frame = timed_frame
    for _ in range(3):
        app.frame()
    editor = subprocess.Popen(
        [sys.executable, "-c", EDITOR, frag, str(saves), mode, *versions], stdout=subprocess.PIPE, text=True
    )
    save_times: list[float] = []

    def read_editor():
        for line in editor.stdout:
            save_times.append(float(line))
        editor.wait()
        time.sleep(0.8)  # let the last save reach the screen
        app.quit_requested = True
        window.glfw.post_empty_event()  # wake the event wait

    reader = threading.Thread(target=read_editor, daemon=True)
    reader.start()
    app.run()
    reader.join()
    app.options.continuous = True  # a few frames that re-render the view with the same program
    for _ in range(6):
        app.frame()
    view = app.area.view_size
    events = list(app.reloader.history)
    app.release()
    window.close()
    shutil.rmtree(work, ignore_errors=True)

    latencies, waits, first_frames, superseded = [], [], [], 0
    for i, t_save in enumerate(save_times):
        want = i if mode == "new" else i % 2
        shown = [(start, end) for start, end, k, _ in frames if k == want and end > t_save]
        if not shown:
            superseded += any(k > i for _, _, k, _ in frames)
            continue
        latencies.append((shown[0][1] - t_save) * 1e3)
        first_frames.append((shown[0][1] - shown[0][0]) * 1e3)
        started = [e.at - e.seconds for e in events if e.at - e.seconds >= t_save]
        if started:
            waits.append((min(started) - t_save) * 1e3)
    compile_ms = [e.seconds * 1e3 for e in events if e.swapped]
    steady = [
        (end - start) * 1e3
        for (start, end, k, rendered), (_, _, k_prev, _) in zip(frames[1:], frames)
        if k == k_prev and rendered
    ]
    errors = sum(1 for e in events if e.errors)
    what = "every save a new text" if mode == "new" else "saves alternating between two texts seen before"
    print(
        f"hot reload, {what}: {len(save_times)} saves, {len(latencies)} shown, {superseded} superseded, "
        f"{errors} failed reloads; view {view[0]}x{view[1]}, default scene"
    )
    print(
        f"  save -> first frame with the new program: median {statistics.median(latencies):.1f} ms, "
        f"p90 {percentile(latencies, 0.9):.1f} ms, min {min(latencies):.1f}, max {max(latencies):.1f}"
    )
    print(
        f"    until the watcher starts the reload (5 ms polls, 2 ms settle): median {statistics.median(waits):.1f} ms"
    )
    print(
        f"    re-read + preprocess + compile + link of the variant in use: median {statistics.median(compile_ms):.1f} ms"
    )
    print(
        f"    the frame drawing it (first draw of a program: the driver's JIT): median "
        f"{statistics.median(first_frames):.1f} ms; a frame re-rendering the view with a program "
        f"drawn before: {statistics.median(steady):.1f} ms"
        if steady
        else ""
    )


def variant_switches(size: tuple[int, int]) -> None:
    """Cost of a panel change that needs another shader variant: the frame that shows it."""
    import viewer
    from viewer.app.app import App
    from viewer.app.window import GlfwWindow

    scene_path = resources.asset_path("scenes", "default.toml")
    window = GlfwWindow(size, visible=True)
    app = App(window, viewer.load_scene(scene_path), scene_path=scene_path)
    window.attach(app)
    for _ in range(3):
        app.frame()

    def frame_after(key, value):
        app.controls.set(key, value)
        start = time.perf_counter()
        app.frame()
        return (time.perf_counter() - start) * 1e3

    # never drawn, not warmed: compile + link + the driver's first-draw work in that frame
    cold = [
        frame_after(k, v)
        for k, v in (
            ("lights[1].enabled", False),
            ("lights[0].attenuation", "physical"),
            ("eye_attenuation.model", "physical"),
            ("objects[0].material.ks", (0.0, 0.0, 0.0)),
        )
    ]
    for k, v in (
        ("objects[0].material.ks", (0.6, 0.6, 0.6)),
        ("eye_attenuation.model", "none"),
        ("lights[0].attenuation", "none"),
        ("lights[1].enabled", True),
    ):
        app.controls.set(k, v)
    app.frame()
    # what the idle loop does before the user clicks: warm the variants one click away
    warm_ms = []
    while True:
        start = time.perf_counter()
        if not app.prewarm():
            break
        warm_ms.append((time.perf_counter() - start) * 1e3)
    warmed = [
        frame_after("render.shading", "vertex"),
        frame_after("render.shading", "fragment"),
        frame_after("render.specular", "phong"),
        frame_after("view.uber", True),
    ]
    cached = [
        frame_after(k, v)
        for k, v in (
            ("view.uber", False),
            ("render.specular", "blinn"),
            ("render.shading", "vertex"),
            ("render.shading", "fragment"),
        )
    ]
    plain = [frame_after("objects[0].material.kd", (0.5, 0.5, k / 10)) for k in range(5)]
    view = app.area.view_size
    app.recovery.end()  # the study's edits of the shipped scene are nobody's to recover
    app.release()
    window.close()
    print(
        f"variant switches from the panel, view {view[0]}x{view[1]}, default scene "
        "(the frame that shows the change: poll + panel + 3D view + present + swap)"
    )
    print(f"  to a variant never drawn: median {statistics.median(cold):.1f} ms (n={len(cold)}, max {max(cold):.1f})")
    print(
        f"  to a variant the idle loop warmed (other specular, other shading, uber; warming took "
        f"{statistics.median(warm_ms):.1f} ms each while idle): median {statistics.median(warmed):.1f} ms"
    )
    print(f"  to a variant drawn before: median {statistics.median(cached):.1f} ms")
    print(f"  a change that keeps the variant (a colour): median {statistics.median(plain):.1f} ms")


def measure_all(saves: int, size: tuple[int, int]) -> None:
    """Both reload cases and the variant switches, in a private Xvfb unless DISPLAY is set."""
    import contextlib
    import platform

    # Mesa's on-disk shader cache, private to this run: off for "every save a new text" (so
    # nothing compiled in an earlier run helps), on for the revisit case (what it is for).
    cache_dir = tempfile.mkdtemp(prefix="reload-bench-mesa-")
    os.environ["MESA_SHADER_CACHE_DIR"] = cache_dir
    context = contextlib.nullcontext() if os.environ.get("DISPLAY") else private_display()
    with context:
        os.environ["MESA_SHADER_CACHE_DISABLE"] = "true"
        measure(saves, size, "new")
        variant_switches(size)
        os.environ["MESA_SHADER_CACHE_DISABLE"] = "false"
        measure(saves, size, "revisit")
    shutil.rmtree(cache_dir, ignore_errors=True)
    print(
        f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}, Python "
        f"{platform.python_version()}, {time.strftime('%Y-%m-%d')}"
    )


def run(quick: bool, out_dir: str) -> int:
    """``python -m viewer bench --study reload``: prints its findings (nothing to write)."""
    measure_all(10 if quick else 40, (1280, 800))
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--saves", type=int, default=40)
    parser.add_argument("--size", default="1280x800")
    args = parser.parse_args(argv)
    measure_all(args.saves, tuple(int(x) for x in args.size.split("x")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
