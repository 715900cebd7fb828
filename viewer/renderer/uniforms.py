"""The std140 uniform blocks, stated once as NumPy structured dtypes.

Field names are the GLSL members' names (shaders/frame.glsl: ``Frame`` and ``Object``;
shaders/deferred.frag: ``Materials``); the capacities the shaders size their arrays by
come from here as defines (:func:`capacity_defines`). tests/test_uniform_layout.py checks
every dtype's size and member offsets against what the driver reports, for every program
variant. Everything in these blocks is a vec4, an ivec4 or a mat4 (column-major: a
matrix field holds ``M.T``), so std140 packs them back to back.
"""

from __future__ import annotations

from functools import cache

import numpy as np

from ..features import SPECULAR_CODES, Features
from ..scene import Scene
from ..transforms import normal_matrix

# Deferred shading (lighting once per covered pixel) needs every object's material in one
# block (deferred.frag's Materials): this many objects at most. See Renderer.deferrable.
DEFERRED_MAX_OBJECTS = 64

VEC4 = ("<f4", (4,))
MAT4 = ("<f4", (4, 4))

POINT_LIGHT = np.dtype(
    [
        ("radiance", *VEC4),  # L_s = colour * intensity
        ("attenuation", *VEC4),  # F0, F1, F2 of F_att
    ]
)
DIRECTIONAL_LIGHT = np.dtype(
    [
        ("to_light", *VEC4),  # l = -direction/|direction|, view (= shading) axes
        ("radiance", *VEC4),
    ]
)
OBJECT_MATERIAL = np.dtype([("ka", *VEC4), ("kd", *VEC4), ("ks", *VEC4)])  # ks.w: shininess


def capacity_defines() -> dict[str, str]:
    """The array capacities the shaders declare, as preprocessor defines."""
    return {"DEFERRED_MAX_OBJECTS": str(DEFERRED_MAX_OBJECTS)}


@cache
def frame_dtype(point_lights: int, directional_lights: int) -> np.dtype:
    """The Frame block for these array lengths (the uber shader's: MAX_LIGHTS of each)."""
    fields = [
        ("ambient", *VEC4),  # L_a
        ("eye_attenuation", *VEC4),  # F0, F1, F2 of F_eye
        ("switches", "<i4", (4,)),
    ]  # uber shader: point lights, directional lights, specular model, Gouraud
    if point_lights:
        fields.append(("point_lights", POINT_LIGHT, (point_lights,)))
    if directional_lights:
        fields.append(("directional_lights", DIRECTIONAL_LIGHT, (directional_lights,)))
    return np.dtype(fields)


@cache
def shading_frame_dtype(point_lights: int) -> np.dtype:
    """frame.glsl's ShadingFrame: the eye and the point lights in one object's shading coordinates."""
    fields = [("eye", *VEC4)]
    if point_lights:
        fields.append(("point_positions", "<f4", (point_lights, 4)))
    return np.dtype(fields)


@cache
def object_dtype(point_lights: int) -> np.dtype:
    """The Object block: where the object is drawn (clip) and lit (shading coordinates)."""
    return np.dtype(
        [
            ("model_view_projection", *MAT4),  # clip from mesh coordinates, composed in float64
            ("model_to_shading", *MAT4),  # shading from mesh coordinates
            ("normal_matrix", *MAT4),  # inverse transpose of model_to_shading's 3x3, upper left
            ("ka", *VEC4),  # w: the object's slot, which the G-buffer pass stores per pixel
            ("kd", *VEC4),
            ("ks", *VEC4),  # w: shininess
            ("shading", shading_frame_dtype(point_lights)),
        ]
    )


@cache
def materials_dtype(point_lights: int) -> np.dtype:
    """deferred.frag's Materials block: each object's material and shading frame, by slot."""
    return np.dtype(
        [
            ("materials", OBJECT_MATERIAL, (DEFERRED_MAX_OBJECTS,)),
            ("shading_frames", shading_frame_dtype(point_lights), (DEFERRED_MAX_OBJECTS,)),
        ]
    )


@cache
def padded(dtype: np.dtype, alignment: int) -> np.dtype:
    """``dtype`` with its itemsize rounded up to ``alignment`` bytes: the stride of blocks
    placed one after another in a buffer bound at offsets (GL_UNIFORM_BUFFER_OFFSET_ALIGNMENT)."""
    return np.dtype(
        {
            "names": dtype.names,
            "formats": [dtype.fields[n][0] for n in dtype.names],
            "offsets": [dtype.fields[n][1] for n in dtype.names],
            "itemsize": -(-dtype.itemsize // alignment) * alignment,
        }
    )


def pack_frame(
    frame: np.ndarray, scene: Scene, features: Features, view: np.ndarray, point: list, directional: list
) -> np.ndarray:
    """The Frame block into the zeroed record ``frame``: L_a, F_eye, switches, then the lights
    (point: L_s, F; directional: l = -d/|d| in view axes, L_s). Returns the point lights'
    view-space positions (P, 3), float64, which each object's shading frame is made from."""
    frame["ambient"][:3] = scene.ambient
    frame["eye_attenuation"][:3] = scene.eye_attenuation.polynomial()
    frame["switches"] = (
        len(point),
        len(directional),
        SPECULAR_CODES[features.specular],
        int(features.shading == "vertex"),
    )
    positions = np.zeros((0, 3))
    if point:
        lights = frame["point_lights"][: len(point)]
        positions = np.array([light.position for light in point], dtype=float) @ view[:3, :3].T + view[:3, 3]
        lights["radiance"][:, :3] = [light.radiance for light in point]
        lights["attenuation"][:, :3] = [light.attenuation.polynomial() for light in point]
    if directional:
        lights = frame["directional_lights"][: len(directional)]
        d = np.array([light.direction for light in directional], dtype=float)
        # A zero direction (the loader refuses it; code may build one) gives l = 0: no light.
        d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300)
        lights["to_light"][:, :3] = -(d @ view[:3, :3].T)
        lights["radiance"][:, :3] = [light.radiance for light in directional]
    return positions


def pack_objects(
    objects: np.ndarray,
    model_views: np.ndarray,
    model_view_projections: np.ndarray,
    origins: np.ndarray,
    point_positions: np.ndarray,
    materials: list,
) -> None:
    """The Object blocks into the zeroed records ``objects`` (N,), one per object, all in float64
    and rounded once; object i's slot (ka.w) is i.

    ``model_views`` (N, 4, 4) map mesh coordinates to view space; ``origins`` (N, 3) are the
    view-space origins of the objects' shading coordinates (view axes), so x_shading =
    model_view x - origin, the eye is at -origin and point light j at point_positions[j] -
    origin; ``model_view_projections`` (N, 4, 4) = projection model_view: clip from mesh
    coordinates.
    """
    count = len(materials)
    objects["model_view_projection"] = np.swapaxes(model_view_projections, 1, 2)
    to_shading = model_views.copy()
    to_shading[:, :3, 3] -= origins
    objects["model_to_shading"] = np.swapaxes(to_shading, 1, 2)
    normal = objects["normal_matrix"]
    normal[:, :3, :3] = np.swapaxes(normal_matrix(model_views), 1, 2)
    normal[:, 3, 3] = 1.0
    objects["ka"][:, :3] = [m.ka for m in materials]
    objects["ka"][:, 3] = np.arange(count)
    objects["kd"][:, :3] = [m.kd for m in materials]
    objects["ks"][:, :3] = [m.ks for m in materials]
    objects["ks"][:, 3] = [m.shininess for m in materials]
    shading = objects["shading"]
    shading["eye"][:, :3] = -origins
    if len(point_positions):
        shading["point_positions"][:, : len(point_positions), :3] = point_positions[None] - origins[:, None]
