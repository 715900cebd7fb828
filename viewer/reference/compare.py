"""The GPU-vs-reference error of a frame, per pixel: the one definition that the tests
(tests/frames.py) and the viewer's error view (viewer/app/errorview/comparison.py) use.

    e = max over R, G, B of |L_gpu - L_ref| / max(1, |L_ref|)

Relative above 1, so HDR values are judged by their size, and absolute below it, where a
float32 cosine's error (~1e-7) is absolute.
"""

from __future__ import annotations

import numpy as np


def pixel_error(gpu: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """(H, W) float64: e (above) of two (H, W, >= 3) frames of linear L_e."""
    gpu_rgb = np.asarray(gpu[..., :3], np.float64)
    ref_rgb = np.asarray(ref[..., :3], np.float64)
    return (np.abs(gpu_rgb - ref_rgb) / np.maximum(1.0, np.abs(ref_rgb))).max(axis=-1)
