"""Real-time Phong / Blinn-Phong shading viewer with a float64 NumPy reference.

    import viewer
    scene = viewer.load_scene("scene.toml")
    img = viewer.render(scene, size=(w, h))          # headless OpenGL (EGL)
    with viewer.HeadlessRenderer(size=(w, h)) as r:
        img = r.render(scene)
    ref = viewer.reference.render(scene, size=(w, h))
    viewer.save_scene(scene, "out.toml")            # TOML that loads back equal

    viewer.show(x)                                   # the interactive window; returns when closed

x may be a Scene, a scene path, a mesh path, a trimesh.Trimesh / trimesh.Scene, or
(vertices, faces[, normals, colours]) arrays (viewer/inputs.py); a bare mesh gets a framing
camera and a default light rig. Images are float32 (H, W, 4): linear radiance L_e and
alpha = coverage, row 0 on top.
"""

from __future__ import annotations

import importlib

from .errors import ContextError, MeshError, SceneError, ShaderError, ViewerError

__all__ = ["load_scene", "scene_from_dict", "save_scene", "render", "show", "HeadlessRenderer", "reference",
           "Scene", "SceneObject", "Material", "Light", "Camera",
           "Features", "derive_features", "SceneError", "MeshError", "ShaderError", "ContextError",
           "ViewerError"]
__version__ = "0.1.0"

# Everything else loads on first use: `import viewer` stays fast, and `python -m viewer render`
# starts its EGL context before NumPy loads (viewer/cli.py). The module each name comes from:
_LAZY = {"load_scene": "scene", "scene_from_dict": "scene", "Scene": "scene", "SceneObject": "scene",
         "Material": "scene", "Light": "scene", "Camera": "scene",
         "Features": "features", "derive_features": "features",
         "render": "renderer", "HeadlessRenderer": "renderer",  # moderngl
         "save_scene": "scene_save"}                          # tomlkit
# Submodules reachable as attributes of a bare `import viewer`: the reference, and those the
# names above used to load with it.
_SUBMODULES = ("reference", "scene", "features", "meshes", "surface", "textures", "rules", "transforms")


def show(x, shader_dir: str | None = None, size=None) -> int:
    """Open the interactive viewer on ``x`` (anything :func:`viewer.render` accepts) and
    return when its window closes. Needs a display; raises ViewerError without one."""
    from .app import run_viewer

    return run_viewer(x, shader_dir=shader_dir, size=size)


def __getattr__(name):
    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    if name in _SUBMODULES:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'viewer' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
