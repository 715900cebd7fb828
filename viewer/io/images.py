"""Image output: sRGB-encoded PNGs, float EXR and .npy files, animations; each written
atomically with an ordinary file mode (:mod:`viewer.io.atomic`)."""

from __future__ import annotations

import os
import struct
import tempfile
import zlib

import numpy as np

from ..errors import OutputError, ViewerError
from ..tonemap import display_pixels
from .atomic import atomic_write


def to_srgb8(image, exposure: float = 0.0, tonemap: str = "clamp") -> np.ndarray:
    """The 8-bit picture of a rendered (H, W, 4) float frame: uint8 (H, W, 4), RGB exactly as
    :func:`write_png` stores it (the sRGB encoding (viewer.tonemap.display_pixels) of the tone-mapped L_e: exposure in stops,
    tone map clamp | reinhard | aces) and A = round(255 coverage). An (H, W, 3) image gets A = 255."""
    from ..tonemap import TONEMAP_CODES, check_exposure

    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] not in (3, 4):
        raise ViewerError(f"to_srgb8: expected an (H, W, 4) or (H, W, 3) image, got shape {image.shape}")
    if tonemap not in TONEMAP_CODES:
        raise ViewerError(f"tonemap: must be one of {', '.join(TONEMAP_CODES)}, got {tonemap!r}")
    out = np.empty(image.shape[:2] + (4,), dtype=np.uint8)
    out[..., :3] = display_pixels(image[..., :3], check_exposure(exposure), tonemap)
    if image.shape[2] == 4:
        coverage = np.nan_to_num(np.asarray(image[..., 3], dtype=np.float64), nan=0.0)
        out[..., 3] = np.round(np.clip(coverage, 0.0, 1.0) * 255.0)
    else:
        out[..., 3] = 255
    return out


def write_png(path: str, image: np.ndarray, exposure_stops: float = 0.0, tonemap: str = "clamp") -> None:
    """PNG of the (H, W, 3 or 4) linear image: sRGB-encoded tone-mapped L_e (default clamp(L_e, 0, 1)), RGB."""
    pixels = display_pixels(image[..., :3], exposure_stops, tonemap)
    data = encode_png(pixels)
    atomic_write(path, lambda fh: fh.write(data), "an image")


# zlib level 4, no row filters: several times faster than Pillow's default (level 6, a filter
# chosen per row) for files somewhat larger (docs/speed.md, "Where the code's constants come from").
PNG_ZLIB_LEVEL = 4
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def encode_png(pixels: np.ndarray) -> bytes:
    """The PNG file of (H, W, 3) uint8 RGB: IHDR (8 bits, colour type 2), one IDAT holding the
    zlib stream of the rows, each with filter type 0 (none), and IEND."""
    height, width, _ = pixels.shape
    rows = np.zeros((height, 1 + 3 * width), dtype=np.uint8)  # the leading 0 of each row: no filter
    rows[:, 1:] = pixels.reshape(height, 3 * width)
    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return b"".join(
        (
            _PNG_SIGNATURE,
            _png_chunk(b"IHDR", header),
            _png_chunk(b"IDAT", zlib.compress(rows, PNG_ZLIB_LEVEL)),
            _png_chunk(b"IEND", b""),
        )
    )


def _png_chunk(kind: bytes, data: bytes) -> bytes:
    return b"".join((struct.pack(">I", len(data)), kind, data, struct.pack(">I", zlib.crc32(data, zlib.crc32(kind)))))


def write_npy(path: str, image: np.ndarray) -> None:
    """The float32 (H, W, 4) array as rendered (linear, unclamped)."""
    atomic_write(path, lambda fh: np.save(fh, np.asarray(image, dtype=np.float32)), "an image")


def write_exr(path: str, image: np.ndarray) -> None:
    """OpenEXR of the (H, W, 4) image as rendered: float32 R, G, B linear L_e and A = coverage,
    ZIP-compressed (lossless), so reading it back gives the array bit for bit."""
    import OpenEXR

    pixels = np.ascontiguousarray(image, dtype=np.float32)
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}

    def write(fh):
        with OpenEXR.File(header, {"RGBA": pixels}) as exr:
            exr.write(fh)

    atomic_write(path, write, "an image")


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
    raise OutputError(
        f"{path}: unknown image format {extension or '(no extension)'}; expected one of {', '.join(IMAGE_FORMATS)}"
    )


ANIMATION_FORMATS = (".gif", ".webp", ".png", ".mp4")


def animation_writer(path: str, fps: float):
    """A function writing (N, H, W, 3) uint8 sRGB frames to ``path``, looping once through them:
    GIF (256 colours a frame), lossless WebP, APNG for .png, H.264 MP4 where imageio-ffmpeg is
    installed. Checked before anything is rendered: OutputError for another extension or MP4
    without imageio-ffmpeg."""
    extension = os.path.splitext(os.fspath(path))[1].lower()
    if extension not in ANIMATION_FORMATS:
        raise OutputError(
            f"{path}: unknown animation format {extension or '(no extension)'}; "
            f"expected one of {', '.join(ANIMATION_FORMATS)}"
        )
    if extension == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise OutputError(
                f"{path}: MP4 needs imageio-ffmpeg (pip install 'phong-viewer[video]'); or write .gif, .webp or .png"
            ) from None
        return lambda frames: _write_mp4(path, frames, fps)
    return lambda frames: _write_pillow_animation(path, frames, fps, extension)


def _write_pillow_animation(path: str, frames: np.ndarray, fps: float, extension: str) -> None:
    from PIL import Image

    images = [Image.fromarray(np.ascontiguousarray(f), "RGB") for f in frames]
    options = {"save_all": True, "append_images": images[1:], "duration": round(1000.0 / fps), "loop": 0}
    fmt = {".gif": "GIF", ".webp": "WEBP", ".png": "PNG"}[extension]
    if fmt == "WEBP":
        options.update(lossless=True, quality=100, method=4)
    if fmt == "GIF":
        options.update(optimize=False, disposal=1)
    atomic_write(path, lambda fh: images[0].save(fh, format=fmt, **options), "an image")


def _write_mp4(path: str, frames: np.ndarray, fps: float) -> None:
    """H.264 (yuv420p, so each side padded to an even size by repeating the last row/column);
    ffmpeg writes a file by name: into a private temporary, copied into the atomic write."""
    import imageio_ffmpeg

    count, height, width = frames.shape[:3]
    frames = np.pad(frames, ((0, 0), (0, height % 2), (0, width % 2), (0, 0)), mode="edge")
    with tempfile.TemporaryDirectory(prefix="viewer-mp4-") as scratch:
        movie = os.path.join(scratch, "movie.mp4")
        writer = imageio_ffmpeg.write_frames(
            movie, (frames.shape[2], frames.shape[1]), fps=fps, quality=8, macro_block_size=1
        )
        writer.send(None)
        for frame in frames:
            writer.send(np.ascontiguousarray(frame))
        writer.close()
        with open(movie, "rb") as fh:
            data = fh.read()
    atomic_write(path, lambda fh: fh.write(data), "an image")
