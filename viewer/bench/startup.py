"""The start-up study: the viewer's scene on screen against a whole `render` process of the
same scene and size (docs/viewer.md, "Start-up").

    python -m viewer bench --study startup [--quick] [--out DIR]

Fresh processes, interleaved in each round (render, then view), ROUNDS rounds (3 quick):
- render: ``python -m viewer render SCENE --size WxH -o OUT.png``, from the launch to its exit;
- view: ``python -m viewer view SCENE --size WxH`` on a private Xvfb, from the launch to the
  window mapped (xdotool), the scene on screen (over 2 % of the pixels of the 3D view away from its
  background, in a band through its middle) and the panel on screen (text in the status bar),
  two small parts of the screen read every ~10 ms through Pillow's ImageGrab; then Ctrl+Q.
Then the breakdown, medians of as many rounds again: the viewer's steps in process
(viewer/bench/startup_worker.py wraps them), and a render's (viewer.bench.speed).
Reported: medians and the ratio scene on screen / render, from the same run; the machine's
load is printed with them. Writes startup.md and startup.json into OUT/startup.

    python -m viewer.bench.startup --baseline CHECKOUT [--rounds N] [--out DIR]

measures another checkout (the code before) in the same rounds, alternately with this one.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

SCENE = ("scenes", "default.toml")
SIZE = (880, 600)
ROUNDS, QUICK_ROUNDS = 7, 3
LIT_SHARE = 0.02          # the scene is on screen once this share of the band's pixels left the background
LIT_STEP = 24             # ... by more than this many 8-bit steps in some channel
TEXT_SHARE = 0.005        # the panel is on screen once this share of the status bar's pixels is text
POLL_S = 0.01
WINDOW_NAME = "Phong viewer"
WORKER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "startup_worker.py")
PACKAGE_PARENT = os.path.dirname(os.path.dirname(os.path.dirname(WORKER)))


def _env(root: str, display: str | None = None) -> dict:
    """The environment with ``root`` (a checkout) first on PYTHONPATH, so its ``viewer`` runs."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, (root, os.environ.get("PYTHONPATH")))))
    if display:
        env["DISPLAY"] = display
    return env


def _regions(size):
    """(a band through the middle of the 3D view, the status bar's first line) as (x0, y0, x1, y1)
    window rectangles, where the viewer puts them. Small, so each read of the screen is quick."""
    from ..app.layout import LINE_HEIGHT, STATUS_HEIGHT, Layout, default_panel_width

    layout = Layout(size, size, default_panel_width(size[0]), STATUS_HEIGHT)
    x0, y0, x1, y1 = (int(round(v)) for v in layout.view_window_rect)
    middle = (y0 + y1) // 2
    top = size[1] - int(STATUS_HEIGHT)
    return (x0, middle - 24, x1, middle + 24), (0, top, min(size[0], 300), top + LINE_HEIGHT + 6)


def time_render(root: str, scene: str, size, out: str) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "viewer", "render", scene, "--size", "x".join(map(str, size)), "-o", out],
                   check=True, env=_env(root), cwd=root, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def time_view(root: str, scene: str, size, display: str) -> dict[str, float | None]:
    """Seconds from the launch of `view` to the window mapped, the scene and the panel on screen."""
    import numpy as np
    from PIL import ImageGrab

    env = _env(root, display)
    view, status = _regions(size)
    found = dict.fromkeys(("window mapped", "scene on screen", "panel on screen"))
    start = time.perf_counter()
    process = subprocess.Popen([sys.executable, "-m", "viewer", "view", scene, "--size", "x".join(map(str, size))],
                               cwd=root, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        while time.perf_counter() - start < 120 and None in found.values():
            if found["window mapped"] is None:   # (xdotool's own --sync polls only every 0.5 s)
                search = subprocess.run(["xdotool", "search", "--onlyvisible", "--name", WINDOW_NAME], env=env,
                                        capture_output=True)
                if search.returncode == 0:
                    found["window mapped"] = time.perf_counter() - start
            band = np.asarray(ImageGrab.grab(bbox=view, xdisplay=display).convert("RGB"), dtype=np.int16)
            bar = np.asarray(ImageGrab.grab(bbox=status, xdisplay=display).convert("L"), dtype=np.int16)
            at = time.perf_counter() - start
            away = (np.abs(band - band[0, -1]).max(axis=2) > LIT_STEP).mean()   # from the band's corner
            if found["scene on screen"] is None and found["window mapped"] is not None and away > LIT_SHARE:
                found["scene on screen"] = at
            text = (np.abs(bar - np.median(bar)) > 60).mean()
            if found["panel on screen"] is None and found["window mapped"] is not None and text > TEXT_SHARE:
                found["panel on screen"] = at
            time.sleep(POLL_S)
        subprocess.run(["xdotool", "mousemove", "100", "100", "key", "ctrl+q"], env=env, capture_output=True)
        process.wait(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    return found


def view_steps(root: str, scene: str, size, display: str) -> dict:
    """The viewer's steps in process (startup_worker.py, wrapping ``root``'s code)."""
    launch = time.time()
    result = subprocess.run([sys.executable, WORKER, repr(launch), scene, "x".join(map(str, size))],
                            check=True, capture_output=True, text=True, env=_env(root, display), cwd=root,
                            timeout=300)
    return json.loads(result.stdout.strip().splitlines()[-1])


def _median(values) -> float | None:
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def _s(value) -> str:
    return "-" if value is None else f"{value:.3f}"


def run(quick: bool, out_dir: str, baseline: str | None = None, rounds: int | None = None) -> int:
    """``python -m viewer bench --study startup``: into OUT_DIR/startup (see the module docstring).
    ``baseline``: another checkout (its kernels built), measured in the same rounds, alternately."""
    from .. import resources
    from ..xvfb import private_display
    from .results import write_text
    from .speed import _startup_phases

    rounds = rounds or (QUICK_ROUNDS if quick else ROUNDS)
    roots = {"now": (PACKAGE_PARENT, resources.asset_path(*SCENE))}
    if baseline:
        base = os.path.abspath(baseline)
        roots["before"] = (base, os.path.join(base, "assets", *SCENE))
    out = os.path.join(out_dir, "startup")
    os.makedirs(out, exist_ok=True)
    png = os.path.join(tempfile.mkdtemp(prefix="startup-"), "render.png")
    load = os.getloadavg()[0]
    renders, views, steps = ({name: [] for name in roots} for _ in range(3))
    with private_display() as display:
        for _ in range(rounds):   # interleaved: load from other work falls on each alike
            for name, (root, scene) in roots.items():
                renders[name].append(time_render(root, scene, SIZE, png))
                views[name].append(time_view(root, scene, SIZE, display))
                print(f"{name}: render {renders[name][-1]:.3f} s | view: "
                      + ", ".join(f"{k} {_s(v)}" for k, v in views[name][-1].items()), flush=True)
        for _ in range(rounds):
            for name, (root, scene) in roots.items():
                steps[name].append(view_steps(root, scene, SIZE, display))
    render_phases = [_startup_phases() for _ in range(rounds)]
    size = "x".join(map(str, SIZE))
    lines = [f"# Start-up: {SCENE[1]} at {size}, median of {rounds} fresh processes each, interleaved",
             "",
             f"load average {load:.2f} at the start ({os.cpu_count()} cores, shared with other work: "
             "figures from one run, compare ratios)", ""]
    summary = {}
    for name in roots:
        render_s = statistics.median(renders[name])
        view_s = {key: _median(v[key] for v in views[name]) for key in views[name][0]}
        ratio = view_s["scene on screen"] / render_s if view_s["scene on screen"] else None
        summary[name] = {"render_s": render_s, **view_s, "ratio": ratio}
        lines += [f"**{name}** ({roots[name][0]}):", "",
                  f"- `python -m viewer render {SCENE[1]} --size {size} -o OUT.png`, whole process: {render_s:.3f} s",
                  *(f"- `python -m viewer view {SCENE[1]} --size {size}`: {key} {_s(v)} s" for key, v in view_s.items()),
                  f"- scene on screen / render: {_s(ratio)}", ""]
    lines += ["## The viewer's steps (in process, each since the one before, from the launch; medians)", "",
              "| step | " + " | ".join(f"{name} s" for name in roots) + " |", "|---|" + "---|" * len(roots)]
    names = list(dict.fromkeys(n for name in roots for s in steps[name] for n, _ in s["steps"]))
    for step in names:
        cells = [_s(_median(dict(s["steps"]).get(step) for s in steps[name])) for name in roots]
        lines.append(f"| {step} | " + " | ".join(cells) + " |")
    for key in ("scene_on_screen", "panel_on_screen"):
        cells = [_s(_median(s[key] for s in steps[name])) for name in roots]
        lines.append(f"| {key.replace('_', ' ')} (in process, from the launch) | " + " | ".join(cells) + " |")
    phase_s = {step: statistics.median(p[step] for p in render_phases) for step in render_phases[0]}
    lines += ["", "## A render's steps, now (in process, after the interpreter, at the scene's own size; medians)", "",
              "| step | s |", "|---|---|", *(f"| {step} | {v:.3f} |" for step, v in phase_s.items())]
    text = "\n".join(lines) + "\n"
    write_text(os.path.join(out, "startup.md"), text)
    write_text(os.path.join(out, "startup.json"), json.dumps(
        {"scene": SCENE[1], "size": SIZE, "rounds": rounds, "load_average": load, "summary": summary,
         "render_s": renders, "view_s": views, "view_steps": steps, "render_phases": render_phases}, indent=1))
    print(text)
    return 0


def main(argv=None) -> int:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--rounds", type=int, help=f"fresh processes of each kind (default {ROUNDS}, quick {QUICK_ROUNDS})")
    parser.add_argument("--baseline", help="a checkout of the code before (its kernels built), measured alternately")
    parser.add_argument("--out", default="bench-results")
    args = parser.parse_args(argv)
    return run(args.quick, args.out, baseline=args.baseline, rounds=args.rounds)


if __name__ == "__main__":
    sys.exit(main())
