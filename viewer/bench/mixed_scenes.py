"""Mixed scenes: objects whose materials call for different effects (issue 30).

Under ``specialise="scene"`` one shiny object compiles the specular lobe into every
object's draw and one textured object the map sampling into all; under ``"object"`` each
is drawn with its own variant. The specialise study (viewer/bench/specialise.py) times
these scenes both ways; tests/test_variants.py checks both ways draw the same pixels.
"""

from __future__ import annotations

import math

from .. import resources
from ..io.scene_load import scene_from_dict
from ..scene import Scene

THREE_LIGHTS = [
    {"type": "point", "position": [-3.0, 4.0, 4.0], "color": [1.0, 0.95, 0.9]},
    {"type": "point", "position": [3.0, 3.0, 2.0], "color": [0.5, 0.6, 0.8]},
    {"type": "directional", "direction": [0.3, -1.0, -0.4], "color": [0.3, 0.3, 0.25]},
]
MATTE = {"kd": [0.6, 0.55, 0.5], "ks": 0.0}
SHINY = {"kd": [0.7, 0.2, 0.2], "ks": 0.6, "shininess": 48.0}


def plane_and_sphere(size=(1024, 768)) -> Scene:
    """The issue's scene: a large diffuse plane (k_s = 0) filling most of the frame, a small
    shiny sphere on it, three lights (two point, one directional)."""
    return scene_from_dict(
        {
            "render": {"size": list(size)},
            "camera": {"eye": [0.0, 2.2, 3.2], "target": [0.0, 0.0, 0.0], "fov_y": 50.0},
            "ambient": {"color": 0.05},
            "lights": THREE_LIGHTS,
            "objects": [
                {"mesh": "builtin:plane", "scale": 6.0, "material": MATTE},
                {"mesh": "builtin:sphere", "translate": [0.3, 0.35, 0.5], "scale": 0.35, "material": SHINY},
            ],
        }
    )


def _grid(n: int) -> list[list[float]]:
    """Centres of ``n`` objects on a square grid in the z = 0 plane, 1.2 apart, centred."""
    side = math.ceil(math.sqrt(n))
    offset = (side - 1) * 0.6
    return [[(k % side) * 1.2 - offset, offset - (k // side) * 1.2, 0.0] for k in range(n)]


def _spheres_scene(objects: list[dict], n: int, size) -> Scene:
    side = math.ceil(math.sqrt(n))
    return scene_from_dict(
        {
            "render": {"size": list(size)},
            "camera": {"eye": [0.0, 0.0, 1.6 + 1.45 * side], "fov_y": 40.0},
            "ambient": {"color": 0.05},
            "lights": THREE_LIGHTS,
            "objects": objects,
        }
    )


def one_shiny_of(n: int, size=(256, 256)) -> Scene:
    """``n`` spheres on a grid, the first shiny (k_s > 0), the others diffuse (k_s = 0)."""
    objects = [
        {"mesh": "builtin:sphere", "translate": centre, "scale": 0.5, "material": SHINY if k == 0 else MATTE}
        for k, centre in enumerate(_grid(n))
    ]
    return _spheres_scene(objects, n, size)


def one_textured_of(n: int, size=(256, 256)) -> Scene:
    """``n`` objects on a grid: the first the shipped brick torus with its file's materials
    (k_d, k_s and shininess maps on one part, a plain material on the other), the others
    diffuse spheres without maps."""
    torus = resources.asset_path("meshes", "brick_torus.obj")
    objects = [
        {"mesh": torus, "materials": "file", "translate": centre, "scale": 0.4, "rotate": [60.0, 0.0, 0.0]}
        if k == 0
        else {"mesh": "builtin:sphere", "translate": centre, "scale": 0.5, "material": MATTE}
        for k, centre in enumerate(_grid(n))
    ]
    return _spheres_scene(objects, n, size)


MIXED_SCENES = {
    "plane_and_sphere": plane_and_sphere,
    "one_shiny_of": one_shiny_of,
    "one_textured_of": one_textured_of,
}
