"""Turntables: N frames of one orbit about the camera's up axis; frame 0 is the scene's own view."""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest
from PIL import Image, ImageSequence
from test_cli import DEFAULT, run

import viewer
from viewer.figures.turntable import turntable_cameras
from viewer.scene import Camera
from viewer.transforms import orbit_camera

SIZE = "64x48"


def _frames(path):
    return [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(Image.open(path))]


def _single(tmp_path, *extra):
    png, npy = tmp_path / "single.png", tmp_path / "single.npy"
    r = run("render", DEFAULT, "-o", str(png), "--npy", str(npy), "--size", SIZE, *extra)
    assert r.returncode == 0, r.stderr
    return np.asarray(Image.open(png)), np.load(npy)


def test_apng_has_n_frames_and_the_first_is_the_render(tmp_path):
    out, npy = tmp_path / "spin.png", tmp_path / "spin.npy"
    r = run("render", DEFAULT, "--turntable", "6", "-o", str(out), "--npy", str(npy), "--size", SIZE)
    assert r.returncode == 0, r.stderr
    # not on a terminal (a pipe here): one summary line, not a line a frame
    assert r.stderr.startswith("turntable: 6/6 in ") and r.stderr.count("\n") == 1, r.stderr
    frames, stack = _frames(out), np.load(npy)
    png, image = _single(tmp_path)
    assert len(frames) == 6 and stack.shape == (6, 48, 64, 4)
    np.testing.assert_array_equal(frames[0], png)
    np.testing.assert_array_equal(stack[0], image)
    assert len({f.tobytes() for f in frames}) == 6  # the camera moves


@pytest.mark.parametrize("extension", [".webp", ".gif"])
def test_webp_and_gif(tmp_path, extension):
    out = tmp_path / f"spin{extension}"
    r = run("render", DEFAULT, "--turntable", "5", "-o", str(out), "--size", SIZE, "--tonemap", "aces")
    assert r.returncode == 0, r.stderr
    frames = _frames(out)
    png, _ = _single(tmp_path, "--tonemap", "aces")
    assert len(frames) == 5
    if extension == ".webp":  # lossless
        np.testing.assert_array_equal(frames[0], png)
    else:  # 256 colours a frame: close, not equal
        assert np.abs(frames[0].astype(int) - png).mean() < 3.0


def test_mp4_where_imageio_ffmpeg_is_installed(tmp_path):
    out = tmp_path / "spin.mp4"
    r = run("render", DEFAULT, "--turntable", "4", "-o", str(out), "--size", "63x47")
    if importlib.util.find_spec("imageio_ffmpeg") is None:
        assert r.returncode == 2 and "MP4 needs imageio-ffmpeg" in r.stderr and not out.exists()
        return
    assert r.returncode == 0, r.stderr
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    assert meta["size"] == (64, 48) and sum(1 for _ in reader) == 4  # padded to even sides


def test_reference_turntable_starts_with_the_reference_render(tmp_path):
    npy = tmp_path / "spin.npy"
    r = run(
        "render",
        DEFAULT,
        "--turntable",
        "3",
        "-o",
        str(tmp_path / "spin.gif"),
        "--npy",
        str(npy),
        "--size",
        "32x24",
        "--reference",
        "--term",
        "specular",
    )
    assert r.returncode == 0, r.stderr
    single = tmp_path / "single.npy"
    assert (
        run(
            "render",
            DEFAULT,
            "-o",
            str(tmp_path / "s.png"),
            "--npy",
            str(single),
            "--size",
            "32x24",
            "--reference",
            "--term",
            "specular",
        ).returncode
        == 0
    )
    np.testing.assert_array_equal(np.load(npy)[0], np.load(single))


@pytest.mark.parametrize(
    "args,words",
    [
        (["--turntable", "0", "-o", "spin.gif"], "--turntable 0: the number of frames"),
        (["--turntable", "4", "-o", "spin.exr"], "unknown animation format .exr"),
        (["-o", "spin.gif"], "unknown image format .gif"),
    ],
)
def test_bad_turntable_options_are_one_line(tmp_path, args, words):
    args = [str(tmp_path / a) if a.startswith("spin") else a for a in args]
    r = run("render", DEFAULT, "--size", "16x12", *args)
    assert r.returncode == 2 and words in r.stderr and r.stderr.count("\n") == 1
    assert not any(tmp_path.iterdir())


def test_the_orbit_turns_about_up_through_the_target():
    camera = Camera(eye=(1.0, 2.0, 5.0), target=(1.0, 0.5, 0.0), up=(0.0, 2.0, 0.0))
    cameras = turntable_cameras(camera, 4)
    assert cameras[0] == camera
    for c in cameras:
        assert c.target == camera.target and c.up == camera.up and c.fov_y == camera.fov_y
        assert math.dist(c.eye, c.target) == pytest.approx(math.dist(camera.eye, camera.target), rel=1e-15)
        assert c.eye[1] == pytest.approx(2.0, abs=1e-15)  # the height along up is kept
    np.testing.assert_allclose(cameras[1].eye, (6.0, 2.0, 0.0), atol=1e-12)  # a quarter turn, right-handed
    np.testing.assert_allclose(cameras[2].eye, (1.0, 2.0, -5.0), atol=1e-12)
    np.testing.assert_allclose(orbit_camera(camera, 2 * math.pi).eye, camera.eye, atol=1e-12)


def test_a_turntable_frame_is_a_render_from_the_orbit_camera(headless):
    scene = viewer.load_scene(DEFAULT)
    turned = turntable_cameras(scene.camera, 8)[3]
    from viewer.figures.turntable import render_turntable

    frames = {}
    render_turntable(
        scene, 8, (40, 30), on_frame=lambda k, image: frames.setdefault(k, image.copy()), renderer=headless
    )
    assert sorted(frames) == list(range(8))
    np.testing.assert_array_equal(frames[3], headless.render(scene, size=(40, 30), camera=turned))
