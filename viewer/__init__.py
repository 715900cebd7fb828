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

from .errors import ContextError, MeshError, SceneError, ShaderError, ViewerError
from .features import Features, derive_features
from .scene import Camera, Light, Material, Scene, SceneObject, load_scene, scene_from_dict

__all__ = ["load_scene", "scene_from_dict", "save_scene", "render", "show", "HeadlessRenderer", "reference",
           "Scene", "SceneObject", "Material", "Light", "Camera",
           "Features", "derive_features", "SceneError", "MeshError", "ShaderError", "ContextError",
           "ViewerError"]
__version__ = "0.1.0"


def show(x, shader_dir: str | None = None, size=None) -> int:
    """Open the interactive viewer on ``x`` (anything :func:`viewer.render` accepts) and
    return when its window closes. Needs a display; raises ViewerError without one."""
    from .app import run_viewer

    return run_viewer(x, shader_dir=shader_dir, size=size)


def __getattr__(name):
    # moderngl, the reference and tomlkit load on first use, so `import viewer` stays fast.
    if name in ("render", "HeadlessRenderer"):
        from . import renderer

        return getattr(renderer, name)
    if name == "save_scene":  # tomlkit loads when a scene is first saved
        from .io.scene_save import save_scene

        return save_scene
    if name == "reference":
        import importlib

        return importlib.import_module(".reference", __name__)
    raise AttributeError(f"module 'viewer' has no attribute {name!r}")
