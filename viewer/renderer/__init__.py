"""The OpenGL renderer: takes a context and a target, never creates a window.

    draw.py      Renderer: a Scene into any framebuffer of a moderngl context
                 (forward, or deferred through a G-buffer)

:class:`Renderer` draws a :class:`~viewer.scene.Scene` into any framebuffer of a
moderngl context. :class:`HeadlessRenderer` owns an EGL context and a float32 RGBA
target and returns the contract's (H, W, 4) arrays.
"""

from __future__ import annotations

from .draw import Renderer
from .headless import HeadlessRenderer, render
from .programs import ProgramCache

__all__ = ["Renderer", "HeadlessRenderer", "ProgramCache", "render"]
