"""A scene object's geometry, read from its ``mesh`` field: the mesh (and with
``materials = "file"`` its parts) loaded into the object, built again with other normals,
and a mesh's fault reported as the scene field's."""

from __future__ import annotations

from ..errors import MeshError, SceneError
from ..mesh.meshes import load_mesh
from ..scene import SceneObject


def mesh_field_error(exc: MeshError, file: str | None, field: str) -> SceneError:
    """A mesh's fault as the scene's: naming the scene field too, so the user knows which
    object's mesh failed."""
    detail = exc.message if exc.file in (None, file) else f"{exc.file}: {exc.message}"
    return SceneError(file, field, detail)


def resolve_geometry(obj: SceneObject, base_dir: str, where: str | None = None) -> None:
    """Load ``obj.mesh`` into ``obj.geometry`` (and, with ``materials = "file"``, its parts)."""
    if obj.materials == "file" and not obj.mesh.startswith("builtin:"):
        from .materials import load_file_parts  # (and the OBJ/MTL readers) only where a file's materials are used

        obj.geometry, obj.parts = load_file_parts(obj.mesh, base_dir, obj.smooth, where)
    else:
        obj.geometry, obj.parts = load_mesh(obj.mesh, base_dir, obj.smooth, where=where), []


def set_smooth(obj: SceneObject, smooth: bool) -> None:
    """Give ``obj`` smooth (averaged) or flat vertex normals: its mesh is built again, from its
    file (cached readers) or, for a mesh only in memory, from the arrays it was made of."""
    if obj.smooth == smooth and obj.geometry is not None:
        return
    if obj.rebuild is not None:
        obj.geometry, obj.parts = obj.rebuild(smooth)
    else:
        again = SceneObject(mesh=obj.mesh_file or obj.mesh, smooth=smooth, materials=obj.materials)
        resolve_geometry(again, ".")
        obj.geometry, obj.parts = again.geometry, again.parts
    obj.smooth = smooth
