"""Error metrics of a frame against the ground truth, by region, and the Pareto front.

Regions (all from the ground truth, so every variant is judged on the same pixels):

- object:    pixels the truth or the variant covers at all (alpha > 0 in either);
- edge:      the silhouette band: pixels whose truth coverage is strictly between 0 and 1,
             grown by one pixel (3 x 3), where sampling decides the error;
- interior:  object minus edge;
- highlight: interior pixels fully inside the truth's sphere whose exact specular factor
             S = max(cos, 0)^shininess, averaged over the pixel, is at least HIGHLIGHT_S:
             the specular lobe inside its 10% contour, where cheap shading fails first.

Linear errors are per channel on L_e (not clamped); 8-bit errors compare the sRGB
encodings of clamp(L_e, 0, 1) (viewer.tonemap.display_pixels), as the PNG would show them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...tonemap import display_pixels

HIGHLIGHT_S = 0.1
# "Off" in 8 bits: more than one code value (one code is rounding, two are visible in gradients).
SRGB_OFF_CODES = 1


@dataclass
class Regions:
    truth_object: np.ndarray  # (H, W) bool: truth alpha > 0
    edge: np.ndarray
    highlight: np.ndarray

    @classmethod
    def from_truth(cls, alpha: np.ndarray, specular: np.ndarray) -> Regions:
        partial = (alpha > 0.0) & (alpha < 1.0)
        edge = grow(partial)
        highlight = (alpha >= 1.0) & ~edge & (specular >= HIGHLIGHT_S)
        return cls(alpha > 0.0, edge, highlight)


def grow(mask: np.ndarray) -> np.ndarray:
    """mask dilated by the 3 x 3 neighbourhood."""
    out = mask.copy()
    out[1:] |= mask[:-1]
    out[:-1] |= mask[1:]
    rows = out.copy()
    out[:, 1:] |= rows[:, :-1]
    out[:, :-1] |= rows[:, 1:]
    return out


def _rms(diff: np.ndarray, mask: np.ndarray) -> float:
    return float(np.sqrt(np.mean(diff[mask] ** 2))) if mask.any() else float("nan")


def _max(diff: np.ndarray, mask: np.ndarray) -> float:
    return float(np.abs(diff[mask]).max()) if mask.any() else float("nan")


def frame_errors(image: np.ndarray, truth: np.ndarray, regions: Regions) -> dict[str, float]:
    """Errors of ``image`` (H, W, 4) against ``truth`` (H, W, 4) (see the module docstring)."""
    diff = image[..., :3].astype(np.float64) - truth[..., :3]
    obj = regions.truth_object | (image[..., 3] > 0.0)
    interior = obj & ~regions.edge
    codes = display_pixels(image[..., :3]).astype(np.int32) - display_pixels(truth[..., :3]).astype(np.int32)
    mse_codes = float(np.mean(codes[obj].astype(np.float64) ** 2))
    psnr = 10.0 * np.log10(255.0**2 / mse_codes) if mse_codes > 0 else float("inf")
    off = np.abs(codes).max(axis=-1) > SRGB_OFF_CODES
    return {
        "rms": _rms(diff, obj),
        "max_abs": _max(diff, obj),
        "psnr_srgb": float(psnr),
        "share_off_srgb": float(off[obj].mean()),
        "interior_rms": _rms(diff, interior),
        "highlight_rms": _rms(diff, regions.highlight),
        "highlight_max": _max(diff, regions.highlight),
        "edge_rms": _rms(diff, regions.edge),
        "edge_max": _max(diff, regions.edge),
        "object_pixels": int(obj.sum()),
        "highlight_pixels": int(regions.highlight.sum()),
        "edge_pixels": int(regions.edge.sum()),
    }


def interior_rms(image: np.ndarray, other: np.ndarray, silhouette: np.ndarray) -> float:
    """RMS difference where both frames cover the pixel, off the silhouette (the rasterisers agree)."""
    mask = (image[..., 3] >= 1.0) & (other[..., 3] >= 1.0) & ~silhouette
    return _rms(image[..., :3].astype(np.float64) - other[..., :3], mask)


def effective_samples(alpha: np.ndarray, most: int = 64) -> int:
    """Samples per pixel the frame was really rendered with, read off its coverage: with N samples
    every edge pixel's alpha is a multiple of 1/N (a driver may allocate more than asked for)."""
    partial = alpha[(alpha > 0.0) & (alpha < 1.0)].astype(np.float64)
    for n in range(1, most + 1):
        scaled = partial * n
        if np.all(np.abs(scaled - np.round(scaled)) < 1e-3):
            return n
    return most


def pareto_front(costs, errors) -> np.ndarray:
    """Indices of the Pareto-optimal points (no other point is at most as costly and as wrong,
    and better in one), sorted by cost. NaNs are never optimal."""
    costs, errors = np.asarray(costs, float), np.asarray(errors, float)
    ok = np.flatnonzero(np.isfinite(costs) & np.isfinite(errors))
    order = ok[np.lexsort((errors[ok], costs[ok]))]
    front, best = [], np.inf
    for i in order:
        if errors[i] < best:
            front.append(i)
            best = errors[i]
    return np.array(front, dtype=int)
