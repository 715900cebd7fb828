"""Benchmarks: ``python -m viewer bench [--study NAME] [--quick] [--out DIR]``.

Each study is a function ``run(quick: bool, out_dir: str) -> int`` (exit status) that prints
its findings and writes its files under ``out_dir``. Studies are registered by name in
:data:`STUDIES` as ``"module:function"`` (imported only when run, so one study's
dependencies never slow down another), or at run time with :func:`register`.
Results are printed and written down (README), never asserted in tests.
"""

from __future__ import annotations

import importlib
import os
from typing import Callable

from ..errors import ViewerError

STUDIES: dict[str, str | Callable[[bool, str], int]] = {
    "accuracy": "viewer.bench.accuracy:run",      # what accuracy costs in time (issue 5)
    "specialise": "viewer.bench.specialise:run",  # scene-specialised vs uber shader (issue 4)
    "peers": "viewer.bench.peers:run",            # against pyrender and polyscope (issue 7, bench/peers.py)
    "bigmesh": "viewer.bench.bigmesh:run",        # first frame, memory, frame time vs faces, with polyscope
    "distance": "viewer.bench.distance:run",      # lighting error against eye distance (docs/stability.md)
}


def register(name: str, run: str | Callable[[bool, str], int]) -> None:
    """Add a study: ``run`` is a callable or a ``"module:function"`` string."""
    STUDIES[name] = run


def _resolve(entry):
    if callable(entry):
        return entry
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
