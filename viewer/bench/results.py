"""The accuracy study's results.csv (its columns, written and read back), and atomic text output
for every study."""

from __future__ import annotations

import csv
import io

import numpy as np

from ..io.atomic import atomic_write_text

# (name, type, meaning): results.csv's columns, in order. Empty cell = not applicable.
COLUMNS = [
    ("variant", str, "what was rendered"),
    ("group", str, "the question: tessellation, normalisation, specular, precision, power, sampling, reference"),
    ("renderer", str, "gpu (OpenGL), reference (NumPy rasteriser), analytic (exact sphere)"),
    ("mesh", str, "builtin mesh (icosphereK: 20 4^K faces); 'exact' for the analytic sphere"),
    ("faces", int, "triangles (0 for the analytic sphere)"),
    ("shading", str, "fragment | vertex (Gouraud)"),
    ("specular", str, "phong | blinn"),
    ("shininess", float, "the variant's exponent"),
    ("renormalize", int, "1: interpolated normal renormalised per fragment"),
    ("precision", str, "float32 | half (lighting inputs rounded to binary16)"),
    ("specular_power", str, "pow | schlick (c/(s - s c + c))"),
    ("samples", int, "MSAA samples per pixel"),
    ("supersample", int, "k: rendered k x k the size, box-filtered"),
    ("samples_effective", int, "samples per pixel as rendered, read off the edge pixels' coverage"),
    ("dtype", str, "arithmetic: float32 (GPU) or the reference's dtype"),
    ("truth_specular", str, "the exact model the variant is judged against"),
    ("truth_shininess", float, "and its shininess"),
    ("width", int, "frame width, pixels"),
    ("height", int, "frame height, pixels"),
    ("status", str, "ok, or why the variant could not run"),
    ("rms", float, "RMS error over the object pixels, linear L_e, per channel"),
    ("max_abs", float, "max abs error over the object pixels, linear"),
    ("psnr_srgb", float, "PSNR of the 8-bit sRGB encoding over the object pixels, dB"),
    ("share_off_srgb", float, "share of object pixels off by more than 1/255 in 8-bit sRGB"),
    ("interior_rms", float, "RMS error off the silhouette band, linear"),
    ("highlight_rms", float, "RMS error in the highlight (exact S >= 0.1, off the band), linear"),
    ("highlight_max", float, "max abs error in the highlight, linear"),
    ("edge_rms", float, "RMS error in the silhouette band, linear"),
    ("edge_max", float, "max abs error in the silhouette band, linear"),
    (
        "rms_vs_f64_same_mesh",
        float,
        "RMS vs the float64 reference of the same mesh with the exact model "
        "(interior, one sample): the shading/arithmetic error alone",
    ),
    ("object_pixels", int, "pixels in the object region"),
    ("highlight_pixels", int, "pixels in the highlight region"),
    ("edge_pixels", int, "pixels in the silhouette band"),
    ("gpu_ms", float, "GPU time per frame, timer query, median"),
    ("frame_ms", float, "render time per frame, wall clock to glFinish (NumPy: its render time), median"),
    ("wall_ms", float, "whole frame with readback, median (NumPy: its render time)"),
    ("frames", int, "frames (or NumPy renders) timed for each median, all rounds together"),
    ("rounds", int, "interleaved timing rounds over all variants the frames came from"),
]
COLUMN_NAMES = [c[0] for c in COLUMNS]


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(int(value))
    if isinstance(value, float):
        if np.isnan(value):
            return ""
        return f"{value:.6g}"
    return str(value)


def write_csv(path: str, rows: list[dict]) -> None:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(COLUMN_NAMES)
    for row in rows:
        writer.writerow([_cell(row.get(name)) for name in COLUMN_NAMES])
    write_text(path, buffer.getvalue())


def read_csv(path: str) -> list[dict]:
    """results.csv back as typed rows (empty cells: None)."""
    types = dict((name, kind) for name, kind, _ in COLUMNS)
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    return [
        {k: (types[k](float(v)) if types[k] is int else types[k](v)) if v != "" else None for k, v in row.items()}
        for row in rows
    ]


def write_text(path: str, text: str) -> None:
    """Write ``text`` to ``path`` atomically (:mod:`viewer.io.atomic`)."""
    atomic_write_text(path, text, "a result")
