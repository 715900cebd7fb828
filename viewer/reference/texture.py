"""Twin of ``shaders/texture.glsl`` and ``shaders/material.glsl``: the same sampling and the
same material at a surface point, in NumPy (same names, arguments and order of operations).
"""

from __future__ import annotations

import numpy as np

from . import lighting as L


def sample_bilinear(texels, uv):
    """The bilinear filter at uv (..., 2): t = fract(uv) size - 0.5, f = t - floor(t), the four
    texels around t (indices wrapped: repeat), mixed along x then y. ``texels`` (H, W, 4)."""
    height, width = texels.shape[:2]
    size = np.array([width, height], dtype=np.float64)
    uv = np.asarray(uv, dtype=np.float64)
    t = (uv - np.floor(uv)) * size - 0.5
    cell = np.floor(t)
    f = t - cell
    i0 = cell.astype(np.int64)
    i1 = i0 + 1
    x0 = np.where(i0[..., 0] < 0, width - 1, i0[..., 0])
    y0 = np.where(i0[..., 1] < 0, height - 1, i0[..., 1])
    x1 = np.where(i1[..., 0] >= width, 0, i1[..., 0])
    y1 = np.where(i1[..., 1] >= height, 0, i1[..., 1])
    fx, fy = f[..., 0:1], f[..., 1:2]
    texels = np.asarray(texels, dtype=np.float64)
    bottom = texels[y0, x0] * (1.0 - fx) + texels[y0, x1] * fx
    top = texels[y1, x0] * (1.0 - fx) + texels[y1, x1] * fx
    return bottom * (1.0 - fy) + top * fy


def surface_material(uv, vertex_kd, material: L.Material, maps: dict) -> L.Material:
    """k_d = kd kd_map(uv) vertex_kd, k_s = ks ks_map(uv), shininess = s shininess_map(uv).

    ``vertex_kd`` (N, 3) or None (no VERTEX_COLOR); ``material``: the Object block's factors;
    ``maps``: name ("kd", "ks", "shininess") -> texels, for the maps the scene compiles in (a part
    without its own map passes a white texel)."""
    count = len(uv)
    kd = np.broadcast_to(material.kd, (count, 3))
    ks = np.broadcast_to(material.ks, (count, 3))
    shininess = np.broadcast_to(material.shininess, (count,))
    if "kd" in maps:
        kd = kd * sample_bilinear(maps["kd"], uv)[:, :3]
    if vertex_kd is not None:
        kd = kd * vertex_kd
    if "ks" in maps:
        ks = ks * sample_bilinear(maps["ks"], uv)[:, :3]
    if "shininess" in maps:
        shininess = shininess * sample_bilinear(maps["shininess"], uv)[:, 0]
    return L.Material(
        material.ka,
        kd.astype(material.kd.dtype),
        ks.astype(material.ks.dtype),
        shininess.astype(np.asarray(material.shininess).dtype),
    )
