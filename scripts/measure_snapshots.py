"""What a viewer_snapshot baseline weighs and what a snapshot costs (docs/snapshots.md).

    .venv/bin/python scripts/measure_snapshots.py [--size 320x240] [--repeat 5]

For every shipped scene: the .npz size of the frame as the plugin stores it (byte planes)
and as a plain float32 array; the medians of the render alone and of the plugin's overhead
per snapshot: reading a baseline (viewer/api/snapshot_files.py) and comparing
(viewer/api/snapshot_compare.py), on one headless context.
"""

from __future__ import annotations

import argparse
import glob
import io
import os
import statistics
import time

import numpy as np

from viewer.api.one_shot import prepare
from viewer.api.snapshot import Limits, compare, read_baseline, write_baseline
from viewer.reference.tolerance import frame_tolerance
from viewer.renderer import HeadlessRenderer
from viewer.resources import asset_path


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--size", default="320x240")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--tmp", default="/tmp")
    args = parser.parse_args()
    size = tuple(int(s) for s in args.size.split("x"))
    renderer = HeadlessRenderer()
    stored, plain, renders, reads, same, other = [], [], [], [], [], []
    try:
        for path in sorted(glob.glob(os.path.join(asset_path("scenes"), "*.toml"))):
            scene, features = prepare(path, size)
            image = renderer.render(scene, size=size, features=features)
            baseline = os.path.join(args.tmp, "measure_snapshot.npz")
            write_baseline(baseline, image)
            buffer = io.BytesIO()
            np.savez_compressed(buffer, image=image)
            stored.append(os.path.getsize(baseline))
            plain.append(len(buffer.getvalue()))
            # another driver's frame: every radiance off by a few float32 roundings (the full comparison)
            moved = image.copy()
            moved[..., :3] *= np.float32(1 + 1e-6)
            for _ in range(args.repeat):
                start = time.perf_counter()
                renderer.render(scene, size=size, features=features)
                renders.append(time.perf_counter() - start)
                start = time.perf_counter()
                expected = read_baseline(baseline)
                reads.append(time.perf_counter() - start)
                for frame, times in ((image, same), (moved, other)):
                    start = time.perf_counter()
                    assert compare(frame, expected, Limits(), frame_tolerance(scene)).passed
                    times.append(time.perf_counter() - start)
            print(f"{os.path.basename(path):28s} {stored[-1] / 1024:7.1f} KiB ({plain[-1] / 1024:7.1f} KiB plain)")
    finally:
        renderer.release()
    ms = lambda values: f"{statistics.median(values) * 1e3:.1f} ms"  # noqa: E731
    print(
        f"baseline per {size[0]}x{size[1]} frame: median {statistics.median(stored) / 1024:.0f} KiB, "
        f"max {max(stored) / 1024:.0f} KiB (plain float32 .npz: {statistics.median(plain) / 1024:.0f} / "
        f"{max(plain) / 1024:.0f} KiB)"
    )
    print(f"render median {ms(renders)}; read baseline median {ms(reads)}")
    print(
        f"overhead per snapshot (read + compare), medians: the baseline's own frame {ms([r + c for r, c in zip(reads, same)])}"
        f" (compare {ms(same)}); every pixel differing {ms([r + c for r, c in zip(reads, other)])} (compare {ms(other)})"
    )


if __name__ == "__main__":
    main()
