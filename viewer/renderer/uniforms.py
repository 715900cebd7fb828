"""The std140 uniform blocks, stated once as NumPy structured dtypes.

Field names are the GLSL members' names (shaders/frame.glsl: ``Frame`` and ``Object``;
shaders/deferred.frag: ``Materials``); the capacities the shaders size their arrays by
come from here as defines (:func:`capacity_defines`). tests/test_uniform_layout.py checks
every dtype's size and member offsets against what the driver reports, for every program
variant. Everything in these blocks is a vec4, an ivec4 or a mat4 (column-major: a
matrix field holds ``M.T``), so std140 packs them back to back.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..features import SPECULAR_CODES, Features
from ..scene import Scene
from ..transforms import normal_matrix

# Deferred shading (lighting once per covered pixel) needs every object's material in one
# block (deferred.frag's Materials): this many objects at most. See Renderer.deferrable.
DEFERRED_MAX_OBJECTS = 64

VEC4 = ("<f4", (4,))
MAT4 = ("<f4", (4, 4))

POINT_LIGHT = np.dtype([
    ("position", *VEC4),      # view space (w unused)
    ("radiance", *VEC4),      # L_s = colour * intensity
    ("attenuation", *VEC4),   # F0, F1, F2 of F_att
])
DIRECTIONAL_LIGHT = np.dtype([
    ("to_light", *VEC4),      # l = -direction/|direction|, view space
    ("radiance", *VEC4),
])
OBJECT = np.dtype([
    ("model_view", *MAT4),
    ("normal_matrix", *MAT4),  # inverse transpose of model_view's 3x3, in the upper left
    ("ka", *VEC4),             # w: the object's slot, which the G-buffer pass stores per pixel
    ("kd", *VEC4),
    ("ks", *VEC4),             # w: shininess
])
OBJECT_MATERIAL = np.dtype([("ka", *VEC4), ("kd", *VEC4), ("ks", *VEC4)])   # ks.w: shininess
MATERIALS = np.dtype([("materials", OBJECT_MATERIAL, (DEFERRED_MAX_OBJECTS,))])


def capacity_defines() -> dict[str, str]:
    """The array capacities the shaders declare, as preprocessor defines."""
    return {"DEFERRED_MAX_OBJECTS": str(DEFERRED_MAX_OBJECTS)}


@lru_cache(maxsize=None)
def frame_dtype(point_lights: int, directional_lights: int) -> np.dtype:
    """The Frame block for these array lengths (the uber shader's: MAX_LIGHTS of each)."""
    fields = [("projection", *MAT4),
              ("ambient", *VEC4),          # L_a
              ("eye_attenuation", *VEC4),  # F0, F1, F2 of F_eye
              ("switches", "<i4", (4,))]   # uber shader: point lights, directional lights, specular model, Gouraud
    if point_lights:
        fields.append(("point_lights", POINT_LIGHT, (point_lights,)))
    if directional_lights:
        fields.append(("directional_lights", DIRECTIONAL_LIGHT, (directional_lights,)))
    return np.dtype(fields)


@lru_cache(maxsize=None)
def padded(dtype: np.dtype, alignment: int) -> np.dtype:
    """``dtype`` with its itemsize rounded up to ``alignment`` bytes: the stride of blocks
    placed one after another in a buffer bound at offsets (GL_UNIFORM_BUFFER_OFFSET_ALIGNMENT)."""
    return np.dtype({"names": dtype.names, "formats": [dtype.fields[n][0] for n in dtype.names],
                     "offsets": [dtype.fields[n][1] for n in dtype.names],
                     "itemsize": -(-dtype.itemsize // alignment) * alignment})


def pack_frame(frame: np.ndarray, scene: Scene, features: Features, view: np.ndarray, projection: np.ndarray,
               point: list, directional: list) -> None:
    """The Frame block into the zeroed record ``frame``: projection, L_a, F_eye, switches, then
    the lights in view space (point: position, L_s, F; directional: l = -d/|d|, L_s)."""
    frame["projection"] = projection.T
    frame["ambient"][:3] = scene.ambient
    frame["eye_attenuation"][:3] = scene.eye_attenuation.polynomial()
    frame["switches"] = (len(point), len(directional), SPECULAR_CODES[features.specular],
                         int(features.shading == "vertex"))
    if point:
        lights = frame["point_lights"][:len(point)]
        positions = np.array([light.position for light in point], dtype=float)
        lights["position"][:, :3] = positions @ view[:3, :3].T + view[:3, 3]
        lights["radiance"][:, :3] = [light.radiance for light in point]
        lights["attenuation"][:, :3] = [light.attenuation.polynomial() for light in point]
    if directional:
        lights = frame["directional_lights"][:len(directional)]
        d = np.array([light.direction for light in directional], dtype=float)
        # A zero direction (the loader refuses it; code may build one) gives l = 0: no light.
        d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300)
        lights["to_light"][:, :3] = -(d @ view[:3, :3].T)
        lights["radiance"][:, :3] = [light.radiance for light in directional]


def pack_object(block: np.ndarray, model_view: np.ndarray, material, slot: int) -> None:
    """The Object block into the zeroed record ``block``: M_view, its normal matrix, the material."""
    block["model_view"] = model_view.T
    block["normal_matrix"][:3, :3] = normal_matrix(model_view).T
    block["normal_matrix"][3, 3] = 1.0
    block["ka"] = (*material.ka, slot)
    block["kd"][:3] = material.kd
    block["ks"] = (*material.ks, material.shininess)
