"""What viewer_snapshot reads and writes: baselines (the frame exactly, in a compressed
.npz) and a failure's pictures and the run's HTML page (docs/snapshots.md)."""

from __future__ import annotations

import html
import io
import os
import zipfile

import numpy as np

BASELINE_FORMAT = "viewer-snapshot-1"
PICTURES = ("expected", "actual", "error")
PICTURE_FILES = frozenset(name + ".png" for name in PICTURES)
LEGEND = "legend.png"  # the error pictures' colour scale, beside index.html
INDEX_START = "<!doctype html><meta charset='utf-8'><title>viewer_snapshot failures</title>"


def write_baseline(path: str, image: np.ndarray) -> None:
    """The frame, float32 (H, W, 4), exactly, in a compressed .npz written atomically: its
    bytes stored as 4 planes (every value's first byte, then its second...), which zlib packs
    ~30% smaller than the plain array (the exponents and high bytes repeat; docs/snapshots.md)."""
    from ..io.atomic import atomic_write

    image = np.ascontiguousarray(image, dtype="<f4")
    planes = np.ascontiguousarray(image.view(np.uint8).reshape(-1, 4).T)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    atomic_write(
        path,
        lambda fh: np.savez_compressed(
            fh, format=np.array(BASELINE_FORMAT), shape=np.array(image.shape), planes=planes
        ),
        "a baseline",
    )


def _member(archive: zipfile.ZipFile, name: str) -> np.ndarray:
    """One array of the archive, read as NumPy's format writes it, without np.load's copies
    (np.load reads a member in chunks and copies it: twice the time of zlib's decompression)."""
    data = archive.read(name + ".npy")
    stream = io.BytesIO(data)
    version = np.lib.format.read_magic(stream)
    header = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
    shape, fortran_order, dtype = header(stream)
    if dtype.hasobject or fortran_order:
        raise ValueError(f"{name}: not a plain array")
    return np.frombuffer(data, dtype, offset=stream.tell()).reshape(shape)


def read_baseline(path: str) -> np.ndarray:
    """The float32 (H, W, 4) frame :func:`write_baseline` stored."""
    try:
        with zipfile.ZipFile(path) as archive:
            if str(_member(archive, "format")) != BASELINE_FORMAT:
                raise KeyError("format")
            shape = tuple(int(n) for n in _member(archive, "shape"))
            planes = _member(archive, "planes")
    except (KeyError, ValueError, zipfile.BadZipFile):
        raise ValueError(f"{path}: not a viewer_snapshot baseline ({BASELINE_FORMAT})") from None
    if planes.dtype != np.uint8 or planes.shape != (4, int(np.prod(shape))):
        raise ValueError(f"{path}: not a viewer_snapshot baseline ({BASELINE_FORMAT})")
    values = np.empty((planes.shape[1], 4), np.uint8)
    for byte in range(4):  # one plane at a time: ~6x faster than a transposed copy
        values[:, byte] = planes[byte]
    return values.view("<f4").reshape(shape).astype(np.float32, copy=False)


def write_pictures(folder: str, actual: np.ndarray, expected: np.ndarray, error: np.ndarray | None) -> None:
    """``folder``/expected.png, actual.png (sRGB of clamp, as `render -o` writes) and
    error.png (e on the error view's log scale) where ``error`` is given."""
    from ..app.errorview.comparison import heat_colors
    from ..io.images import encode_png, write_png

    os.makedirs(folder, exist_ok=True)
    write_png(os.path.join(folder, "expected.png"), expected)
    write_png(os.path.join(folder, "actual.png"), actual)
    if error is not None:
        data = encode_png(np.ascontiguousarray(heat_colors(error)[..., :3]))
        with open(os.path.join(folder, "error.png"), "wb") as fh:
            fh.write(data)


def write_index(path: str, failures: list[dict]) -> None:
    """The HTML page of ``failures`` (dicts: nodeid, folder, line, pictures), each linking its pictures."""
    from ..app.errorview.comparison import HEAT_RANGE
    from ..io.atomic import atomic_write

    low, high = HEAT_RANGE
    directory = os.path.dirname(path)
    sections = []
    for failure in failures:
        folder = os.path.relpath(failure["folder"], directory)
        figures = "".join(
            f"<figure><a href='{html.escape(folder)}/{name}.png'><img src='{html.escape(folder)}/{name}.png'></a>"
            f"<figcaption>{name}</figcaption></figure>"
            for name in failure["pictures"]
        )
        anchor = html.escape(os.path.basename(failure["folder"]))
        sections.append(
            f"<section id='{anchor}'><h2><a href='#{anchor}'>{html.escape(failure['nodeid'])}</a></h2>"
            f"<p>{html.escape(failure['line'])}</p>{figures}</section>"
        )
    contents = "".join(
        f"<li><a href='#{html.escape(os.path.basename(f['folder']))}'>{html.escape(f['nodeid'])}</a></li>"
        for f in failures
    )
    page = (
        INDEX_START
        + "<style>body{font-family:sans-serif;background:#222;color:#eee}a{color:#9cf}figure{display:inline-block;"
        "margin:4px}img{image-rendering:pixelated;min-width:240px}</style>"
        f"<h1>{len(failures)} failing snapshot(s)</h1><ul>{contents}</ul>"
        "<p>error: e = max over RGB of |L - L_expected| / max(1, |L_expected|), log scale; coverage "
        f"mismatches white</p><p>{low:g} <img src='{LEGEND}' style='min-width:256px;vertical-align:middle'> "
        f"{high:g}</p>\n" + "\n".join(sections)
    )
    os.makedirs(directory, exist_ok=True)
    write_legend(os.path.join(directory, LEGEND))
    atomic_write(path, lambda fh: fh.write(page.encode("utf-8")), "the results page")


def write_legend(path: str) -> None:
    """The error pictures' colour scale, low to high (the error view's heat_legend), 256 x 16."""
    from ..app.errorview.comparison import heat_legend
    from ..io.atomic import atomic_write
    from ..io.images import encode_png

    strip = np.repeat(heat_legend(256)[..., :3], 16, axis=0)
    data = encode_png(np.ascontiguousarray(strip))
    atomic_write(path, lambda fh: fh.write(data), "the colour scale")


def is_index(path: str) -> bool:
    """Whether ``path`` is a page :func:`write_index` wrote."""
    try:
        with open(path, encoding="utf-8") as fh:
            return fh.read(len(INDEX_START)) == INDEX_START
    except (OSError, UnicodeDecodeError):
        return False
