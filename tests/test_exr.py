"""OpenEXR output: linear float RGB and coverage as alpha, read back bit for bit."""

from __future__ import annotations

import numpy as np
import OpenEXR
from test_cli import DEFAULT, run

from viewer.io.images import read_exr, write_exr


def test_exr_round_trips_every_float32_value(tmp_path):
    rng = np.random.default_rng(3)
    image = rng.normal(scale=10.0, size=(17, 23, 4)).astype(np.float32)
    image.flat[:6] = [0.0, -0.0, 1e-45, 3.4e38, np.inf, 65504.0]  # subnormal, huge, inf, half's max
    path = tmp_path / "x.exr"
    write_exr(str(path), image)
    back = read_exr(str(path))
    assert back.dtype == np.float32
    np.testing.assert_array_equal(back.view(np.uint32), image.view(np.uint32))  # bit for bit (-0.0 too)


def test_render_exr_is_the_npy_with_coverage_as_alpha(tmp_path):
    exr, npy = tmp_path / "out.exr", tmp_path / "out.npy"
    r = run("render", DEFAULT, "-o", str(exr), "--npy", str(npy), "--size", "64x48", "--exposure", "3")
    assert r.returncode == 0, r.stderr
    image = np.load(npy)
    np.testing.assert_array_equal(read_exr(str(exr)), image)  # linear: exposure is for PNGs only
    assert 0 < image[..., 3].sum() < image[..., 3].size
    with OpenEXR.File(str(exr), separate_channels=True) as f:  # what graphics tools look for
        assert sorted(f.channels()) == ["A", "B", "G", "R"]
        assert all(c.pixels.dtype == np.float32 for c in f.channels().values())


def test_unknown_output_format_is_one_line_and_writes_nothing(tmp_path):
    out = tmp_path / "out.tif"
    r = run("render", DEFAULT, "-o", str(out))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "out.tif: unknown image format .tif" in r.stderr
    assert not out.exists()
