"""Comparing a GPU frame with the reference frame, with stated tolerances."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from viewer.reference import silhouette_mask

# float32 arithmetic: unit roundoff 6e-8; the lighting chain (normalise, dot, reflect)
# accumulates ~10 roundings, so a cosine is good to ~1e-6 relative. Diffuse and ambient
# terms inherit that; pow(c, s) multiplies a relative error in c by s. Hence:
ABSOLUTE_TOLERANCE = 2e-5            # per channel, on values of order 1
SHININESS_TOLERANCE = 6e-7           # times the largest shininess in the scene
# Coverage may differ only on silhouette pixels; and at most this share of all pixels.
COVERAGE_MISMATCH_LIMIT = 0.005


@dataclass
class Comparison:
    interior_max_error: float
    interior_pixels: int
    tolerance: float
    coverage_mismatch: float
    coverage_mismatch_off_silhouette: int
    worst_pixel: tuple


def frame_tolerance(scene) -> float:
    shininess = max(o.material.shininess for o in scene.objects)
    return ABSOLUTE_TOLERANCE + SHININESS_TOLERANCE * shininess


def compare(gpu: np.ndarray, ref: np.ndarray, buffers: dict, tolerance: float) -> Comparison:
    """Errors measured relative to max(1, |L_ref|) so HDR values are judged fairly."""
    silhouette = silhouette_mask(buffers)
    covered_gpu, covered_ref = gpu[..., 3] > 0.5, ref[..., 3] > 0.5
    mismatch = covered_gpu != covered_ref
    interior = covered_gpu & covered_ref & ~silhouette
    error = (np.abs(gpu[..., :3] - ref[..., :3]) / np.maximum(1.0, np.abs(ref[..., :3]))).max(axis=-1)
    error = np.where(interior, error, 0.0)
    worst = np.unravel_index(np.argmax(error), error.shape)
    return Comparison(float(error.max()), int(interior.sum()), tolerance, float(mismatch.mean()),
                      int((mismatch & ~silhouette).sum()), tuple(int(i) for i in worst))


def assert_frames_agree(gpu, ref, buffers, tolerance, min_interior=100) -> Comparison:
    c = compare(gpu, ref, buffers, tolerance)
    assert np.isfinite(gpu).all() and np.isfinite(ref).all(), "non-finite pixels"
    assert c.interior_pixels >= min_interior, f"only {c.interior_pixels} interior pixels to compare"
    assert c.coverage_mismatch_off_silhouette == 0, f"{c.coverage_mismatch_off_silhouette} coverage mismatches off silhouettes"
    assert c.coverage_mismatch <= COVERAGE_MISMATCH_LIMIT, f"coverage mismatch {c.coverage_mismatch:.4%}"
    assert c.interior_max_error <= tolerance, (
        f"interior error {c.interior_max_error:.3g} > {tolerance:.3g} at pixel {c.worst_pixel}: "
        f"gpu {gpu[c.worst_pixel]}, ref {ref[c.worst_pixel]}")
    return c
