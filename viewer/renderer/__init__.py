"""The OpenGL renderer: takes a context and a target, never creates a window.

    programs.py    the program table, program_sources, ProgramCache
    uniforms.py    the std140 blocks as NumPy structured dtypes, and their packing
    draw.py        Renderer: a Scene into any framebuffer (forward, or deferred through a G-buffer)
    headless.py    HeadlessRenderer (an EGL context, float32 targets, arrays back) and render
    gl_helpers.py  the full-screen triangle, float32 targets, releasing framebuffers safely

The GL-free mesh analysis the renderer uses (welding, closed meshes, triangle order) is
:mod:`viewer.mesh.analysis`.
"""

from __future__ import annotations

from .draw import Renderer
from .headless import HeadlessRenderer, render
from .programs import ProgramCache

__all__ = ["Renderer", "HeadlessRenderer", "ProgramCache", "render"]
