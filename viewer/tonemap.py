"""Display transform: exposure in stops, a tone-mapping operator, then the sRGB curve.

Twin of ``shaders/tonemap.glsl`` (the viewer's present pass): same names, operators and
constants. Float images (.npy, .exr) are never tone-mapped; PNGs and the window are.

    exposed = L 2^exposure_stops
    clamp:    T(x) = min(x, 1)                        (the default: today's PNGs)
    reinhard: T(x) = x / (1 + x)
    aces:     T(x) = min(x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14), 1)   (Narkowicz's fit)

per channel on max(x, 0), NaN counting as 0.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .errors import ViewerError

TONEMAP_CLAMP = 0
TONEMAP_REINHARD = 1
TONEMAP_ACES = 2
TONEMAP_CODES = {"clamp": TONEMAP_CLAMP, "reinhard": TONEMAP_REINHARD, "aces": TONEMAP_ACES}
# Radiance above this is treated as this (both curves are 1 there), so +inf maps to white.
TONEMAP_RADIANCE_MAX = 1e18
# Exposure beyond +-this many stops turns every finite radiance black or white.
EXPOSURE_STOPS_LIMIT = 64.0


def check_exposure(stops: float) -> float:
    """``stops`` as a float, or ViewerError naming --exposure (one line)."""
    if not (isinstance(stops, (int, float)) and math.isfinite(stops) and abs(stops) <= EXPOSURE_STOPS_LIMIT):
        raise ViewerError(
            f"--exposure {stops}: must be a number of stops between "
            f"-{EXPOSURE_STOPS_LIMIT:g} and {EXPOSURE_STOPS_LIMIT:g}"
        )
    return float(stops)


def tone_map(radiance, exposure_stops: float = 0.0, operator: int | str = TONEMAP_CLAMP) -> np.ndarray:
    """T(max(L 2^exposure_stops, 0)) per channel, in [0, 1] (float64)."""
    operator = TONEMAP_CODES[operator] if isinstance(operator, str) else operator
    x = np.nan_to_num(np.asarray(radiance, dtype=np.float64), nan=0.0, posinf=np.inf, neginf=0.0)
    x = np.clip(x * 2.0**exposure_stops, 0.0, TONEMAP_RADIANCE_MAX)
    if operator == TONEMAP_REINHARD:
        return x / (1.0 + x)
    if operator == TONEMAP_ACES:
        return np.minimum(x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14), 1.0)
    return np.minimum(x, 1.0)


def srgb_encode(c) -> np.ndarray:
    """The sRGB curve of c in [0, 1]: 12.92 c below 0.0031308, else 1.055 c^(1/2.4) - 0.055."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)


def display_pixels(radiance, exposure_stops: float = 0.0, tonemap: str = "clamp") -> np.ndarray:
    """8-bit sRGB of the tone-mapped radiance, round(255 srgb_encode(tone_map(L))): what a PNG
    holds and the window shows. A big float32 image goes through :class:`DisplayLevels`, the
    same bytes in a fraction of the time."""
    radiance = np.asarray(radiance)
    if radiance.dtype == np.float32 and radiance.size >= LEVELS_MIN_VALUES:
        levels = display_levels(float(exposure_stops), tonemap)
        if levels is not None:
            return levels.encode(radiance)
    return display_pixels_exact(radiance, exposure_stops, tonemap)


def display_pixels_exact(radiance, exposure_stops: float = 0.0, tonemap: str = "clamp") -> np.ndarray:
    """:func:`display_pixels` evaluated in float64 per value (the definition the tables reproduce)."""
    return np.round(srgb_encode(tone_map(radiance, exposure_stops, tonemap)) * 255.0).astype(np.uint8)


# Below this many values the float64 evaluation is cheaper than building the tables.
LEVELS_MIN_VALUES = 1 << 16
# A float32's bits shifted right by this give its bucket: 9 of the 23 mantissa bits stay, so a
# bucket spans at most 2^-9 of its value, well under the closest two levels (0.9% apart, at white).
_BUCKET_SHIFT = 14
_NEVER = np.uint32(0xFFFFFFFF)
_POSITIVE_INF_BITS = 0x7F800000


class DisplayLevels:
    """:func:`display_pixels_exact` for float32 input, from where each 8-bit level starts.

    The code is non-decreasing in L (every step of tone_map, srgb_encode and the rounding is),
    and so is a non-negative float32's bit pattern read as an integer. So code(L) is the count of
    levels k = 1..255 whose threshold bits t_k (the smallest float32 with code >= k, found by
    bisection on the exact function) are <= bits(L). Per bucket of bits >> _BUCKET_SHIFT:
    ``base`` counts the thresholds at or below the bucket's start, ``inside`` holds the one
    threshold inside it less one (or _NEVER), so code = base + (bits > inside). Negative values
    and NaNs (black) get base 0; the bucket of +inf (white) has base 255 and inside = bits(+inf),
    so the NaNs that share it wrap round to 0 in uint8.
    """

    def __init__(self, thresholds: np.ndarray):
        buckets = 1 << (32 - _BUCKET_SHIFT)
        start = thresholds >> _BUCKET_SHIFT
        at_start = (thresholds & ((1 << _BUCKET_SHIFT) - 1)) == 0
        counted_from = np.where(at_start, start, start + 1)
        self.base = np.cumsum(np.bincount(counted_from, minlength=buckets + 1)[:buckets]).astype(np.uint8)
        self.inside = np.full(buckets, _NEVER, dtype=np.uint32)
        self.inside[start[~at_start]] = thresholds[~at_start] - 1
        infinite = _POSITIVE_INF_BITS >> _BUCKET_SHIFT
        self.base[infinite + 1 :] = 0
        self.inside[infinite + 1 :] = _NEVER
        self.inside[infinite] = _POSITIVE_INF_BITS
        # Exact only with at most one threshold inside any bucket (checked by display_levels).
        self.exact = not np.any(np.diff(start[~at_start]) == 0)  # thresholds are sorted

    def encode(self, radiance: np.ndarray) -> np.ndarray:
        bits = np.ascontiguousarray(radiance, dtype=np.float32).view(np.uint32)  # contiguous: strided reads are slower
        bucket = bits >> _BUCKET_SHIFT
        codes = self.base.take(bucket)
        codes += bits > self.inside.take(bucket)
        return codes


@functools.lru_cache(maxsize=8)
def display_levels(exposure_stops: float, tonemap: str) -> DisplayLevels | None:
    """The :class:`DisplayLevels` of one exposure and operator, or None where two levels share a
    bucket (then :func:`display_pixels` evaluates every value)."""
    levels = np.arange(1, 256)
    low = np.zeros(255, dtype=np.int64)  # code(low) < k is not yet known
    high = np.full(255, _POSITIVE_INF_BITS, dtype=np.int64)  # code(+inf) = 255 >= k
    while np.any(low < high):
        middle = (low + high) // 2
        reached = display_pixels_exact(middle.astype(np.uint32).view(np.float32), exposure_stops, tonemap) >= levels
        high = np.where(reached, middle, high)
        low = np.where(reached, low, middle + 1)
    table = DisplayLevels(high.astype(np.uint32))
    return table if table.exact else None
