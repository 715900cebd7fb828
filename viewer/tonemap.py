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
        raise ViewerError(f"--exposure {stops}: must be a number of stops between "
                          f"-{EXPOSURE_STOPS_LIMIT:g} and {EXPOSURE_STOPS_LIMIT:g}")
    return float(stops)


def tone_map(radiance, exposure_stops: float = 0.0, operator: int | str = TONEMAP_CLAMP) -> np.ndarray:
    """T(max(L 2^exposure_stops, 0)) per channel, in [0, 1] (float64)."""
    operator = TONEMAP_CODES[operator] if isinstance(operator, str) else operator
    x = np.nan_to_num(np.asarray(radiance, dtype=np.float64), nan=0.0, posinf=np.inf, neginf=0.0)
    x = np.clip(x * 2.0 ** exposure_stops, 0.0, TONEMAP_RADIANCE_MAX)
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
    """8-bit sRGB of the tone-mapped radiance: what a PNG holds and the window shows."""
    return np.round(srgb_encode(tone_map(radiance, exposure_stops, tonemap)) * 255.0).astype(np.uint8)
