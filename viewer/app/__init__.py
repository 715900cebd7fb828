"""The desktop viewer (glfw window + imgui control panel). Input and UI only:
rendering is :class:`viewer.renderer.Renderer`, scenes are :mod:`viewer.scene`."""

from __future__ import annotations

import os

from ..errors import ViewerError


class NoDisplayError(ViewerError):
    pass


def require_display() -> None:
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise NoDisplayError(
            "no display found (DISPLAY is not set): the viewer needs a window; "
            "for headless images use: python -m viewer render SCENE -o OUT.png"
        )


def run_viewer(scene_path=None, shader_dir=None, size=None) -> int:
    """Open the window on ``scene_path``: a scene path, or anything viewer.inputs.as_scene
    accepts (a Scene, a mesh path, a trimesh object, arrays); None: the default scene."""
    require_display()
    from .window import run

    return run(scene_path, shader_dir=shader_dir, size=size)
