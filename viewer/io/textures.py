"""Texture maps: images read once, decoded to linear float texels that both renderers share.

A :class:`Texture` holds (H, W, 4) float32 texels, row 0 the image's *bottom* row, so a
texture coordinate (u, v) with v up (OBJ's convention; trimesh turns glTF's into it) reads
row floor(v H). Colour maps (k_d, k_s) are sRGB-encoded and decoded here, before any
filtering; shininess maps are linear. Sampling (bilinear, repeat, no mipmaps) lives in
``shaders/texture.glsl`` and its twin :mod:`viewer.reference.texture`.

A map that cannot be used never stops a mesh from loading: :func:`load_texture` returns
None and one warning line names the file (:func:`warn`), and the material keeps its factor.
"""

from __future__ import annotations

import contextvars
import os
import sys
from dataclasses import dataclass

import numpy as np

from ..errors import one_line

# A side longer than this is refused (GL_MAX_TEXTURE_SIZE is at least 16384 on llvmpipe;
# 8192^2 float32 RGBA texels are already 1 GiB).
MAX_TEXTURE_SIDE = 8192
# The material inputs that may come from a map, in the order of the shader's texture units.
MAP_NAMES = ("kd", "ks", "shininess")
COLOUR_MAPS = ("kd", "ks")


# The scene field whose mesh is being read ("scene.toml: objects[0].mesh"), set by the scene
# loader, so a warning names the field too. A ContextVar: the viewer loads in a thread.
WARNING_CONTEXT: contextvars.ContextVar[str | None] = contextvars.ContextVar("material_warning_context", default=None)


def warn(file, message: str) -> None:
    """One warning line on stderr, naming the file (and the scene field being read): bad
    material input has a fallback."""
    where = WARNING_CONTEXT.get()
    prefix = f"{one_line(where)}: " if where else ""
    sys.stderr.write(f"warning: {prefix}{one_line(file)}: {' '.join(str(message).split())}\n")


@dataclass(frozen=True, eq=False)
class Texture:
    """Linear texels (H, W, 4) float32, row 0 at v = 0 (the image's bottom row)."""

    texels: np.ndarray
    name: str = ""

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in texels."""
        return int(self.texels.shape[1]), int(self.texels.shape[0])


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """The sRGB decoding: c/12.92 for c <= 0.04045, else ((c + 0.055)/1.055)^2.4 (float64)."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def texture_from_array(values, colour: bool, name: str = "") -> Texture:
    """A texture from encoded values in [0, 1], (H, W), (H, W, 1|3|4), row 0 the image's top row."""
    values = np.asarray(values, dtype=np.float64)
    if values.ndim == 2:
        values = values[..., None]
    if values.shape[-1] == 1:
        values = np.repeat(values, 3, axis=-1)
    rgb = values[..., :3]
    linear = srgb_to_linear(rgb) if colour else rgb
    texels = np.ones(rgb.shape[:2] + (4,), dtype=np.float32)
    texels[..., :3] = np.clip(linear, 0.0, None)[::-1]
    return Texture(np.ascontiguousarray(texels), name)


def load_texture(path: str, colour: bool, where: str) -> Texture | None:
    """The map at ``path`` decoded to linear texels, or None (with one warning line naming
    ``where``, the material file, and the image) for a missing, unreadable or oversized image."""
    from PIL import Image

    if not os.path.isfile(path):
        warn(where, f"texture {path} not found; the map is ignored")
        return None
    try:
        with Image.open(path) as image:
            if max(image.size) > MAX_TEXTURE_SIDE:
                warn(
                    where,
                    f"texture {path} is {image.size[0]}x{image.size[1]}, larger than "
                    f"{MAX_TEXTURE_SIDE} on a side; the map is ignored",
                )
                return None
            encoded = image_values(image)
    except Exception as exc:  # PIL raises many kinds (and DecompressionBombError): all mean unusable
        warn(where, f"texture {path} cannot be read ({type(exc).__name__}: {exc}); the map is ignored")
        return None
    return texture_from_array(encoded, colour, os.path.basename(path))


def image_values(image) -> np.ndarray:
    """A PIL image's colour channels as encoded values in [0, 1] (H, W, 3), top row first."""
    if image.mode in ("I;16", "I;16B", "I;16L", "I"):
        data = np.asarray(image, dtype=np.float64)
        scale = 65535.0 if image.mode.startswith("I;16") or data.max() > 255 else 255.0
        return np.repeat((data / scale)[..., None], 3, axis=-1)
    if image.mode == "F":
        return np.repeat(np.asarray(image, dtype=np.float64)[..., None], 3, axis=-1)
    return np.asarray(image.convert("RGB"), dtype=np.float64) / 255.0
