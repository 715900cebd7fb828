"""Image output: sRGB-encoded PNGs and float .npy files, written atomically.

A write goes to a temporary file beside the target and is renamed over it, so
a failure leaves no partial file and an existing file intact.
"""

from __future__ import annotations

import os
import tempfile

import numpy as np

from .errors import OutputError


def srgb_encode(linear: np.ndarray, exposure_stops: float = 0.0, tonemap: str = "clamp") -> np.ndarray:
    """8-bit sRGB of the tone-mapped L (viewer/tonemap.py; by default clamp(L, 0, 1)):
    12.92 c below 0.0031308, else 1.055 c^(1/2.4) - 0.055."""
    from .tonemap import display_pixels

    return display_pixels(linear, exposure_stops, tonemap)


def _atomic_write(path: str, write) -> None:
    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path))
    if os.path.isdir(path):
        raise OutputError(f"{path}: is a directory, cannot write an image there")
    if not os.path.isdir(directory):
        raise OutputError(f"{path}: cannot write: directory {directory} does not exist")
    try:
        fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=os.path.splitext(path)[1], dir=directory)
    except OSError as exc:
        raise OutputError(f"{path}: cannot write: {exc.strerror or exc}") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
        os.replace(tmp, path)
    except OSError as exc:
        raise OutputError(f"{path}: cannot write: {exc.strerror or exc}") from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def write_png(path: str, image: np.ndarray, exposure_stops: float = 0.0, tonemap: str = "clamp") -> None:
    """PNG of the (H, W, 3 or 4) linear image: sRGB-encoded tone-mapped L_e (default clamp(L_e, 0, 1)), RGB."""
    from PIL import Image

    pixels = srgb_encode(image[..., :3], exposure_stops, tonemap)
    _atomic_write(path, lambda fh: Image.fromarray(pixels, "RGB").save(fh, format="PNG"))


def write_npy(path: str, image: np.ndarray) -> None:
    """The float32 (H, W, 4) array as rendered (linear, unclamped)."""
    _atomic_write(path, lambda fh: np.save(fh, np.asarray(image, dtype=np.float32)))


def write_exr(path: str, image: np.ndarray) -> None:
    """OpenEXR of the (H, W, 4) image as rendered: float32 R, G, B linear L_e and A = coverage,
    ZIP-compressed (lossless), so reading it back gives the array bit for bit."""
    import OpenEXR

    pixels = np.ascontiguousarray(image, dtype=np.float32)
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}

    def write(fh):
        with OpenEXR.File(header, {"RGBA": pixels}) as exr:
            exr.write(fh)

    _atomic_write(path, write)


def read_exr(path: str) -> np.ndarray:
    """The (H, W, 4) float32 RGBA of an EXR written by :func:`write_exr`."""
    import OpenEXR

    with OpenEXR.File(os.fspath(path)) as exr:
        return np.array(exr.channels()["RGBA"].pixels, dtype=np.float32)


IMAGE_FORMATS = (".png", ".exr")


def image_writer(path: str, exposure_stops: float = 0.0, tonemap: str = "clamp"):
    """A function writing one (H, W, 4) image to ``path`` in the format its extension names
    (PNG: tone-mapped 8-bit sRGB; EXR: linear float); OutputError for any other extension."""
    extension = os.path.splitext(os.fspath(path))[1].lower()
    if extension == ".png":
        return lambda image: write_png(path, image, exposure_stops, tonemap)
    if extension == ".exr":
        return lambda image: write_exr(path, image)
    raise OutputError(f"{path}: unknown image format {extension or '(no extension)'}; "
                      f"expected one of {', '.join(IMAGE_FORMATS)}")
