"""The one compiled module, viewer.mesh._mesh_kernels (the O(n) passes over a big mesh), built where
a C compiler is found; everything else about the package is in pyproject.toml.

The module is an accelerator: without it viewer/mesh/kernels_numpy.py gives the same results,
slower. So a failed compile (no compiler, no Python headers, CC pointing nowhere) warns and
leaves a pure-Python install, unless VIEWER_BUILD_EXTENSION=1 asks for the module (the wheel
builds: a wheel without it would be a slow one). VIEWER_BUILD_EXTENSION=0 skips the compile.
It uses only Python's limited API (3.11): one abi3 wheel per platform serves every later Python.
"""

import os

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

BUILD_VARIABLE = "VIEWER_BUILD_EXTENSION"
LIMITED_API = "0x030B0000"  # Python 3.11, the oldest the project supports


class OptionalBuildExt(build_ext):
    """Compiler flags per compiler family; a failed compile is a warning unless the module is
    required ($VIEWER_BUILD_EXTENSION=1)."""

    def build_extension(self, ext):
        if self.compiler.compiler_type == "msvc":
            # /fp:precise: no contractions into fused multiply-adds (the normals round the same
            # everywhere); /O2 the optimised build.
            ext.extra_compile_args = ["/O2", "/fp:precise"]
        else:
            # -O3: its unrolled loops take a third off the normals pass (bit-identical results).
            # No fused multiply-adds: the normals round the same on every machine (x86-64, aarch64).
            # Hidden symbols: the passes' names cannot clash with another library's in the process.
            # -pthread: the coverage pass runs in two threads (kernels.h's thread shim).
            ext.extra_compile_args = ["-O3", "-ffp-contract=off", "-fvisibility=hidden", "-pthread"]
            ext.extra_link_args = ["-pthread"]
        if os.environ.get(BUILD_VARIABLE) == "1":
            return super().build_extension(ext)
        try:
            super().build_extension(ext)
        except Exception as error:  # CompileError, LinkError, an absent compiler (ExecError, OSError)
            self.warn(
                f"viewer.mesh._mesh_kernels was not compiled ({type(error).__name__}: {error}); the viewer "
                "uses its NumPy passes, the same results, slower on big meshes. Set "
                f"{BUILD_VARIABLE}=1 to make this an error."
            )

    def run(self):
        if os.environ.get(BUILD_VARIABLE) == "0":
            self.warn(f"{BUILD_VARIABLE}=0: viewer.mesh._mesh_kernels not compiled; the viewer uses its NumPy passes")
            return
        super().run()


setup(
    ext_modules=[
        Extension(
            "viewer.mesh._mesh_kernels",
            [
                f"viewer/mesh/_mesh_kernels/{name}.c"
                for name in ("module", "normals", "closed", "order", "obj", "coverage")
            ],
            depends=["viewer/mesh/_mesh_kernels/kernels.h"],
            define_macros=[("Py_LIMITED_API", LIMITED_API)],
            py_limited_api=True,
        )
    ],
    cmdclass={"build_ext": OptionalBuildExt},
    options={"bdist_wheel": {"py_limited_api": "cp311"}},
)
