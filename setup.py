"""The one compiled module, viewer._mesh_kernels (the O(n) passes over a big mesh); everything
else about the package is in pyproject.toml."""

from setuptools import Extension, setup

setup(ext_modules=[Extension(
    "viewer._mesh_kernels", ["viewer/_mesh_kernels.c"],
    # -O3: its unrolled loops take a third off the normals pass here (bit-identical results).
    # No fused multiply-adds: the normals round the same on every machine (x86-64, aarch64).
    extra_compile_args=["-O3", "-ffp-contract=off"],
)])
