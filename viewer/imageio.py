"""Image output: sRGB-encoded PNGs and float .npy files, written atomically.

A write goes to a temporary file beside the target and is renamed over it, so
a failure leaves no partial file and an existing file intact. The file gets the mode an
ordinary ``open(path, "w")`` would give it (0666 less the umask; 0644 under umask 022),
not the temporary file's private 0600.
"""

from __future__ import annotations

import os
import tempfile
import threading

import numpy as np

from .errors import OutputError


def srgb_encode(linear: np.ndarray) -> np.ndarray:
    """8-bit sRGB of clamp(L, 0, 1): 12.92 L below 0.0031308, else 1.055 L^(1/2.4) - 0.055."""
    c = np.clip(np.nan_to_num(linear, nan=0.0, posinf=1.0, neginf=0.0), 0.0, 1.0)
    encoded = np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)
    return np.round(encoded * 255.0).astype(np.uint8)


_UMASK_LOCK = threading.Lock()


def ordinary_file_mode() -> int:
    """0o666 less the process umask: the mode open() gives a new file."""
    with _UMASK_LOCK:  # reading the umask means setting it; no other thread may see the 0
        umask = os.umask(0)
        os.umask(umask)
    return 0o666 & ~umask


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
            os.fchmod(fh.fileno(), ordinary_file_mode())
            write(fh)
        os.replace(tmp, path)
    except OSError as exc:
        raise OutputError(f"{path}: cannot write: {exc.strerror or exc}") from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def write_png(path: str, image: np.ndarray) -> None:
    """PNG of the (H, W, 3 or 4) linear image: sRGB-encoded clamp(L_e, 0, 1), RGB."""
    from PIL import Image

    pixels = srgb_encode(image[..., :3])
    _atomic_write(path, lambda fh: Image.fromarray(pixels, "RGB").save(fh, format="PNG"))


def write_npy(path: str, image: np.ndarray) -> None:
    """The float32 (H, W, 4) array as rendered (linear, unclamped)."""
    _atomic_write(path, lambda fh: np.save(fh, np.asarray(image, dtype=np.float32)))
