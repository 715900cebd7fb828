"""Ground truth for a sphere: primary rays meet the true sphere, with exact normals.

The meshes only approximate a sphere (their vertices lie on it, their faces inside it);
here every sample is shaded where its ray meets the real surface, with n = (p - c)/r,
in float64 by the reference's own lighting (:func:`viewer.reference.pipeline.shade_surface`),
so the only approximation left is the finite number of samples per pixel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...features import SPECULAR_CODES, Features
from ...reference import lighting as L
from ...reference.pipeline import LightSet, object_material, shade_surface
from ...scene import Scene

# Samples shaded per batch: bounds memory (a few hundred bytes a sample in float64).
SAMPLES_PER_BATCH = 1 << 19


@dataclass
class SphereFrame:
    """An analytic frame: (H, W, 4) radiance + coverage, and the pixel-mean specular factor S."""

    image: np.ndarray  # float64 (H, W, 4): linear L_e averaged over the samples, alpha = covered share
    specular: np.ndarray  # float64 (H, W): mean over the pixel's samples of max_i S_i (0 on background)


def sphere_in_view_space(scene: Scene, view: np.ndarray) -> tuple[np.ndarray, float]:
    """(centre, radius) in view space of the scene's one object, a unit sphere scaled uniformly."""
    if len(scene.objects) != 1:
        raise ValueError("the analytic sphere needs a scene with exactly one object")
    obj = scene.objects[0]
    scale = np.asarray(obj.scale, dtype=float)
    if not np.allclose(scale, scale[0]):
        raise ValueError("the analytic sphere needs a uniform scale")
    centre = (view @ obj.model_matrix() @ np.array([0.0, 0.0, 0.0, 1.0]))[:3]
    return centre, abs(float(scale[0]))


def sample_rays(width: int, height: int, rows: np.ndarray, samples: int, projection: np.ndarray) -> np.ndarray:
    """Unit view-space directions of the k x k ordered-grid samples of the given image rows.

    Sample (a, b) of pixel (i, row) sits at window (i + (a + 0.5)/k, H - 1 - row + (b + 0.5)/k),
    the GL convention (pixel centres at + 0.5, window y up), unprojected through the near plane.
    Shape (len(rows), k, W, k, 3): rows, sub-rows, columns, sub-columns.
    """
    offsets = (np.arange(samples) + 0.5) / samples
    x = (np.arange(width)[:, None] + offsets[None, :]).reshape(-1)  # (W k,)
    # Sub-row b counts downwards inside the pixel, as image rows do.
    y = ((height - 1 - rows)[:, None] + (1.0 - offsets)[None, :]).reshape(-1)  # (R k,)
    ndc_x = 2.0 * x / width - 1.0
    ndc_y = 2.0 * y / height - 1.0
    xx, yy = np.meshgrid(ndc_x, ndc_y)
    clip = np.stack([xx, yy, -np.ones_like(xx), np.ones_like(xx)], axis=-1)
    near = clip @ np.linalg.inv(projection).T
    direction = near[..., :3] / near[..., 3:]
    direction /= np.linalg.norm(direction, axis=-1, keepdims=True)
    return direction.reshape(len(rows), samples, width, samples, 3)


def specular_factor(p, n, lights: LightSet, features: Features, shininess: float) -> np.ndarray:
    """max over lights of the specular factor S (Phong or Blinn, 0 where n.l <= 0), without k_s."""
    v = L.safe_normalize(-p, n)
    best = np.zeros(p.shape[:-1])
    model = SPECULAR_CODES[features.specular]
    if model == L.SPECULAR_NONE:
        return best
    ls = [L.safe_normalize(lights.point_positions[i] - p, n) for i in range(len(lights.point_positions))]
    ls += [np.broadcast_to(d, p.shape) for d in lights.directional_l]
    for l in ls:
        s = L.phong_specular(n, l, v, shininess) if model == L.SPECULAR_PHONG else L.blinn_specular(n, l, v, shininess)
        best = np.maximum(best, s)
    return best


def render_sphere(
    scene: Scene, features: Features, size: tuple[int, int] | None = None, samples: int = 1
) -> SphereFrame:
    """The exact frame of the scene's sphere, ``samples`` x ``samples`` rays per pixel, float64.

    L_e(pixel) = mean over its samples of L_e(ray), background where a ray misses; the
    lighting is the reference's (same equations, guards and feature set), in view space.
    """
    width, height = tuple(size or scene.render.size)
    camera = scene.camera
    view = camera.view_matrix()
    projection = camera.projection_matrix(width / height)
    lights = LightSet.from_scene(scene, view, np.float64)
    material = object_material(scene.objects[0], np.float64)
    centre, radius = sphere_in_view_space(scene, view)
    background = np.asarray(scene.render.background, dtype=float)

    image = np.zeros((height, width, 4))
    specular = np.zeros((height, width))
    rows_per_batch = max(1, SAMPLES_PER_BATCH // (width * samples * samples))
    for start in range(0, height, rows_per_batch):
        rows = np.arange(start, min(height, start + rows_per_batch))
        d = sample_rays(width, height, rows, samples, projection)
        # |t d - c|^2 = r^2 with |d| = 1: t = d.c - sqrt((d.c)^2 - |c|^2 + r^2), the nearer root.
        dc = d @ centre
        discriminant = dc * dc - (centre @ centre - radius * radius)
        hit = discriminant >= 0.0
        t = dc - np.sqrt(np.where(hit, discriminant, 0.0))
        p = t[..., None] * d
        hit &= -p[..., 2] >= camera.near  # GL clips at the near plane, not a distance
        n = (p - centre) / radius
        radiance = np.broadcast_to(background, d.shape).copy()
        s = np.zeros(d.shape[:-1])
        if hit.any():
            radiance[hit] = shade_surface(p[hit], n[hit], material, lights, features)
            s[hit] = specular_factor(p[hit], n[hit], lights, features, material.shininess)
        image[rows, :, :3] = radiance.mean(axis=(1, 3))
        image[rows, :, 3] = hit.mean(axis=(1, 3))
        specular[rows] = s.mean(axis=(1, 3))
    return SphereFrame(image, specular)
