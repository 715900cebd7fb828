"""The PNG writer: any 8-bit RGB image decodes (with Pillow) to exactly its pixels."""

from __future__ import annotations

import io
import struct
import zlib

import numpy as np
import pytest
from PIL import Image

from viewer.io.images import PNG_ZLIB_LEVEL, encode_png, write_png
from viewer.tonemap import display_pixels_exact


@pytest.mark.parametrize("shape", [(1, 1), (2, 3), (37, 61), (256, 255)])
def test_png_decodes_to_the_same_pixels(shape):
    pixels = np.random.default_rng(sum(shape)).integers(0, 256, (*shape, 3), dtype=np.uint8)
    data = encode_png(pixels)
    Image.open(io.BytesIO(data)).verify()  # signature, chunk order and every CRC
    decoded = Image.open(io.BytesIO(data))
    assert decoded.mode == "RGB" and decoded.size == (shape[1], shape[0])
    np.testing.assert_array_equal(np.asarray(decoded), pixels)


def test_png_holds_header_rows_and_end_only():
    pixels = np.arange(2 * 4 * 3, dtype=np.uint8).reshape(2, 4, 3)
    data = encode_png(pixels)
    chunks, at = [], 8
    while at < len(data):
        length, kind = struct.unpack(">I4s", data[at : at + 8])
        chunks.append((kind, data[at + 8 : at + 8 + length]))
        at += 12 + length
    assert [kind for kind, _ in chunks] == [b"IHDR", b"IDAT", b"IEND"]
    assert chunks[0][1] == struct.pack(">IIBBBBB", 4, 2, 8, 2, 0, 0, 0)
    raw = zlib.decompress(chunks[1][1])
    assert raw == b"".join(b"\x00" + row.tobytes() for row in pixels)  # filter 0 on every row
    assert chunks[1][1] == zlib.compress(raw, PNG_ZLIB_LEVEL)


def test_write_png_holds_the_display_pixels_of_the_frame(tmp_path):
    frame = np.random.default_rng(5).random((300, 400, 4), dtype=np.float32) * 1.5  # over 2^16 values
    frame[0, 0, :3] = (np.nan, np.inf, -1.0)
    write_png(str(tmp_path / "f.png"), frame, 0.75, "aces")
    np.testing.assert_array_equal(
        np.asarray(Image.open(tmp_path / "f.png")), display_pixels_exact(frame[..., :3], 0.75, "aces")
    )


def test_every_writer_is_the_one_atomic_write(tmp_path):
    """Bench results and figures write as images and scenes do (viewer/io/atomic.py): the old file
    intact and no temporary left when the write fails, one line naming the path, the ordinary mode."""
    import os

    from viewer.bench.results import write_text
    from viewer.errors import OutputError
    from viewer.io.atomic import atomic_write, ordinary_file_mode

    path = tmp_path / "summary.md"
    write_text(str(path), "first\n")
    assert path.read_text() == "first\n" and (os.stat(path).st_mode & 0o777) == ordinary_file_mode()

    def fails(fh):
        fh.write(b"half")
        raise OSError(28, "No space left on device")

    with pytest.raises(OutputError, match=r"summary\.md: cannot write: No space left on device"):
        atomic_write(str(path), fails)
    assert path.read_text() == "first\n" and sorted(os.listdir(tmp_path)) == ["summary.md"]
    with pytest.raises(OutputError, match="is a directory, cannot write a result there"):
        write_text(str(tmp_path), "x")
