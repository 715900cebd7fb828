"""Which implementation of the mesh passes runs: the compiled one (viewer/mesh/_mesh_kernels/*.c,
built by setup.py where a C compiler is found) or the NumPy one (viewer/mesh/kernels_numpy.py),
the same functions with the same results, several times slower on a big mesh.

``VIEWER_KERNELS`` chooses: ``auto`` (the default: the compiled passes where they are built,
else NumPy), ``c`` (the compiled passes or an ImportError saying how to build them) or
``numpy``. A big mesh on the NumPy passes says so once, on stderr (:func:`note_big_mesh`).
"""

from __future__ import annotations

import os
import sys
from types import ModuleType

KERNELS_VARIABLE = "VIEWER_KERNELS"
CHOICES = ("auto", "c", "numpy")
# A mesh with this many faces or more takes long enough on the NumPy passes to be told why.
SLOW_PATH_NOTICE_FACES = 262_144
_noticed: set[str] = set()


def load(choice: str | None = None) -> ModuleType:
    """The kernels module for ``choice`` (default: $VIEWER_KERNELS, else ``auto``)."""
    choice = (os.environ.get(KERNELS_VARIABLE) or "auto") if choice is None else choice
    if choice not in CHOICES:
        raise ValueError(f"{KERNELS_VARIABLE}={choice!r}: expected one of {', '.join(CHOICES)}")
    if choice != "numpy":
        try:
            from . import _mesh_kernels

            return _mesh_kernels
        except ImportError as error:
            if choice == "c":
                raise ImportError(
                    f"{KERNELS_VARIABLE}=c but viewer.mesh._mesh_kernels (viewer/mesh/_mesh_kernels/*.c) is "
                    "not built: `pip install .` with a C compiler and Python's headers"
                ) from error
    from . import kernels_numpy

    return kernels_numpy


def name(kernels: ModuleType) -> str:
    """``"c"`` or ``"numpy"``: what --info and the benchmarks call the passes in use."""
    return "numpy" if kernels.__name__.endswith(".kernels_numpy") else "c"


def note_big_mesh(kernels: ModuleType, faces: int) -> None:
    """One line on stderr, once a process, when a mesh of SLOW_PATH_NOTICE_FACES or more runs
    on the NumPy passes."""
    if faces < SLOW_PATH_NOTICE_FACES or name(kernels) != "numpy" or "numpy" in _noticed:
        return
    _noticed.add("numpy")
    why = (
        "VIEWER_KERNELS=numpy"
        if os.environ.get(KERNELS_VARIABLE) == "numpy"
        else "viewer.mesh._mesh_kernels is not built"
    )
    print(
        f"viewer: {faces} faces on the NumPy mesh passes ({why}); an install with a C compiler "
        "prepares big meshes several times faster",
        file=sys.stderr,
    )
