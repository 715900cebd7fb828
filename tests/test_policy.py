"""The render policy (viewer/renderer/policy.py): chosen from the GL renderer or VIEWER_POLICY,
frozen, named by `render --info`, and the same pixels under every policy, bit for bit, on a
1M-face mesh (the covering pass is exact by construction; the hardware policy's measured
trials draw both ways)."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys

import numpy as np
import pytest

import viewer
from viewer.bench.speed.bigmesh import torus_arrays
from viewer.errors import ViewerError
from viewer.io.ply import write_binary_ply
from viewer.renderer import HeadlessRenderer
from viewer.renderer.policy import (
    HARDWARE,
    POLICY_ENV,
    SOFTWARE,
    RenderPolicy,
    is_software_renderer,
    policy_for_renderer,
)
from viewer.renderer.trials import TRIAL_DRAWS

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SIZE = (512, 384)  # 1M faces: 5.3 a pixel, filtered under the software policy


@pytest.mark.parametrize(
    "renderer, software",
    [
        ("llvmpipe (LLVM 15.0.6, 256 bits)", True),
        ("softpipe", True),
        ("Software Rasterizer", True),
        ("Mesa X11 swrast", True),
        ("Google SwiftShader", True),
        ("ANGLE (Google, Vulkan 1.3.0 (SwiftShader Device (Subzero) (0x0000C0DE)), SwiftShader driver)", True),
        ("D3D12 (Microsoft Basic Render Driver)", True),
        ("NVIDIA H100 80GB HBM3/PCIe/SSE2", False),
        ("AMD Radeon RX 7900 XTX (radeonsi, navi31, LLVM 15.0.6, DRM 3.54)", False),
        ("Apple M2", False),
        ("Mesa Intel(R) UHD Graphics 620 (KBL GT2)", False),
        ("", False),
    ],
)
def test_the_policy_is_chosen_from_the_renderer_string(renderer, software):
    assert is_software_renderer(renderer) is software
    assert policy_for_renderer(renderer, "auto") is (SOFTWARE if software else HARDWARE)


def test_viewer_policy_overrides_the_choice(monkeypatch):
    monkeypatch.setenv(POLICY_ENV, "hardware")
    assert policy_for_renderer("llvmpipe") is HARDWARE
    monkeypatch.setenv(POLICY_ENV, " Software ")
    assert policy_for_renderer("NVIDIA H100") is SOFTWARE
    monkeypatch.setenv(POLICY_ENV, "auto")
    assert policy_for_renderer("NVIDIA H100") is HARDWARE
    monkeypatch.setenv(POLICY_ENV, "fast")
    with pytest.raises(
        ViewerError,
        match=r"^VIEWER_POLICY: unknown render policy 'fast' "
        r"\(choose auto, software, hardware\)$",
    ):
        policy_for_renderer("llvmpipe")


def test_a_renderer_takes_a_policy_or_its_name(gl_ctx, monkeypatch):
    monkeypatch.delenv(POLICY_ENV, raising=False)
    for policy, chosen in ((None, SOFTWARE), ("auto", SOFTWARE), ("hardware", HARDWARE), (HARDWARE, HARDWARE)):
        with HeadlessRenderer(ctx=gl_ctx, policy=policy) as r:
            assert r.renderer.policy is chosen
    with HeadlessRenderer(ctx=gl_ctx, policy="hardware", expected_frames=1) as r:
        assert r.renderer.policy == HARDWARE.one_shot()
    monkeypatch.setenv(POLICY_ENV, "hardware")
    with HeadlessRenderer(ctx=gl_ctx) as r:
        assert r.renderer.policy is HARDWARE
        with r.renderer.using(filter_triangles=False) as changed:
            assert r.renderer.policy is changed and changed == dataclasses.replace(HARDWARE, filter_triangles=False)
        assert r.renderer.policy is HARDWARE


def test_a_policy_is_frozen_and_the_software_one_keeps_the_measured_figures():
    with pytest.raises(dataclasses.FrozenInstanceError):
        SOFTWARE.filter_triangles = False
    # llvmpipe's figures, as measured before the policy object existed (docs/speed.md)
    assert (SOFTWARE.filter_triangles, SOFTWARE.covering_min_faces, SOFTWARE.covering_min_density) == (
        True,
        65_536,
        2.0,
    )
    assert (SOFTWARE.analyse_always_faces, SOFTWARE.analysis_payback_frames, SOFTWARE.one_shot_cull_density) == (
        200_000,
        16,
        4.0,
    )
    assert SOFTWARE.deferred_rules == ((8, 1.0 / 256.0), (4, 1.0 / 64.0), (2, 1.0 / 8.0))
    assert (SOFTWARE.stand_in_above_faces, SOFTWARE.stand_in_faces, SOFTWARE.stand_ins) == (1_000_000, 50_000, True)
    assert SOFTWARE.upload_step_bytes == 8 << 20
    # hardware: exact meshes unless measured, no sort of big meshes, large upload steps
    assert HARDWARE.filter_triangles == HARDWARE.stand_ins == "measure"
    assert not HARDWARE.reorder_pays(SOFTWARE.analyse_always_faces + 1)
    assert HARDWARE.upload_step_bytes >= 32 * SOFTWARE.upload_step_bytes
    # only the speed fields differ: the lighting conventions are the same
    same = {f.name for f in dataclasses.fields(RenderPolicy)} - {
        "name",
        "filter_triangles",
        "stand_ins",
        "analysis_payback_frames",
        "upload_step_bytes",
    }
    assert all(getattr(SOFTWARE, n) == getattr(HARDWARE, n) for n in same)


@pytest.fixture(scope="module")
def million(tmp_path_factory):
    """A scene file with a 1,048,576-face closed torus, and its scene."""
    folder = tmp_path_factory.mktemp("million")
    positions, faces = torus_arrays(1024, 512)
    write_binary_ply(str(folder / "torus_1M.ply"), positions, faces)
    path = folder / "torus_1M.toml"
    path.write_text(
        f"[render]\nsize = [{SIZE[0]}, {SIZE[1]}]\n[camera]\neye = [0.0, 1.6, 3.2]\n"
        '[[lights]]\ntype = "point"\nposition = [2.0, 3.0, 3.0]\n[[objects]]\nmesh = "torus_1M.ply"\n'
    )
    return str(path), viewer.load_scene(str(path))


def test_every_policy_draws_the_same_pixels_of_a_million_faces(gl_ctx, million):
    """Bit for bit (float32 readbacks, no tolerance): the software policy's filtered one-shot
    frame; the hardware policy's trials, drawn whole and filtered in turn, timed by the wall
    clock (as on a CPU rasteriser) and by timer queries (as on a GPU); and its frames after
    the decision, a moved camera and a resized frame (measured again) among them."""
    _, scene = million
    with HeadlessRenderer(ctx=gl_ctx, policy=SOFTWARE.one_shot()) as software:
        expected = software.render(scene).copy()
        assert software.renderer.gpu_mesh(scene.objects[0].geometry).covering.count > 0  # filtered
        moved = viewer.Camera(eye=(0.4, 1.5, 3.1))
        expected_moved = software.render(scene, camera=moved).copy()
        expected_small = software.render(scene, size=(256, 192)).copy()
    assert (expected[..., 3] > 0).mean() > 0.2
    for timer_queries in (False, True):
        with HeadlessRenderer(ctx=gl_ctx, policy=HARDWARE) as hardware:
            trials = hardware.renderer.trials
            assert trials.timer_queries is False  # llvmpipe: the wall clock
            trials.timer_queries = timer_queries
            for _ in range(2 * TRIAL_DRAWS + 1):
                np.testing.assert_array_equal(hardware.render(scene), expected)
            [result] = trials.results()
            assert result["faces"] == 1_048_576 and result["size"] == list(SIZE)
            assert result["pass_ms"] > 0 and result["whole_ms"] > 0 and result["pays"] in (True, False)
            np.testing.assert_array_equal(hardware.render(scene, camera=moved), expected_moved)
            for _ in range(2 * TRIAL_DRAWS + 1):
                np.testing.assert_array_equal(hardware.render(scene, size=(256, 192)), expected_small)
            assert len(trials.results()) == 2, "a new frame size is measured again"


def _render(scene_path, out, policy):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", POLICY_ENV)}
    if policy:
        env[POLICY_ENV] = policy
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "viewer",
            "render",
            scene_path,
            "-o",
            str(out) + ".png",
            "--npy",
            str(out) + ".npy",
            "--info",
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=env,
        timeout=300,
    )


def test_render_info_names_the_policy_and_the_pixels_are_the_same(million, tmp_path):
    """`render --info` under the default (software, on llvmpipe) and VIEWER_POLICY=hardware:
    one line each naming the renderer, the backend and the policy; the same float32 image."""
    scene_path, _ = million
    images = {}
    for policy, name in ((None, "software"), ("hardware", "hardware"), ("software", "software")):
        r = _render(scene_path, tmp_path / str(policy), policy)
        assert r.returncode == 0 and r.stderr == "", r.stderr
        [line] = r.stdout.splitlines()
        assert line.startswith("renderer: llvmpipe") and line.endswith(f" | backend: egl | policy: {name}"), line
        images[policy] = np.load(str(tmp_path / str(policy)) + ".npy")
    np.testing.assert_array_equal(images["hardware"], images[None])
    np.testing.assert_array_equal(images["software"], images[None])
    r = _render(scene_path, tmp_path / "bad", "fastest")
    assert r.returncode == 2 and not (tmp_path / "bad.png").exists()
    assert r.stderr == "error: VIEWER_POLICY: unknown render policy 'fastest' (choose auto, software, hardware)\n"


def test_a_trial_keeps_no_mesh_alive_once_the_renderer_drops_it(gl_ctx, monkeypatch):
    """The hardware policy's trials hold their timings, not the GpuMesh they timed: when the
    renderer replaces a mesh's upload (here its background analysis swapped in, as in the
    viewer) the replaced GpuMesh is freed, and the new one is measured afresh. A small torus
    stands in for a big mesh (the policy's thresholds lowered), at TRIAL_MIN_PIXELS."""
    import gc
    import threading
    import weakref

    from viewer.renderer import gpu_mesh
    from viewer.renderer.trials import TRIAL_MIN_PIXELS

    analysed, release = gpu_mesh.analyse_for_upload, threading.Event()
    monkeypatch.setattr(gpu_mesh, "analyse_for_upload", lambda *a: release.wait(10) and analysed(*a))

    size = (int(TRIAL_MIN_PIXELS**0.5),) * 2
    policy = dataclasses.replace(
        HARDWARE,
        covering_min_faces=0,
        covering_min_density=0.0,
        analyse_meshes=True,
        analyse_always_faces=0,
        background_analyses=True,
    )
    scene = viewer.Scene()
    scene.add_mesh("builtin:torus")
    with HeadlessRenderer(ctx=gl_ctx, size=size, policy=policy) as r:
        mesh = scene.objects[0].geometry
        r.render(scene)  # drawn unanalysed, its first trial draw timed, while the analysis runs
        first = weakref.ref(r.renderer._meshes[id(mesh)])  # read without swapping the upload in
        assert not first().analysed
        release.set()
        r.renderer._analyses[id(mesh)].done.wait(10)
        for _ in range(2 * TRIAL_DRAWS):  # the analysed upload replaces the first, then its trial
            r.render(scene)
        assert r.renderer.gpu_mesh(mesh).analysed
        gc.collect()
        assert first() is None, "the trial kept the replaced GpuMesh alive"
        [result] = r.renderer.trials.results()  # the new upload's, decided
        assert result["size"] == list(size) and result["pays"] in (True, False)
        assert gl_ctx.error == "GL_NO_ERROR"
