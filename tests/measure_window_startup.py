"""Measures the viewer opening on a scene file named on its command line (docs/viewer.md,
"Opening a file from the command line"). It lives beside the tests because it drives the
window as they do (run as a script, this folder is on the path).

    .venv/bin/python tests/measure_window_startup.py frames SCENE.toml
        in this process, the app's own loop on an 880x600 window opened as `view` opens it:
        per stage of the load, the frames drawn and their median and longest time
    .venv/bin/python tests/measure_window_startup.py launch SCENE.toml[,SCENE.toml] [--rounds 3]
                     [--before CHECKOUT]
        fresh `python -m viewer view SCENE --size 880x600` processes under a private Xvfb
        (with --before, that checkout's code too, alternately): seconds from the launch to the
        window mapped, to its first frame (the status bar's pixels) and to the scene on screen
        (over 2% of the 3D view's pixels lit), the screen read every 0.1 s through Pillow's
        ImageGrab (XCB, ~20 ms; ImageMagick's import held the X server and doubled a 16M-face
        read); medians. The scene's mesh files are read before each process (page cache).
        A --before checkout is one with its kernels built (or copied in: viewer/*.so).
"""

from __future__ import annotations

import argparse
import collections
import os
import statistics
import subprocess
import sys
import time

import numpy as np

SIZE = (880, 600)
VIEW = (slice(0, 530), slice(330, 880))  # rows, columns of the 3D view at this size (panel 36 %)
STATUS = (slice(545, 560), slice(0, 300))  # the status bar's first line


def stage_frames(scene_file: str) -> None:
    from viewer.app.document.startup import start_loading

    from app_harness import session

    with session(SIZE) as s:
        start = time.perf_counter()
        placeholder, job = start_loading(scene_file)
        app = s.open(placeholder, scene_path=placeholder.path, frames=0)
        app.loader.show_while_loading(job)
        times = collections.defaultdict(list)

        def after_frame():
            times[app.loader.job.stage if app.loader.job is not None else "first frame of the scene"].append(
                app.clock.cpu_ms
            )
            return app.loader.job is None and app.document.placeholder is None

        s.run_loop(until=after_frame, timeout=600)
        total = time.perf_counter() - start
    for stage, ms in times.items():
        print(f"{stage:26s} frames {len(ms):4d}   median {statistics.median(ms):7.1f} ms   max {max(ms):7.1f} ms")
    print(f"scene shown {total:.2f} s after start_loading")


def _read_meshes(scene_file: str) -> None:
    import viewer

    for obj in viewer.load_scene(scene_file, load_meshes=False).objects:
        if obj.mesh_file:
            with open(obj.mesh_file, "rb") as fh:
                while fh.read(1 << 24):
                    pass


def _launch(scene_file: str, cwd: str, env: dict) -> tuple[float, float | None, float | None]:
    from PIL import ImageGrab

    _read_meshes(scene_file)
    start = time.perf_counter()
    process = subprocess.Popen(
        [sys.executable, "-m", "viewer", "view", scene_file, "--size", "x".join(map(str, SIZE))],
        cwd=cwd,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    subprocess.run(
        ["xdotool", "search", "--sync", "--onlyvisible", "--name", "Phong viewer"],
        env=env,
        capture_output=True,
        timeout=300,
    )
    mapped, first, scene = time.perf_counter() - start, None, None
    while time.perf_counter() - start < 300:
        grey = np.asarray(ImageGrab.grab(xdisplay=env["DISPLAY"]).convert("L"), dtype=np.float64)
        at = time.perf_counter() - start
        if first is None and grey[STATUS].mean() > 5:
            first = at
        if (grey[VIEW] > 30).mean() > 0.02:
            scene = at
            break
        time.sleep(0.1)
    subprocess.run(["xdotool", "mousemove", "100", "100"], env=env)
    subprocess.run(["xdotool", "key", "ctrl+q"], env=env)
    process.wait(timeout=60)
    return mapped, first, scene


def launch(scenes: list[str], rounds: int, before: str | None) -> None:
    from app_harness import private_display

    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    checkouts = ({"before": os.path.abspath(before)} if before else {}) | {"now": here}
    results = collections.defaultdict(list)
    with private_display() as display:
        env = dict(os.environ, DISPLAY=display)
        for _ in range(rounds):
            for scene in scenes:
                for name, cwd in checkouts.items():  # `python -m viewer` imports the viewer/ in cwd
                    row = _launch(os.path.abspath(scene), cwd, env)
                    results[os.path.basename(scene), name].append(row)
                    print(
                        os.path.basename(scene),
                        name,
                        "mapped / first frame / scene (s):",
                        " / ".join("-" if v is None else f"{v:.2f}" for v in row),
                        flush=True,
                    )
    print("medians (s): window mapped / first frame / scene on screen")
    for (scene, name), rows in results.items():
        medians = [statistics.median(v) if (v := [r[i] for r in rows if r[i] is not None]) else None for i in range(3)]
        print(f"{scene} {name}: " + " / ".join("-" if m is None else f"{m:.2f}" for m in medians))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="mode", required=True)
    frames = sub.add_parser("frames")
    frames.add_argument("scene")
    runs = sub.add_parser("launch")
    runs.add_argument("scenes", help="scene files, comma-separated")
    runs.add_argument("--rounds", type=int, default=3)
    runs.add_argument("--before", help="a checkout of the code to compare with (its viewer/ is imported)")
    args = parser.parse_args()
    if args.mode == "frames":
        stage_frames(args.scene)
    else:
        launch(args.scenes.split(","), args.rounds, args.before)


if __name__ == "__main__":
    main()
