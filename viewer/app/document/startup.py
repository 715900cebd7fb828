"""Opening the window on a file at once: what is cheap to check is checked before the window
opens (a bad scene file still ends the command with its one line), the meshes are read in
the background through the window's own loading path (:mod:`viewer.app.document.loading`, with its
progress bar), and meanwhile the window shows a placeholder.

The placeholder is the scene file's own scene without its objects: the file's background,
camera and lights, so the view the user waits in is the one the scene appears in (a mesh
file gets an empty scene with the default light rig). Not the default scene: something
drawn that is not the user's file would pass for it, in the window and in a screenshot.
"""

from __future__ import annotations

import copy
import os

from ...errors import MeshError
from ...inputs import DEFAULT_LIGHT_RIG
from ...io.scene_load import load_scene
from ...io.scene_meshes import mesh_field_error
from ...mesh.meshes import check_mesh_path, load_mesh
from ...scene import Scene
from .loading import LoadJob, load_kind


def check_scene_file(path: str) -> Scene:
    """The scene file at ``path`` validated as far as it is cheap: the TOML, every field,
    each mesh file's presence and format, built-in mesh names. Raises the SceneError that
    :func:`~viewer.io.scene_load.load_scene` gives for the same fault; no mesh file is read."""
    scene = load_scene(path, load_meshes=False)
    base = os.path.dirname(os.path.abspath(path))
    for index, obj in enumerate(scene.objects):
        try:
            if obj.mesh.startswith("builtin:"):
                load_mesh(obj.mesh, base, obj.smooth, where=path)  # generated, small: its name is checked
            else:
                check_mesh_path(obj.mesh, base)
        except MeshError as exc:
            raise mesh_field_error(exc, path, f"objects[{index}].mesh") from None
    return scene


def placeholder_of(scene: Scene) -> Scene:
    """``scene`` without its objects: what the window shows while they load."""
    placeholder = scene.copy()
    placeholder.objects = []
    return placeholder


def start_loading(source) -> tuple[Scene, LoadJob] | None:
    """For a window opening on file ``source``: (placeholder, the LoadJob reading the file,
    started now so it reads while the window opens). None if ``source`` is not a scene or
    mesh path (it is then loaded as before the window). Raises for a fault found cheaply."""
    if not isinstance(source, (str, os.PathLike)):
        return None
    path = os.fspath(source)
    kind = load_kind(path)
    if kind == "scene":
        scene = check_scene_file(path)
        return placeholder_of(scene), LoadJob("scene", path)
    if kind == "mesh":
        path = os.path.abspath(path)
        check_mesh_path(path, ".")
        return Scene(objects=[], lights=copy.deepcopy(list(DEFAULT_LIGHT_RIG))), LoadJob("mesh scene", path)
    return None
