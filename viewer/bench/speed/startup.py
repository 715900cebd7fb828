"""The start-up study: the viewer's scene on screen against a whole `render` process of the
same scene and size (docs/viewer.md, "Start-up").

    python -m viewer bench --study startup [--quick] [--out DIR]

Fresh processes, interleaved in each round (render, then view), ROUNDS rounds (3 quick):
- render: ``python -m viewer render SCENE --size WxH -o OUT.png``, from the launch to its exit;
- view: ``view SCENE --size WxH`` on a private Xvfb, as the command runs it, with each step
  marked in process (viewer/bench/speed/startup_worker.py wraps the window's, the App's and the
  panel's methods): from the launch to the swap that puts the scene on screen, and to the one
  that puts the panel there. Right after each swap (untimed) the worker reads the screen once:
  a band through the 3D view must be lit (over LIT_SHARE of its pixels away from the
  background), the status bar must hold text, or the round is reported as not shown.
Reading the screen from outside while the viewer starts (ImageGrab every 20-50 ms, as
tests/measure_window_startup.py does) doubled its start-up on this 2-core machine (0.9-1.2 s
-> 1.8-2.6 s, alternate runs), so the figures are the in-process marks.
Reported: medians, the steps of each, and the ratio scene on screen / render, from the same
run; the machine's load is printed with them. Writes startup.md and startup.json into
OUT/startup.

    python -m viewer.bench.speed.startup --baseline CHECKOUT [--rounds N] [--out DIR]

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
LIT_SHARE = 0.02  # the scene is on screen once this share of the band's pixels left the background
LIT_STEP = 24  # ... by more than this many 8-bit steps in some channel
TEXT_SHARE = 0.005  # the panel is on screen once this share of the status bar's pixels is text
TEXT_STEP = 60  # ... away from the bar's median by more than this
WORKER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "startup_worker.py")
PACKAGE_PARENT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(WORKER))))


def _env(root: str, display: str | None = None) -> dict:
    """The environment with ``root`` (a checkout) first on PYTHONPATH, so its ``viewer`` runs."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, (root, os.environ.get("PYTHONPATH")))))
    if display:
        env["DISPLAY"] = display
    return env


def _regions(size):
    """(a band through the middle of the 3D view, the status bar's first line) as (x0, y0, x1, y1)
    window rectangles, where the viewer puts them. Small, so each read of the screen is quick."""
    from ...app.ui.layout import LINE_HEIGHT, STATUS_HEIGHT, Layout, default_panel_width

    layout = Layout(size, size, default_panel_width(size[0]), STATUS_HEIGHT)
    x0, y0, x1, y1 = (int(round(v)) for v in layout.view_window_rect)
    middle = (y0 + y1) // 2
    top = size[1] - int(STATUS_HEIGHT)
    return (x0, middle - 24, x1, middle + 24), (0, top, min(size[0], 300), top + LINE_HEIGHT + 6)


def time_render(root: str, scene: str, size, out: str) -> float:
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "viewer", "render", scene, "--size", "x".join(map(str, size)), "-o", out],
        check=True,
        env=_env(root),
        cwd=root,
        stdout=subprocess.DEVNULL,
    )
    return time.perf_counter() - start


def view_steps(root: str, scene: str, size, display: str) -> dict:
    """The viewer's steps in process (startup_worker.py, wrapping ``root``'s code), times from the
    launch, and what the screen showed right after the scene's and the panel's frames."""
    view, status = _regions(size)
    regions = json.dumps(
        {"display": display, "view": view, "status": status, "step": {"view": LIT_STEP, "status": TEXT_STEP}}
    )
    launch = time.time()
    result = subprocess.run(
        [sys.executable, WORKER, repr(launch), scene, "x".join(map(str, size)), regions],
        check=True,
        capture_output=True,
        text=True,
        env=_env(root, display),
        cwd=root,
        timeout=300,
    )
    return json.loads(result.stdout.strip().splitlines()[-1])


def _median(values) -> float | None:
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def _s(value) -> str:
    return "-" if value is None else f"{value:.3f}"


def run(quick: bool, out_dir: str, baseline: str | None = None, rounds: int | None = None) -> int:
    """``python -m viewer bench --study startup``: into OUT_DIR/startup (see the module docstring).
    ``baseline``: another checkout (its kernels built), measured in the same rounds, alternately."""
    from ... import resources
    from ...app.xvfb import private_display
    from ..results import write_text
    from .studies import _startup_phases

    rounds = rounds or (QUICK_ROUNDS if quick else ROUNDS)
    roots = {"now": (PACKAGE_PARENT, resources.asset_path(*SCENE))}
    if baseline:
        base = os.path.abspath(baseline)
        roots["before"] = (base, os.path.join(base, "assets", *SCENE))
    out = os.path.join(out_dir, "startup")
    os.makedirs(out, exist_ok=True)
    png = os.path.join(tempfile.mkdtemp(prefix="startup-"), "render.png")
    load = os.getloadavg()[0]
    renders, steps = ({name: [] for name in roots} for _ in range(2))
    with private_display() as display:
        for _ in range(rounds):  # interleaved: load from other work falls on each alike
            for name, (root, scene) in roots.items():
                renders[name].append(time_render(root, scene, SIZE, png))
                steps[name].append(view_steps(root, scene, SIZE, display))
                last = steps[name][-1]
                print(
                    f"{name}: render {renders[name][-1]:.3f} s | view: scene on screen "
                    f"{last['scene_on_screen']:.3f} s (lit {last['scene_lit']:.2f}), panel on screen "
                    f"{last['panel_on_screen']:.3f} s (text {last['panel_text']:.3f})",
                    flush=True,
                )
    render_phases = [_startup_phases() for _ in range(rounds)]
    size = "x".join(map(str, SIZE))
    lines = [
        f"# Start-up: {SCENE[1]} at {size}, median of {rounds} fresh processes each, interleaved",
        "",
        f"load average {load:.2f} at the start ({os.cpu_count()} cores, shared with other work: "
        "figures from one run, compare ratios)",
        "",
    ]
    summary = {}
    for name in roots:
        render_s = statistics.median(renders[name])
        shown = [s for s in steps[name] if s["scene_lit"] > LIT_SHARE and s["panel_text"] > TEXT_SHARE]
        scene_s = _median(s["scene_on_screen"] for s in shown)
        panel_s = _median(s["panel_on_screen"] for s in shown)
        ratio = scene_s / render_s if scene_s else None
        summary[name] = {
            "render_s": render_s,
            "scene on screen": scene_s,
            "panel on screen": panel_s,
            "ratio": ratio,
            "rounds shown": len(shown),
        }
        lines += [
            f"**{name}** ({roots[name][0]}):",
            "",
            f"- `python -m viewer render {SCENE[1]} --size {size} -o OUT.png`, whole process: {render_s:.3f} s",
            f"- `python -m viewer view {SCENE[1]} --size {size}`: scene on screen {_s(scene_s)} s, "
            f"panel on screen {_s(panel_s)} s ({len(shown)} of {rounds} rounds checked on screen)",
            f"- scene on screen / render: {_s(ratio)}",
            "",
        ]
    lines += [
        "## The viewer's steps (in process, each since the one before, from the launch; medians)",
        "",
        "| step | " + " | ".join(f"{name} s" for name in roots) + " |",
        "|---|" + "---|" * len(roots),
    ]
    names = list(dict.fromkeys(n for name in roots for s in steps[name] for n, _ in s["steps"]))
    for step in names:
        cells = [_s(_median(dict(s["steps"]).get(step) for s in steps[name])) for name in roots]
        lines.append(f"| {step} | " + " | ".join(cells) + " |")
    phase_s = {step: statistics.median(p[step] for p in render_phases) for step in render_phases[0]}
    lines += [
        "",
        "## A render's steps, now (in process, after the interpreter, at the scene's own size; medians)",
        "",
        "| step | s |",
        "|---|---|",
        *(f"| {step} | {v:.3f} |" for step, v in phase_s.items()),
    ]
    text = "\n".join(lines) + "\n"
    write_text(os.path.join(out, "startup.md"), text)
    write_text(
        os.path.join(out, "startup.json"),
        json.dumps(
            {
                "scene": SCENE[1],
                "size": SIZE,
                "rounds": rounds,
                "load_average": load,
                "summary": summary,
                "render_s": renders,
                "view_steps": steps,
                "render_phases": render_phases,
            },
            indent=1,
        ),
    )
    print(text)
    return 0


def main(argv=None) -> int:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument(
        "--rounds", type=int, help=f"fresh processes of each kind (default {ROUNDS}, quick {QUICK_ROUNDS})"
    )
    parser.add_argument("--baseline", help="a checkout of the code before (its kernels built), measured alternately")
    parser.add_argument("--out", default="bench-results")
    args = parser.parse_args(argv)
    return run(args.quick, args.out, baseline=args.baseline, rounds=args.rounds)


if __name__ == "__main__":
    sys.exit(main())
