"""Whole frames: the GPU against the float64 reference, for every shipped scene,
both specular models and both shading modes."""

from __future__ import annotations

import numpy as np
import pytest

import viewer
from viewer import reference
from viewer.errors import ViewerError

from conftest import scene_id, shipped_scenes
from frames import assert_frames_agree, frame_tolerance

# Half the shipped size keeps the suite fast on two cores; the pixel conventions are
# the same at any size (test_full_size_default_scene checks one scene at full size).
SCALE = 0.5


@pytest.mark.parametrize("shading", ["fragment", "vertex"])
@pytest.mark.parametrize("specular", ["phong", "blinn"])
@pytest.mark.parametrize("path", shipped_scenes(), ids=scene_id)
def test_gpu_matches_reference(headless, record_worst, path, specular, shading):
    scene = viewer.load_scene(path)
    size = tuple(max(16, int(s * SCALE)) for s in scene.render.size)
    gpu = headless.render(scene, size=size, specular=specular, shading=shading)
    ref, buffers = reference.render_buffers(scene, size=size, specular=specular, shading=shading)
    assert gpu.shape == ref.shape == (size[1], size[0], 4)
    assert gpu.dtype == ref.dtype == np.float32
    c = assert_frames_agree(gpu, ref, buffers, frame_tolerance(scene))
    record_worst("GPU vs reference, / max(1, |ref|)", c.interior_max_error)


def test_full_size_default_scene(headless, record_worst):
    scene = viewer.load_scene(shipped_scenes()[[scene_id(p) for p in shipped_scenes()].index("default")])
    gpu = headless.render(scene)
    ref, buffers = reference.render_buffers(scene)
    c = assert_frames_agree(gpu, ref, buffers, frame_tolerance(scene))
    record_worst("GPU vs reference, / max(1, |ref|)", c.interior_max_error)
    assert c.interior_pixels > 0.15 * gpu.shape[0] * gpu.shape[1]


def test_background_and_alpha(headless, tiny_scene):
    tiny_scene.render.background = (0.25, 0.5, 0.75)
    img = headless.render(tiny_scene)
    corner = img[0, 0]
    np.testing.assert_array_equal(corner, np.array([0.25, 0.5, 0.75, 0.0], dtype=np.float32))
    centre = img[img.shape[0] // 2, img.shape[1] // 2]
    assert centre[3] == 1.0


def test_row_zero_is_top(headless, tiny_scene):
    """A sphere moved up must cover the top rows, in both renderers."""
    tiny_scene.objects[0].translate = (0.0, 1.2, 0.0)
    gpu = headless.render(tiny_scene)
    ref = reference.render(tiny_scene)
    for img in (gpu, ref):
        rows = np.nonzero(img[..., 3].max(axis=1) > 0)[0]
        assert rows.min() == 0 and rows.max() < img.shape[0] // 2


def test_values_above_one_are_kept(headless, tiny_scene):
    tiny_scene.lights[0].intensity = 10.0
    img = headless.render(tiny_scene)
    assert img[..., :3].max() > 2.0  # float32 target: no clamping before the PNG


def test_msaa_coverage_is_fractional(headless, tiny_scene):
    tiny_scene.render.samples = 4
    if headless.max_samples < 4:  # softpipe has no multisampling: a clear error, not a plain frame
        with pytest.raises(ViewerError, match=r"render.samples: 4 MSAA samples requested, .* at most"):
            headless.render(tiny_scene)
        return
    img = headless.render(tiny_scene)
    alpha = img[..., 3]
    partial = (alpha > 0) & (alpha < 1)
    assert partial.any(), "MSAA should give edge pixels a partial coverage"
    assert set(np.unique(alpha[partial] * 4).round(3)) <= {1.0, 2.0, 3.0}
