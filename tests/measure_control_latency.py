"""Measures the shader playground's reload-to-new-control latency (docs/viewer.md, "Your own
shader"): in the app's own event loop on a window under a private Xvfb, a save of mesh.frag
that declares a new uniform with a `// range` hint, to the first frame whose panel holds
its control. It lives beside the tests because it drives the window as they do.

    .venv/bin/python tests/measure_control_latency.py [--saves 20] [--size 1240x640] [--idle 3]

Prints per save the seconds from the write to the reload finished (watcher + compile +
link) and to the frame showing the control, then the medians and the longest. Between
saves the loop runs idle for --idle seconds, so the prewarmer has compiled the other
variants again (a save during one of its steps waits for that compile: --idle 0 shows it).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from test_playground_window import open_playground, with_factor

from app_harness import session


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--saves", type=int, default=20)
    parser.add_argument("--size", default="1240x640")
    parser.add_argument("--idle", type=float, default=3.0, help="seconds of the app's loop between saves")
    args = parser.parse_args()
    size = tuple(int(v) for v in args.size.split("x"))
    reloads, controls, frames = [], [], []
    with session(size) as bench, tempfile.TemporaryDirectory() as tmp:
        app, frag, _, _ = open_playground(bench, Path(tmp), None)
        bench.run_loop(timeout=args.idle)
        view = app.area.view_size
        for k in range(args.saves):
            name = f"u_gain_{k}"
            attempts, first = app.reloader.attempts, app.clock.frames
            written = time.perf_counter()
            frag.write_text(with_factor(f"uniform float {name} = 1.0; // range 0 4", name))
            bench.run_loop(until=lambda name=name: f"uniforms.{name}" in app.panel.rects, timeout=10.0)
            shown = time.perf_counter()
            assert f"uniforms.{name}" in app.panel.rects, f"no control for {name}"
            event = next(e for e in reversed(app.reloader.history) if e.swapped)
            assert app.reloader.attempts > attempts
            reloads.append(event.at - written)
            controls.append(shown - written)
            frames.append(app.clock.frames - first)
            print(
                f"save {k + 1}: reload done {reloads[-1] * 1e3:.0f} ms, control shown {controls[-1] * 1e3:.0f} ms "
                f"({frames[-1]} frames)"
            )
            bench.run_loop(timeout=args.idle)  # idle: the prewarmer compiles the other variants again
    print(
        f"{args.saves} saves, window {size[0]}x{size[1]}, view {view[0]}x{view[1]}: "
        f"median reload done {statistics.median(reloads) * 1e3:.0f} ms, "
        f"median control shown {statistics.median(controls) * 1e3:.0f} ms (longest {max(controls) * 1e3:.0f} ms), "
        f"median {statistics.median(frames):.0f} frames"
    )


if __name__ == "__main__":
    main()
