"""Measures the frame that shows an object's k_s crossing zero (docs/viewer.md, "Variants one
click away"), as tests/test_variant_prewarm_window.py drives it: diffuse_only.toml in a
window under a private Xvfb, Mesa's disk shader cache off, the loop idle until the prewarmer
is done, then under continuous redraw the sphere's k_s typed 0 -> 0.1 (and back to 0).

    .venv/bin/python tests/measure_variant_crossing.py [--runs 3]

Prints per run, with the objects' pre-warm on and off, the crossing frame's time, the
programs it compiled and the median of the 24 frames around it; then the medians.
"""

from __future__ import annotations

import argparse
import os
import statistics

import pytest
from test_variant_prewarm_window import WINDOW, cross_zero

from app_harness import session


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    os.environ["MESA_SHADER_CACHE_DISABLE"] = "true"  # as the test: the compile a first use costs
    results = {True: [], False: []}
    with session(WINDOW) as bench:
        for run in range(args.runs):
            for warmed in (True, False):
                with pytest.MonkeyPatch.context() as mp:
                    _, log = cross_zero(bench, mp, objects_warmed=warmed, back=warmed)
                up = log.crossing(True)
                ms, _, compiled = log.rows[up]
                results[warmed].append((ms, log.around(up), compiled))
                print(
                    f"run {run + 1}, objects pre-warmed {'on ' if warmed else 'off'}: k_s 0 -> 0.1 frame "
                    f"{ms:.1f} ms ({compiled} programs compiled), median of the frames around it "
                    f"{log.around(up):.1f} ms"
                    + (f"; 0.1 -> 0 frame {log.rows[log.crossing(False)][0]:.1f} ms" if warmed else "")
                )
        view = bench.app.area.view_size
    for warmed, rows in results.items():
        print(
            f"pre-warm {'on ' if warmed else 'off'} (window {WINDOW[0]}x{WINDOW[1]}, view {view[0]}x{view[1]}): "
            f"crossing frame median {statistics.median(r[0] for r in rows):.1f} ms, frames around it median "
            f"{statistics.median(r[1] for r in rows):.1f} ms, programs compiled in it {sum(r[2] for r in rows)}"
        )
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
