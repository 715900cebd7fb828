"""Twin of ``shaders/lighting.glsl`` in NumPy: same names, arguments, symbols and guards.

Every function takes arrays of shape (..., 3) for vectors and (...) for scalars
(or broadcastable), in any float dtype; the reference renderer uses float64.
tests/test_lighting.py keeps the two paired (names, arguments, guard constants) and checks
that they agree on many random inputs; tests/test_stability_lighting.py on adversarial ones.
"""

from __future__ import annotations

import contextvars
from collections.abc import Mapping
from contextlib import contextmanager
from types import MappingProxyType
from typing import NamedTuple

import numpy as np

SPECULAR_NONE = 0
SPECULAR_PHONG = 1
SPECULAR_BLINN = 2

# Vectors shorter than this have no direction (1e-15 units; float32 squares stay normal).
MIN_LENGTH_SQUARED = 1e-30
# F_att's denominator is kept at or above this, so F_att <= 1e12 (light touching the surface).
ATTENUATION_DENOMINATOR_MIN = 1e-12
# specular_lobe: vectors whose |x|^2 is this close to 1 are unit (a normalised float32 vector
# is off by at most ~3.5e-7); below LOBE_SERIES_LIMIT the cosine comes from k = 1 - cos.
UNIT_LENGTH_TOLERANCE = 1e-5
LOBE_SERIES_LIMIT = 0.05
# Shininess below this counts as 0 (0^0 = 1): GPUs flush float32 subnormals to zero, so a
# shininess of 1e-45 would be 0 on the GPU and not in float64, and 0^s jumps from 0 to 1 there.
MIN_SHININESS = 1e-30


# Term views (TERM_VIEW): which term of L_o light_contribution returns; codes as in lighting.glsl.
TERM_ALL = 0
TERM_AMBIENT = 1
TERM_DIFFUSE = 2
TERM_SPECULAR = 3
TERM_LIGHT = 4

# The GLSL's PRECISION_HALF, SPECULAR_POW_SCHLICK and TERM_VIEW defines switch code on for a whole
# program; their twin is this context variable, set for one frame by `compiled_with` (the reference
# pipeline does it from Features). A ContextVar, not module state: the viewer runs the reference in
# a background thread, and each thread sees only its own setting. All off by default, like the defines.
_DEFINES: contextvars.ContextVar[Mapping] = contextvars.ContextVar(
    "lighting_defines",
    default=MappingProxyType({"PRECISION_HALF": False, "SPECULAR_POW_SCHLICK": False, "TERM_VIEW": TERM_ALL}),
)
HALF_MAX = 65504.0


@contextmanager
def compiled_with(precision_half: bool = False, specular_pow_schlick: bool = False, term_view: int = TERM_ALL):
    """Evaluate the functions below as lighting.glsl compiled with these defines."""
    token = _DEFINES.set(
        {
            "PRECISION_HALF": bool(precision_half),
            "SPECULAR_POW_SCHLICK": bool(specular_pow_schlick),
            "TERM_VIEW": int(term_view),
        }
    )
    try:
        yield
    finally:
        _DEFINES.reset(token)


class Material(NamedTuple):
    ka: np.ndarray
    kd: np.ndarray
    ks: np.ndarray
    shininess: np.ndarray


def dot(a, b):
    return np.sum(a * b, axis=-1)


def to_half(x):
    """x rounded to the nearest binary16 value (ties to even), saturated at +-65504, in x's dtype."""
    x = np.asarray(x)
    dtype = x.dtype if x.dtype.kind == "f" else np.float64
    return np.clip(x, -HALF_MAX, HALF_MAX).astype(np.float16).astype(dtype)


def safe_normalize(x, fallback):
    """x/|x|, or fallback where |x|^2 <= MIN_LENGTH_SQUARED."""
    length_squared = dot(x, x)
    ok = length_squared > MIN_LENGTH_SQUARED
    scale = 1.0 / np.sqrt(np.where(ok, length_squared, 1.0))
    return np.where(ok[..., None], x * scale[..., None], fallback)


def lambert(n, l):
    """Lambert's cosine: max(n.l, 0)."""
    return np.maximum(dot(n, l), 0.0)


def reflect_light(n, l):
    """Mirror direction of l about n: r = 2(n.l)n - l."""
    return 2.0 * dot(n, l)[..., None] * n - l


def half_vector(l, v, n):
    """h = (l + v)/|l + v|; where l = -v, h is undefined and n is used."""
    return safe_normalize(l + v, n)


def specular_power(c, shininess):
    """max(c, 0)^shininess, with 0^0 = 1 (shininess < MIN_SHININESS) and c clamped to 1.

    Under SPECULAR_POW_SCHLICK: Schlick's rational c/(s - s c + c) for c > 0 (exact at c = 0, 1).
    """
    c = np.minimum(c, 1.0)
    if _DEFINES.get()["PRECISION_HALF"]:
        c = to_half(c)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        positive = np.where(c > 0.0, c, 1.0)
        if _DEFINES.get()["SPECULAR_POW_SCHLICK"]:
            powered = np.where(c > 0.0, positive / (shininess - shininess * positive + positive), 0.0)
        else:
            powered = np.where(c > 0.0, np.power(positive, shininess), 0.0)
    return np.where(shininess < MIN_SHININESS, 1.0, powered)


def specular_lobe(a, b, shininess):
    """max(a.b, 0)^shininess; near the peak, for unit a and b, from k = 1 - a.b = |a - b|^2/2.

    c^shininess = exp(shininess ln(1 - k)), ln(1 - k) = -k(1 + k/2 + k^2/3 + k^3/4 + k^4/5)
    where k < LOBE_SERIES_LIMIT: float32 keeps k to full relative precision where a.b is only
    good to ~1e-7, an error that pow(c, shininess) multiplies by shininess.
    """
    c = dot(a, b)
    if _DEFINES.get()["SPECULAR_POW_SCHLICK"] or _DEFINES.get()["PRECISION_HALF"]:
        return specular_power(c, shininess)  # the cheap variants model the plain pow path
    d = a - b
    unit = (np.abs(dot(a, a) - 1.0) <= UNIT_LENGTH_TOLERANCE) & (np.abs(dot(b, b) - 1.0) <= UNIT_LENGTH_TOLERANCE)
    k = np.where(unit, 0.5 * dot(d, d), 1.0)  # only unit vectors take the series
    near = (k < LOBE_SERIES_LIMIT) & (shininess >= MIN_SHININESS)
    log_cosine = -k * (1.0 + k * (0.5 + k * (1.0 / 3.0 + k * (0.25 + k * 0.2))))
    with np.errstate(over="ignore", under="ignore"):
        return np.where(near, np.exp(shininess * log_cosine), specular_power(c, shininess))


def phong_specular(n, l, v, shininess):
    """Phong: max(v.r, 0)^shininess, 0 where n.l <= 0."""
    r = reflect_light(n, l)
    return np.where(dot(n, l) <= 0.0, 0.0, specular_lobe(v, r, shininess))


def blinn_specular(n, l, v, shininess):
    """Blinn: max(n.h, 0)^shininess, 0 where n.l <= 0."""
    h = half_vector(l, v, n)
    return np.where(dot(n, l) <= 0.0, 0.0, specular_lobe(n, h, shininess))


def distance_attenuation(d, F):
    """F_att(d) = 1/(F0 + F1 d + F2 d^2), denominator kept >= ATTENUATION_DENOMINATOR_MIN.

    physical 1/d^2 is F = (0, 0, 1); none is F = (1, 0, 0).
    """
    F = np.asarray(F)
    return 1.0 / np.maximum(F[..., 0] + F[..., 1] * d + F[..., 2] * d * d, ATTENUATION_DENOMINATOR_MIN)


def light_contribution(n, l, v, light_radiance, material: Material, specular_model: int):
    """One light's reflected radiance before attenuation: L_s (k_d max(n.l, 0) + S), where
    ``light_radiance`` is the light's L_s (its colour times intensity).

    Under TERM_VIEW diffuse L_s k_d max(n.l, 0) alone, under specular L_s S alone.
    """
    if _DEFINES.get()["PRECISION_HALF"]:
        n, l, v = to_half(n), to_half(l), to_half(v)
    term = _DEFINES.get()["TERM_VIEW"]
    diffuse = material.kd * lambert(n, l)[..., None]
    if term == TERM_DIFFUSE:
        return light_radiance * diffuse
    if specular_model == SPECULAR_PHONG:
        specular = material.ks * phong_specular(n, l, v, material.shininess)[..., None]
    elif specular_model == SPECULAR_BLINN:
        specular = material.ks * blinn_specular(n, l, v, material.shininess)[..., None]
    else:
        specular = np.zeros_like(diffuse)  # no material is shiny
    if term == TERM_SPECULAR:
        return light_radiance * specular
    return light_radiance * (diffuse + specular)


def shade_point_light(
    p, n, v, position, light_radiance, F, material: Material, specular_model: int, light_attenuation: bool = True
):
    """Point light: l = (position - p)/d, d = |position - p|; l = n where d = 0."""
    to_light = position - p
    l = safe_normalize(to_light, n)
    reflected = light_contribution(n, l, v, light_radiance, material, specular_model)
    if light_attenuation:
        reflected = reflected * distance_attenuation(np.sqrt(dot(to_light, to_light)), F)[..., None]
    return reflected


def shade_directional_light(n, v, l, light_radiance, material: Material, specular_model: int):
    """Directional light: l = -direction/|direction|, no attenuation."""
    return light_contribution(n, l, v, light_radiance, material, specular_model)
