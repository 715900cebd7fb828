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
    error = None
    for channel in range(3):  # a channel at a time: the (H, W, 3) float64 temporaries cost ~20x more
        gpu_c = np.asarray(gpu[..., channel], np.float64)
        ref_c = np.asarray(ref[..., channel], np.float64)
        relative = np.abs(gpu_c - ref_c) / np.maximum(1.0, np.abs(ref_c))
        error = relative if error is None else np.maximum(error, relative, out=error)
    return error
