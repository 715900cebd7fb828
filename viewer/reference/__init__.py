"""The float64 NumPy reference renderer, independent of OpenGL.

    ref = viewer.reference.render(scene, size=(w, h))   # (H, W, 4) float32

Same camera, projection, pixel-centre convention, lighting equations and
guards as the GPU path, and the same scene-derived feature set.
"""

from __future__ import annotations

import numpy as np

from ..features import DEFAULT_SPECIALISE, Features, derive_features
from ..inputs import as_scene
from ..scene import Camera, Scene
from . import lighting
from .pipeline import render_frame

__all__ = ["render", "render_buffers", "silhouette_mask", "lighting"]


def render(
    scene,
    size=None,
    specular: str | None = None,
    shading: str | None = None,
    features: Features | None = None,
    camera: Camera | None = None,
    supersample: int = 1,
    dtype=np.float64,
    specialise: str = DEFAULT_SPECIALISE,
) -> np.ndarray:
    """Render ``scene`` in NumPy: (H, W, 4) float32, linear L_e and alpha = coverage.

    ``scene``: a Scene or anything :func:`viewer.inputs.as_scene` accepts, like the GPU's render.

    ``supersample`` k renders k x k samples per pixel (ordered grid) and averages them
    (alpha then is the covered fraction). ``dtype`` float32 shows what float32 costs.
    ``specialise``: "object" (each part shaded with its own variant, as the GPU draws it) or
    "scene" (every part with the scene's union), :data:`viewer.features.SPECIALISE_MODES`.
    """
    scene = as_scene(scene, size)
    width, height = tuple(size or scene.render.size)
    features = features or derive_features(scene, specular=specular, shading=shading)
    camera = camera or scene.camera
    if supersample > 1:
        big = render_frame(scene, width * supersample, height * supersample, features, camera, dtype, None, specialise)
        image = big.reshape(height, supersample, width, supersample, 4).mean(axis=(1, 3))
    else:
        image = render_frame(scene, width, height, features, camera, dtype, None, specialise)
    return image.astype(np.float32)


def render_buffers(
    scene: Scene,
    size=None,
    specular=None,
    shading=None,
    features=None,
    camera=None,
    dtype=np.float64,
    specialise: str = DEFAULT_SPECIALISE,
) -> tuple[np.ndarray, dict]:
    """Like :func:`render` (one sample per pixel), also returning the depth-buffer planes."""
    scene = as_scene(scene, size)
    width, height = tuple(size or scene.render.size)
    features = features or derive_features(scene, specular=specular, shading=shading)
    buffers: dict = {}
    image = render_frame(scene, width, height, features, camera or scene.camera, dtype, buffers, specialise)
    return image.astype(np.float32), buffers


# A pixel whose depth's second difference exceeds this share of its first differences sits
# on an occlusion boundary: on one visible surface, depth is smooth at pixel scale.
DEPTH_JUMP_RATIO = 0.5


def silhouette_mask(buffers: dict) -> np.ndarray:
    """Pixels on or next to a silhouette: where coverage, object or facing changes, or depth
    jumps (one surface occluding another), within the 3x3 neighbourhood.

    Rasterisers may legitimately disagree there (which triangle owns a pixel whose centre is
    on an edge); everywhere else the GPU and the reference must agree closely.
    """
    obj, front, depth = buffers["object"], buffers["front"], buffers["depth"]
    height, width = obj.shape
    key = np.where(obj >= 0, obj * 2 + front, -1)
    edge = np.zeros((height, width), dtype=bool)
    z = np.where(np.isfinite(depth), depth, 2.0)
    for axis in (0, 1):
        change = np.diff(key, axis=axis) != 0
        if axis == 0:
            edge[1:] |= change
            edge[:-1] |= change
        else:
            edge[:, 1:] |= change
            edge[:, :-1] |= change
        first = np.abs(np.diff(z, axis=axis))
        second = np.abs(np.diff(z, n=2, axis=axis))
        jump = (
            second > DEPTH_JUMP_RATIO * (first[:-1] + first[1:]) + 1e-12
            if axis == 0
            else second > DEPTH_JUMP_RATIO * (first[:, :-1] + first[:, 1:]) + 1e-12
        )
        if axis == 0:
            edge[1:-1] |= jump
        else:
            edge[:, 1:-1] |= jump
    # Grow by one pixel: a neighbour of an edge pixel can see the other surface.
    grown = edge.copy()
    grown[1:] |= edge[:-1]
    grown[:-1] |= edge[1:]
    grown[:, 1:] |= grown[:, :-1].copy()
    grown[:, :-1] |= grown[:, 1:].copy()
    return grown
