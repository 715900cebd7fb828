"""Benchmarks: ``python -m viewer bench [--study NAME] [--quick] [--out DIR]``.

Each study is a function ``run(quick: bool, out_dir: str) -> int`` (exit status) that prints
its findings and writes its files under ``out_dir``. Studies are registered by name in
:data:`STUDIES` as ``"module:function"``, imported only when run, so one study's
dependencies never slow down another. Results are printed and written down (docs/), never
asserted in tests.
"""

from __future__ import annotations

import importlib
import os

from ..errors import ViewerError

STUDIES: dict[str, str] = {
    "accuracy": "viewer.bench.accuracy.study:run",  # what accuracy costs in time (docs/accuracy.md)
    "specialise": "viewer.bench.specialise:run",  # scene-specialised vs uber shader (docs/specialisation.md)
    # speed (docs/speed.md): all six below, or one of them
    "speed": "viewer.bench.speed.studies:run_all",
    "peers": "viewer.bench.speed.studies:run_peers",  # against pyrender and polyscope
    "overhead": "viewer.bench.speed.studies:run_overhead",  # Python's share of a frame
    "breakdown": "viewer.bench.speed.studies:run_breakdown",  # where a frame's time goes
    "render-startup": "viewer.bench.speed.studies:run_startup",  # `python -m viewer render`, whole process
    "ablation": "viewer.bench.speed.studies:run_ablation",  # each speed-up switched off in turn
    "scaling": "viewer.bench.speed.studies:run_scaling",  # triangles, pixels, lights
    "stability": "viewer.bench.stability:run",  # float32 lighting error on the GPU (docs/stability.md)
    "reference-time": "viewer.bench.reference_time:run",  # the NumPy reference's frame time (docs/accuracy.md)
    "reload": "viewer.bench.reload:run",  # hot-reload latency in a window (docs/viewer.md)
    "distance": "viewer.bench.distance:run",  # lighting error against eye distance (docs/stability.md)
    "startup": "viewer.bench.speed.startup:run",  # the viewer's scene on screen vs a render (docs/viewer.md)
    "bigmesh": "viewer.bench.speed.bigmesh:run",  # first frame, memory, frames vs faces, with polyscope (docs/speed.md)
}


def _resolve(entry: str):
    module, _, function = entry.partition(":")
    return getattr(importlib.import_module(module), function)


def run_bench(study: str = "accuracy", quick: bool = False, out_dir: str = "bench-results") -> int:
    """Run the study named ``study`` into ``out_dir`` (created if missing); its exit status."""
    entry = STUDIES.get(study)
    if entry is None:
        raise ViewerError(f"--study {study}: unknown study; choose from {', '.join(sorted(STUDIES))}")
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise ViewerError(f"--out {out_dir}: exists and is not a directory")
    try:
        os.makedirs(out_dir, exist_ok=True)
    except OSError as exc:
        raise ViewerError(f"--out {out_dir}: cannot create the directory ({exc.strerror or exc})") from None
    return _resolve(entry)(quick, out_dir)
