"""How far a GPU frame may differ from the float64 reference, per pixel: the tolerances the
project's own frame tests state (tests/frames.py) and the viewer_snapshot plugin
(viewer/api/snapshot.py) applies with ``against="reference"``. Errors are
:func:`viewer.reference.compare.pixel_error`'s (relative to max(1, |L_ref|))."""

from __future__ import annotations

import math

import numpy as np

FLOAT32_EPSILON = 2.0**-23  # spacing of float32 numbers at 1

# float32 arithmetic: unit roundoff 6e-8; the lighting chain (normalise, dot, reflect)
# accumulates ~10 roundings, so a cosine is good to ~1e-6 relative. Diffuse and ambient
# terms inherit that; pow(c, s) multiplies a relative error in c by s. Hence:
ABSOLUTE_TOLERANCE = 2e-5  # per channel, on values of order 1
SHININESS_TOLERANCE = 6e-7  # times the largest shininess in the scene
# Coverage may differ only on silhouette pixels; and at most this share of all pixels.
COVERAGE_MISMATCH_LIMIT = 0.005


def frame_tolerance(scene) -> float:
    """ABSOLUTE_TOLERANCE + SHININESS_TOLERANCE s_max, plus :func:`texture_tolerance` where maps are drawn."""
    shininess = max(material.shininess * _map_max(material, "shininess") for _, _, material in scene.drawables())
    return ABSOLUTE_TOLERANCE + SHININESS_TOLERANCE * shininess + texture_tolerance(scene)


# Textures: both renderers filter alike (shaders/texture.glsl and its twin), so they differ only
# through the texture coordinate: the GPU's is interpolated (perspective-correct) and fract()ed in
# float32, off by a few units in the last place of max(1, |uv|). The filter is Lipschitz in texel
# units with constant Delta, the largest difference between neighbouring texels (wrap included),
# so a map's value is off by at most Delta * size * TEXCOORD_ULPS * 2^-23 * max(1, |uv|).
TEXCOORD_ULPS = 4.0


def _map_max(material, name) -> float:
    texture = material.maps().get(name)
    return 1.0 if texture is None else float(texture.texels[..., :3].max())


def _texel_step(texture, uv_max: float) -> float:
    """Delta * size * TEXCOORD_ULPS * epsilon * max(1, |uv|): the map's error from the uv's."""
    texels = texture.texels[..., :3].astype(np.float64)
    delta = max(np.abs(texels - np.roll(texels, 1, axis=a)).max() for a in (0, 1))
    return delta * max(texture.size) * TEXCOORD_ULPS * FLOAT32_EPSILON * max(1.0, uv_max)


def texture_tolerance(scene) -> float:
    """How far a map-sampled frame may differ from the reference beyond the lighting's own error:
    per drawn part, the error of each map's value times the largest radiance it can scale:
    k_d and k_s maps times their factor and sum_i max L_s,i; a shininess map's error in s times
    max |d(c^s)/ds| = 1/(e s_low) (at c^s = 1/e), s_low the smallest shininess the map gives."""
    light = sum(float(max(x.radiance)) for x in scene.active_lights)
    total = 0.0
    for _, mesh, material in scene.drawables():
        maps = material.maps()
        if not maps or mesh.uvs is None:
            continue
        uv_max = float(np.abs(mesh.uvs).max())
        for name, texture in maps.items():
            step = _texel_step(texture, uv_max)
            if name == "kd":
                total += max(material.kd) * step * light
            elif name == "ks":
                total += max(material.ks) * step * light
            else:
                s_low = max(material.shininess * float(texture.texels[..., 0].min()), 1.0)
                total += (
                    max(material.ks) * _map_max(material, "ks") * material.shininess * step / (math.e * s_low) * light
                )
    return total
