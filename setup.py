"""The one compiled module, viewer.mesh._mesh_kernels (the O(n) passes over a big mesh); everything
else about the package is in pyproject.toml."""

from setuptools import Extension, setup

setup(ext_modules=[Extension(
    "viewer.mesh._mesh_kernels",
    [f"viewer/mesh/_mesh_kernels/{name}.c" for name in ("module", "normals", "closed", "order", "obj", "coverage")],
    depends=["viewer/mesh/_mesh_kernels/kernels.h"],
    # -O3: its unrolled loops take a third off the normals pass here (bit-identical results).
    # No fused multiply-adds: the normals round the same on every machine (x86-64, aarch64).
    # Hidden symbols: the passes' names cannot clash with another library's in the process.
    # -pthread: the coverage pass runs in two threads.
    extra_compile_args=["-O3", "-ffp-contract=off", "-fvisibility=hidden", "-pthread"],
    extra_link_args=["-pthread"],
)])
