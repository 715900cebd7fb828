"""``python -m viewer bench --study peers``: runs ``bench/peers.py`` of a source checkout.

The peers (pyrender, polyscope) are never project dependencies, so their benchmark is a
plain script beside the package (see its docstring for the separate virtual environment);
this study only forwards to it, in a subprocess, writing into ``out_dir``/peers.
"""

from __future__ import annotations

import os
import subprocess
import sys

from ..errors import ViewerError

SCRIPT = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                      "bench", "peers.py")


def run(quick: bool, out_dir: str) -> int:
    """Exit status of ``bench/peers.py [--quick] --out OUT_DIR/peers``."""
    if not os.path.isfile(SCRIPT):
        raise ViewerError(f"--study peers: {SCRIPT} not found; it runs from a source checkout")
    root = os.path.dirname(os.path.dirname(SCRIPT))
    env = dict(os.environ, PYTHONPATH=root + os.pathsep + os.environ.get("PYTHONPATH", ""))
    args = [sys.executable, SCRIPT, "--out", os.path.join(out_dir, "peers")] + (["--quick"] if quick else [])
    return subprocess.call(args, env=env)
