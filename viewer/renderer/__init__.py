"""The OpenGL renderer: takes a context and a target, never creates a window.

    programs.py    the program table, program_sources, ProgramCache
    uniforms.py    the std140 blocks as NumPy structured dtypes, and their packing
    draw.py        Renderer: a Scene into any framebuffer (forward, or deferred through a G-buffer)
    frame_plan.py  one frame's plan (programs, packed blocks, draw state) and the per-object draw loop
    variants.py    which program draws each part: its own variant ("object") or the scene's ("scene")
    deferred.py    deferred shading: the G-buffers and the full-screen lighting pass
    headless.py    HeadlessRenderer (an EGL context, float32 targets, arrays back) and render
    gl_helpers.py  the full-screen triangle, float32 targets, releasing framebuffers safely
    policy.py      RenderPolicy: every speed decision, chosen from GL_RENDERER or VIEWER_POLICY
    trials.py      timing a big mesh's first exact draws both ways: where the covering pass pays

The GL-free mesh analysis the renderer uses (welding, closed meshes, triangle order) is
:mod:`viewer.mesh.analysis`.
"""

from __future__ import annotations

from .draw import Renderer
from .headless import HeadlessRenderer, render
from .policy import HARDWARE, SOFTWARE, RenderPolicy, choose_policy
from .programs import ProgramCache

__all__ = [
    "Renderer",
    "HeadlessRenderer",
    "ProgramCache",
    "RenderPolicy",
    "SOFTWARE",
    "HARDWARE",
    "choose_policy",
    "render",
]
