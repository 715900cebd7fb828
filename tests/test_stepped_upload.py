"""The viewer's stepped upload (GpuMesh(stepped=True), Renderer.upload_step), headless: the
buffers filled slice by slice hold the same bytes as a one-go upload, the frames drawn
from them are the same images, and an analysed upload that replaces a big mesh is filled
by steps and swapped in only when complete."""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import replace

import numpy as np
import pytest

from viewer.bench.speed.bigmesh import torus_arrays
from viewer.mesh import meshes
from viewer.renderer import HeadlessRenderer, draw
from viewer.renderer.gpu_mesh import VERTEX_BYTES, GpuMesh, analyse_for_upload
from viewer.scene import Light, Scene, SceneObject


@pytest.fixture(scope="module")
def headless():
    with HeadlessRenderer() as renderer:
        yield renderer


def _torus():
    positions, faces = torus_arrays(96, 48)  # 9,216 faces, 4,608 vertices
    return meshes.build_mesh(positions, faces, True, "torus.ply")


def _scene(mesh):
    return Scene(
        objects=[SceneObject(mesh="torus.ply", geometry=mesh)], lights=[Light(type="point", position=(2.0, 2.0, 3.0))]
    )


@pytest.mark.parametrize("analysed", [False, True])
def test_a_stepped_upload_fills_the_same_bytes_as_one_go(headless, analysed):
    ctx, mesh = headless.ctx, _torus()
    analysis = analyse_for_upload(mesh) if analysed else None  # analysed: rows in a vertex order
    whole = GpuMesh(ctx, mesh, analyse=False, analysis=analysis)
    stepped = GpuMesh(ctx, mesh, analyse=False, analysis=analysis, stepped=True)
    assert not stepped.complete and stepped.uploaded_bytes == 0
    assert stepped.total_bytes == whole.vbo.size + whole.ibo.size == stepped.vbo.size + stepped.ibo.size
    # Steps that are not a whole number of rows, crossing from the vertex rows to the indices.
    steps, written = 0, []
    while not stepped.complete:
        written.append(stepped.upload(1000 * VERTEX_BYTES + 7))
        steps += 1
    assert steps > 4 and sum(written) == stepped.total_bytes and stepped.upload(100) == 0
    assert max(written) <= 1000 * VERTEX_BYTES + 7
    assert stepped.vbo.read() == whole.vbo.read() and stepped.ibo.read() == whole.ibo.read()
    assert stepped.analysed == whole.analysed == analysed
    for gpu in (whole, stepped):
        gpu.release()
    assert ctx.error == "GL_NO_ERROR"


def test_upload_step_reports_its_share_and_a_draw_completes_the_rest(headless):
    mesh = _torus()
    scene = _scene(mesh)
    expected = headless.render(scene, size=(96, 72))
    with HeadlessRenderer(ctx=headless.ctx) as drawer:
        renderer = drawer.renderer
        shares = [renderer.upload_step([mesh], max_bytes=40_000) for _ in range(3)]
        assert 0.0 < shares[0] < shares[1] < shares[2] < 1.0
        entry = renderer.gpu_mesh(mesh, stepped=True)
        assert not entry.complete
        # A draw never sees a partly filled buffer: it fills the rest first.
        np.testing.assert_array_equal(drawer.render(scene, size=(96, 72)), expected)
        assert entry.complete and renderer.upload_step([mesh]) == 1.0
        assert renderer.upload_step() == 1.0  # nothing asked for: nothing to do
    assert headless.ctx.error == "GL_NO_ERROR"


def _viewer_policy(headless):
    """The viewer's settings (background analyses, stepped uploads), the torus counting as big."""
    return replace(headless.renderer.policy.interactive(), analyse_always_faces=1_000)


def test_a_step_is_the_policy_s_unless_given(headless):
    """upload_step() fills the policy's upload_step_bytes (software: 8 MiB; hardware larger)."""
    from viewer.renderer.policy import HARDWARE, SOFTWARE

    assert SOFTWARE.upload_step_bytes == 8 << 20 < HARDWARE.upload_step_bytes
    mesh = _torus()
    for step in (40_000, 120_000):
        with HeadlessRenderer(ctx=headless.ctx, policy=replace(SOFTWARE, upload_step_bytes=step)) as drawer:
            drawer.renderer.upload_step([mesh])
            # whole vertex rows (24 bytes) of the first buffer, as many as the step holds
            assert drawer.renderer.gpu_mesh(mesh, stepped=True).uploaded_bytes == step // VERTEX_BYTES * VERTEX_BYTES
    assert headless.ctx.error == "GL_NO_ERROR"


@contextmanager
def _big_torus_uploaded_in_steps(headless):
    """(HeadlessRenderer, mesh, scene, its image): a torus that counts as big, uploaded step by
    step into a second renderer on the test's context with the viewer's settings (background
    analyses, stepped uploads); the image is the test renderer's."""
    mesh = _torus()
    scene = _scene(mesh)
    expected = headless.render(scene, size=(96, 72))
    with HeadlessRenderer(ctx=headless.ctx, policy=_viewer_policy(headless)) as drawer:
        renderer = drawer.renderer
        while renderer.upload_step([mesh], max_bytes=50_000) < 1.0:
            pass
        yield drawer, mesh, scene, expected


def test_the_analysed_upload_is_filled_by_steps_and_swapped_in_when_complete(headless):
    with _big_torus_uploaded_in_steps(headless) as (drawer, mesh, scene, expected):
        renderer = drawer.renderer
        first = renderer.gpu_mesh(mesh)
        assert not first.analysed
        renderer._analyses[id(mesh)].done.wait(60)
        # Analysed, but not yet uploaded: draws keep the first upload, and ask for nothing.
        np.testing.assert_array_equal(drawer.render(scene, size=(96, 72)), expected)
        assert renderer.gpu_mesh(mesh) is first and renderer.uploads_pending() and not renderer.analyses_ready()
        steps = 0
        while renderer.uploads_pending():
            renderer.upload_step(max_bytes=50_000)
            steps += 1
        assert steps > 2 and renderer.analyses_ready()
        np.testing.assert_array_equal(drawer.render(scene, size=(96, 72)), expected)  # the swap: same image
        swapped = renderer.gpu_mesh(mesh)
        assert swapped is not first and swapped.analysed and swapped.complete and not renderer.analyses_ready()
    assert headless.ctx.error == "GL_NO_ERROR"


def test_a_begun_analysed_upload_is_released_with_its_scene(headless):
    mesh = _torus()
    with HeadlessRenderer(ctx=headless.ctx, policy=_viewer_policy(headless)) as drawer:
        renderer = drawer.renderer
        while renderer.upload_step([mesh], max_bytes=50_000) < 1.0:
            pass
        job = renderer._analyses[id(mesh)]
        job.done.wait(60)
        renderer.upload_step(max_bytes=50_000)
        begun = job.upload
        assert begun is not None and not begun.complete
        renderer.forget_meshes(keep=[])
        assert job.upload is None and not renderer._analyses
        with pytest.raises(Exception):  # noqa: B017 (moderngl raises its own error type for a released buffer)
            begun.vbo.read()  # released
    assert headless.ctx.error == "GL_NO_ERROR"


def test_an_analysed_upload_that_fails_leaves_the_mesh_drawn_as_it_is(headless, monkeypatch):
    with _big_torus_uploaded_in_steps(headless) as (drawer, mesh, scene, expected):
        renderer = drawer.renderer
        first = renderer.gpu_mesh(mesh)
        renderer._analyses[id(mesh)].done.wait(60)

        def refuse(self, max_bytes=None):
            raise RuntimeError("out of memory")  # as a buffer the GL cannot make (moderngl.Error)

        with monkeypatch.context() as patch:
            patch.setattr(draw.GpuMesh, "upload", refuse)
            renderer.upload_step(max_bytes=50_000)  # no exception: the step gives the analysed copy up
        assert not renderer.uploads_pending() and renderer.analyses_ready()
        np.testing.assert_array_equal(drawer.render(scene, size=(96, 72)), expected)
        assert renderer.gpu_mesh(mesh) is first and not first.analysed and not renderer._analyses
    assert headless.ctx.error == "GL_NO_ERROR"
