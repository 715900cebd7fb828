"""Comparing a GPU frame with the reference frame, with stated tolerances."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from viewer.reference import silhouette_mask
from viewer.reference.compare import pixel_error

# The frame tolerances live in the package: the viewer_snapshot plugin (viewer/api/snapshot.py) uses them too.
from viewer.reference.tolerance import (  # noqa: F401
    ABSOLUTE_TOLERANCE,
    COVERAGE_MISMATCH_LIMIT,
    SHININESS_TOLERANCE,
    TEXCOORD_ULPS,
    frame_tolerance,
    texture_tolerance,
)


@dataclass
class Comparison:
    interior_max_error: float
    interior_pixels: int
    tolerance: float
    coverage_mismatch: float
    coverage_mismatch_off_silhouette: int
    worst_pixel: tuple


def compare(gpu: np.ndarray, ref: np.ndarray, buffers: dict, tolerance: float) -> Comparison:
    """Errors (viewer.reference.compare.pixel_error: relative to max(1, |L_ref|), so HDR values
    are judged fairly) over the pixels both frames cover, off silhouettes."""
    silhouette = silhouette_mask(buffers)
    covered_gpu, covered_ref = gpu[..., 3] > 0.5, ref[..., 3] > 0.5
    mismatch = covered_gpu != covered_ref
    interior = covered_gpu & covered_ref & ~silhouette
    error = np.where(interior, pixel_error(gpu, ref), 0.0)
    worst = np.unravel_index(np.argmax(error), error.shape)
    return Comparison(
        float(error.max()),
        int(interior.sum()),
        tolerance,
        float(mismatch.mean()),
        int((mismatch & ~silhouette).sum()),
        tuple(int(i) for i in worst),
    )


def assert_frames_agree(gpu, ref, buffers, tolerance, min_interior=100) -> Comparison:
    c = compare(gpu, ref, buffers, tolerance)
    assert np.isfinite(gpu).all() and np.isfinite(ref).all(), "non-finite pixels"
    assert c.interior_pixels >= min_interior, f"only {c.interior_pixels} interior pixels to compare"
    assert c.coverage_mismatch_off_silhouette == 0, (
        f"{c.coverage_mismatch_off_silhouette} coverage mismatches off silhouettes"
    )
    assert c.coverage_mismatch <= COVERAGE_MISMATCH_LIMIT, f"coverage mismatch {c.coverage_mismatch:.4%}"
    assert c.interior_max_error <= tolerance, (
        f"interior error {c.interior_max_error:.3g} > {tolerance:.3g} at pixel {c.worst_pixel}: "
        f"gpu {gpu[c.worst_pixel]}, ref {ref[c.worst_pixel]}"
    )
    return c


# -- hard cases: per-pixel conditioning --------------------------------------------------------

FLOAT32_EPSILON = 2.0**-23  # spacing of float32 numbers at 1: positions carry ~|p| * this
# A light closer to a pixel's surface point than this many float32 position spacings
# (|p| FLOAT32_EPSILON) sets its direction l and F_att from rounding noise alone (relative error
# >= 1e-3): such pixels are checked for finiteness and bounds only.
SINGULAR_DISTANCE_ULPS = 1000.0
# Near a light, d's relative error is ~|p| FLOAT32_EPSILON / d; F_att (1/d^2) doubles it, and the
# direction error moves n.l and the highlight: this many times that, on top of the tolerance.
DISTANCE_ERROR_FACTOR = 8.0
# An interpolated normal shorter than this has a direction set by rounding (error ~1e-7/|n|):
# such pixels are checked for finiteness only (thin sheets whose vertex normals cancel).
SHORT_NORMAL = 0.01
# Blinn's S jumps from k_s (n.h)^s to 0 where n.l crosses 0 ("S = 0 wherever n.l <= 0"). A float32
# n.l is off by ~1e-7 plus |p| FLOAT32_EPSILON / d (the light's direction from rounded positions);
# where |n.l| is within this many such errors of 0, its sign, and so S, is rounding noise.
TERMINATOR_ERRORS = 4.0
COSINE_ERROR = 2e-7
# Blinn's S jumps from k_s (n.h)^s to 0 where n.l crosses 0 ("S = 0 wherever n.l <= 0"). A float32
# n.l is off by ~1e-7 plus |p| FLOAT32_EPSILON / d (the light's direction from rounded positions);
# where |n.l| is within this many such errors of 0, the sign, and so S, is rounding noise.
TERMINATOR_ERRORS = 4.0
COSINE_ERROR = 2e-7


@dataclass
class Surface:
    """What the reference sees at each pixel (float64): position ``p`` in its object's shading
    coordinates (view axes, origin at the object's centre, where both renderers light it), the
    interpolated normal ``n`` before renormalising (two-sided), ``scale`` the radiance that
    reaches the pixel (F_eye (L_a + sum_i L_i F_att,i)), ``distance_ulps`` the smallest light
    distance in float32 position spacings and ``terminator`` the smallest |n.l| in units of its
    float32 error (both over the triangle's corners too, under Gouraud)."""

    covered: np.ndarray
    p: np.ndarray
    n: np.ndarray
    scale: np.ndarray
    distance_ulps: np.ndarray
    terminator: np.ndarray


def surface_samples(scene, size, shading: str = "fragment") -> Surface:
    from viewer.features import derive_features
    from viewer.reference import lighting as L
    from viewer.reference.pipeline import DepthBuffer, LightSet, Rasterizer, VertexStage

    width, height = size
    features = derive_features(scene, shading="fragment")
    view = scene.camera.view_matrix()
    projection = scene.camera.projection_matrix(width / height)
    lights = LightSet.from_scene(scene, view, np.float64)
    stages = [VertexStage(o, view, projection, features, lights, np.float64) for o in scene.objects]
    depth = DepthBuffer(width, height)
    rasterizer = Rasterizer(width, height, depth)
    for k, stage in enumerate(stages):
        rasterizer.draw(k, stage.clip, stage.indices, stage.mirrored)

    def conditioning(q, normal, lights, magnitude):
        """Radiance scale, nearest light in float32 spacings, smallest |n.l| in units of its
        error, at points q (N, 3) with normals ``normal``, both in the shading coordinates of
        ``lights``. float32 holds q to |q| FLOAT32_EPSILON, and an interpolated q no better than
        the corners it comes from: ``magnitude`` (N,) is the largest |corner|."""
        scale = np.full(len(q), float(np.max(lights.ambient)))
        ulps, terminator = np.full(len(q), np.inf), np.full(len(q), np.inf)
        spacing = np.maximum(np.maximum(np.linalg.norm(q, axis=-1), magnitude), 1e-300) * FLOAT32_EPSILON
        unit = L.safe_normalize(normal, np.zeros(3))
        for i in range(features.point_lights):
            to_light = lights.point_positions[i] - q
            d = np.linalg.norm(to_light, axis=-1)
            scale = scale + np.max(lights.point_radiance[i]) * L.distance_attenuation(d, lights.point_attenuation[i])
            ulps = np.minimum(ulps, d / spacing)
            cosine = np.abs(L.dot(unit, L.safe_normalize(to_light, unit)))
            terminator = np.minimum(terminator, cosine / (COSINE_ERROR + spacing / np.maximum(d, 1e-300)))
        for i in range(features.directional_lights):
            scale = scale + np.max(lights.directional_radiance[i])
            terminator = np.minimum(terminator, np.abs(L.dot(unit, lights.directional_l[i])) / COSINE_ERROR)
        if features.eye_attenuation:
            scale = scale * L.distance_attenuation(np.linalg.norm(lights.eye - q, axis=-1), lights.eye_attenuation)
        return scale, ulps, terminator

    count = width * height
    p, n = np.full((count, 3), np.nan), np.full((count, 3), np.nan)
    scale, ulps, terminator = np.zeros(count), np.full(count, np.inf), np.full(count, np.inf)
    for k, stage in enumerate(stages):
        pix = np.nonzero(depth.object == k)[0]
        idx = stage.indices[depth.triangle[pix]]
        bary = depth.bary[pix]
        p[pix] = np.einsum("nk,nkc->nc", bary, stage.position[idx])
        sign = np.where(depth.front[pix], 1.0, -1.0)[:, None]  # two-sided lighting
        n[pix] = sign * np.einsum("nk,nkc->nc", bary, stage.normal[idx])
        magnitude = np.linalg.norm(stage.position[idx], axis=-1).max(axis=1)
        scale[pix], ulps[pix], terminator[pix] = conditioning(p[pix], n[pix], stage.lights, magnitude)
        if shading == "vertex":
            for corner in range(3):
                c = idx[:, corner]
                cs, cu, ct = conditioning(stage.position[c], sign * stage.normal[c], stage.lights, 0.0)
                scale[pix] = np.maximum(scale[pix], cs)
                ulps[pix] = np.minimum(ulps[pix], cu)
                terminator[pix] = np.minimum(terminator[pix], ct)
    shape = (height, width)
    return Surface(
        depth.object.reshape(shape) >= 0,
        p.reshape(shape + (3,)),
        n.reshape(shape + (3,)),
        scale.reshape(shape),
        ulps.reshape(shape),
        terminator.reshape(shape),
    )


@dataclass
class HardComparison:
    worst_error: float  # relative to max(1, |L_ref|, radiance scale), over compared pixels
    worst_pixel: tuple
    worst_margin: float  # worst error / its pixel's tolerance (<= 1 passes)
    compared: int
    singular: int  # pixels near a light or with a short normal: bounds only


def hard_tolerance(scene) -> float:
    """The lighting chain's float32 roundoff, 2e-5, plus the specular lobe's: its value depends on
    the angle between n and h (or v and r), each good to ~1e-7 rad, through a slope ~sqrt(shininess)
    (the lobe, computed from 1 - cos, has no error of order shininess x 6e-8)."""
    shininess = max(o.material.shininess for o in scene.objects)
    return ABSOLUTE_TOLERANCE + 1e-7 * math.sqrt(shininess)


def compare_hard(gpu, ref, buffers, surface: Surface, tolerance: float, specular: str) -> HardComparison:
    """GPU vs reference off silhouettes, errors relative to max(1, |L_ref|, radiance scale): the
    output is linear in the light arriving, and a cosine's error is absolute (~1e-7), so a pixel
    lit by a bright or near light is judged against that light, not against its own value.

    Pixels whose value rounding alone decides (a light within SINGULAR_DISTANCE_ULPS, a normal
    shorter than SHORT_NORMAL, Blinn on the terminator) are counted as singular, not compared."""
    silhouette = silhouette_mask(buffers)
    covered = (gpu[..., 3] > 0.5) & (ref[..., 3] > 0.5) & ~silhouette
    short_normal = np.linalg.norm(np.nan_to_num(surface.n), axis=-1) < SHORT_NORMAL
    singular = (surface.distance_ulps < SINGULAR_DISTANCE_ULPS) | short_normal
    if specular == "blinn":
        singular |= surface.terminator < TERMINATOR_ERRORS
    singular &= covered
    compared = covered & ~singular
    norm = np.maximum(np.maximum(1.0, np.abs(ref[..., :3]).max(axis=-1)), surface.scale)
    error = (np.abs(gpu[..., :3].astype(np.float64) - ref[..., :3]).max(axis=-1)) / norm
    allowed = tolerance + DISTANCE_ERROR_FACTOR / np.maximum(surface.distance_ulps, SINGULAR_DISTANCE_ULPS)
    margin = np.where(compared, error / allowed, 0.0)
    error = np.where(compared, error, 0.0)
    worst = np.unravel_index(np.argmax(margin), margin.shape)
    return HardComparison(
        float(error.max()), tuple(int(i) for i in worst), float(margin.max()), int(compared.sum()), int(singular.sum())
    )
