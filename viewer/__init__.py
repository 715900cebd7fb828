"""Real-time Phong / Blinn-Phong shading viewer with a float64 NumPy reference.

    import viewer
    scene = viewer.load_scene("scene.toml")
    img = viewer.render(scene, size=(w, h))          # headless OpenGL (EGL)
    with viewer.HeadlessRenderer(size=(w, h)) as r:
        img = r.render(scene)
    ref = viewer.reference.render(scene, size=(w, h))
    viewer.save_scene(scene, "out.toml")            # TOML that loads back equal

    viewer.show(x)                                   # the interactive window; returns None when closed
    h = viewer.show(x, block=False)                  # returns at once: h.update(scene), h.screenshot(path),
                                                     # h.close(), h.wait() (viewer/api/windows.py)
    scene = viewer.Scene()                           # built in code, checked as files are
    obj = scene.add_mesh("builtin:torus", kd=0.5, scale=2.0); scene.add_light("point"); scene.frame()
    rgba8 = viewer.to_srgb8(img)                     # the PNG's 8-bit pixels, alpha = coverage

x may be a Scene, a scene path, a mesh path, a trimesh.Trimesh / trimesh.Scene, or
(vertices, faces[, normals, colours]) arrays (viewer/inputs.py); a bare mesh gets a framing
camera and a default light rig. Images are float32 (H, W, 4): linear radiance L_e and
alpha = coverage, row 0 on top.
"""

from __future__ import annotations

from .api import build  # noqa: F401  (Scene.add_mesh, add_light, frame)
from .api.windows import ShowHandle, show
from .errors import ContextError, MeshError, SceneError, ShaderError, ViewerError
from .features import Features, derive_features
from .io.scene_load import load_scene, scene_from_dict
from .scene import Camera, Light, Material, Scene, SceneObject

__all__ = [
    "load_scene",
    "scene_from_dict",
    "save_scene",
    "render",
    "show",
    "ShowHandle",
    "HeadlessRenderer",
    "reference",
    "to_srgb8",
    "Scene",
    "SceneObject",
    "Material",
    "Light",
    "Camera",
    "Features",
    "derive_features",
    "SceneError",
    "MeshError",
    "ShaderError",
    "ContextError",
    "ViewerError",
]
__version__ = "0.1.0"  # the package's version (pyproject.toml reads it from here)


def __getattr__(name):
    # moderngl, the reference and tomlkit load on first use, so `import viewer` stays fast.
    if name == "render":
        from .api.one_shot import render

        return render
    if name == "HeadlessRenderer":
        from .renderer import HeadlessRenderer

        return HeadlessRenderer
    if name == "to_srgb8":
        from .io.images import to_srgb8

        return to_srgb8
    if name == "save_scene":  # tomlkit loads when a scene is first saved
        from .io.scene_save import save_scene

        return save_scene
    if name == "reference":
        import importlib

        return importlib.import_module(".reference", __name__)
    raise AttributeError(f"module 'viewer' has no attribute {name!r}")
