"""What a surface is made of: a :class:`Material` (factors, maps, vertex colours) and a
:class:`Part` (one material's triangles of an object whose materials come from its file).
Plain data shared by the scene (viewer/scene.py) and the file readers (viewer/io/materials.py).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from . import rules
from .io.textures import MAP_NAMES, Texture
from .mesh.meshes import Mesh
from .rules import Checked

RGB = tuple[float, float, float]


@dataclass
class Material(Checked):
    """k_a, k_d, k_s, shininess; optionally maps that multiply them (k_d = kd kd_map(uv) and
    so on, viewer/io/textures.py) and ``vertex_colors``: k_d also times the mesh's vertex colours.
    Checked by the rules of a scene file's [objects.material] (viewer/rules.py): a colour is
    a number or [r, g, b], ``Material(kd=0.5)`` is kd (0.5, 0.5, 0.5)."""

    FIELD_RULES = {
        "ka": rules.color,
        "kd": rules.color,
        "ks": rules.color,
        "shininess": rules.shininess,
        "vertex_colors": rules.boolean,
    }

    ka: RGB = (1.0, 1.0, 1.0)
    kd: RGB = (0.8, 0.8, 0.8)
    ks: RGB = (0.5, 0.5, 0.5)
    shininess: float = 32.0
    kd_map: Texture | None = None
    ks_map: Texture | None = None
    shininess_map: Texture | None = None
    vertex_colors: bool = False

    def maps(self) -> dict[str, Texture]:
        """name ("kd", "ks", "shininess") -> Texture, for the maps this material has."""
        return {name: getattr(self, f"{name}_map") for name in MAP_NAMES if getattr(self, f"{name}_map") is not None}

    def overridden(self, scene_material: Material, fields) -> Material:
        """This material with ``fields`` taken from ``scene_material``; a field given replaces
        the file's value and its map (k_d: the vertex colours too)."""
        changes = {name: getattr(scene_material, name) for name in fields}
        for name in fields:
            if name in MAP_NAMES:
                changes[f"{name}_map"] = None
        if "kd" in fields:
            changes["vertex_colors"] = False
        return replace(self, **changes)


@dataclass
class Part:
    """One material's triangles of an object whose materials come from its file."""

    geometry: Mesh
    material: Material
    name: str = ""


def part_keys(parts) -> list[str]:
    """How [objects.parts.KEY] names each part: its material's name in the file where that is
    given, unique and not a number; else its 1-based position among the parts."""
    names = [p.name for p in parts]
    return [
        name if name and names.count(name) == 1 and not name.isdigit() else str(k + 1) for k, name in enumerate(names)
    ]
