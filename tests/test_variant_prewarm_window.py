"""Editing stays smooth across a change of shader variant (issue 30, the viewer's half), in a
real window (a private Xvfb; llvmpipe through GLX) driven by xdotool as a person would; the
panel names each object's variant and the status bar counts them.

On diffuse_only.toml (every k_s = 0: no object compiles a specular lobe) the sphere's k_s is
typed 0 -> 0.1 -> 0 in the panel under continuous redraw (C), so every frame draws the 3D
view and the frames around the crossing are the yardstick. The frame that first draws the
new k_s needs a program never drawn before (the sphere's variant with its lobe; under
``specialise="scene"`` the scene's union with it). After the loop has idled, the prewarmer
has compiled and drawn it off screen (viewer/app/gl/prewarm.py: the edited object's
neighbours, then the others'), so that frame compiles nothing and is no stall.

"No stall" means: the crossing frame compiles no program and takes at most STALL_FACTOR
times the median of the frames around it plus STALL_SLACK_MS. With the objects' pre-warm
switched off (``Prewarmer.objects = False``, the scene-level warm-ups still on) the same
crossing compiles the program in that frame and exceeds that bound: the test can fail.
"""

from __future__ import annotations

import statistics
import time

import numpy as np
import pytest
from test_workbench_window import X

import viewer
import viewer.renderer.programs as programs_module
from viewer.bench.mixed_scenes import plane_and_sphere

from app_harness import session
from conftest import SCENES
from frames import frame_tolerance

# On llvmpipe a frame of this window is ~10-40 ms (shared 2-core machine); a program's compile,
# link and first-draw JIT is 100-300 ms (docs/speed.md): three frames' time plus 40 ms is
# far from both, so neither a busy machine's noise nor a warm program's draw crosses it.
STALL_FACTOR = 2.0
STALL_SLACK_MS = 25.0
KS = "objects[0].material.ks"
WINDOW = (900, 560)  # a small view: its frames cheap beside a compile


@pytest.fixture(scope="module")
def bench():
    # Mesa's on-disk shader cache off (read when the window's GL screen is made): a program any
    # earlier run compiled would load from it in a few ms, hiding the compile a variant costs
    # the first time (a fresh machine, a shader being written); the test measures that case.
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("MESA_SHADER_CACHE_DISABLE", "true")
        with session(WINDOW) as s:
            yield s


@pytest.fixture(autouse=True)
def _window_checks(bench):
    yield
    if bench.app is not None:
        assert bench.app.ctx.error == "GL_NO_ERROR"


class FrameLog:
    """Each frame's duration, the sphere's k_s after it, and the programs compiled in it, for
    the frames drawn under continuous redraw (the frames that all draw the 3D view)."""

    def __init__(self, app, monkeypatch):
        self.rows: list[tuple[float, tuple, int]] = []  # (ms, k_s after, programs compiled)
        self.compiled = 0
        compile_program, draw = programs_module.compile_program, type(app).frame
        log = self

        def counting(*args, **kwargs):
            log.compiled += 1
            return compile_program(*args, **kwargs)

        def frame(self):  # on the class: the harness's run_loop wraps the instance's own
            compiled, start = log.compiled, time.perf_counter()
            drawn = draw(self)
            ms = (time.perf_counter() - start) * 1e3
            if self is app and self.options.continuous:
                log.rows.append((ms, self.scene.objects[0].material.ks, log.compiled - compiled))
            return drawn

        monkeypatch.setattr(programs_module, "compile_program", counting)
        monkeypatch.setattr(type(app), "frame", frame)

    def crossing(self, nonzero: bool) -> int:
        """The index of the first frame that drew k_s nonzero (``nonzero``) after one that did not."""
        for k in range(1, len(self.rows)):
            if (max(self.rows[k][1]) > 0) == nonzero and (max(self.rows[k - 1][1]) > 0) != nonzero:
                return k
        raise AssertionError(f"no frame drew k_s {'> 0' if nonzero else '= 0'}: {[r[1] for r in self.rows]}")

    def around(self, k: int, count: int = 12) -> float:
        """The median duration of up to ``count`` frames either side of frame ``k``."""
        near = [r[0] for r in self.rows[max(0, k - count) : k] + self.rows[k + 1 : k + 1 + count]]
        return statistics.median(near)


def idle_until_warm(bench, timeout: float = 30.0) -> int:
    """Run the app's own loop with no input until the prewarmer has nothing left to do."""
    app = bench.app
    warm = app.prewarm
    steps = []

    def prewarm():
        did = warm()
        steps.append(did)
        if not did:
            app.quit_requested = True
        return did

    app.prewarm = prewarm
    try:
        bench.run_loop(timeout=timeout)
    finally:
        del app.prewarm
    assert steps and not steps[-1], "the prewarmer never finished"
    return sum(steps)


def cross_zero(bench, monkeypatch, objects_warmed: bool, back: bool = True):
    """Open diffuse_only.toml, idle until warm, then under C type the sphere's k_s 0.1 (and 0)."""
    app = bench.open(viewer.load_scene(f"{SCENES}/diffuse_only.toml"))
    app.prewarmer.objects = objects_warmed
    x = X(bench)
    x.click(KS + ":mono")  # k_s edited as one grey value: (0, 0, 0) as it was
    x.until(lambda: KS in app.options.monochrome, "k_s edited as one value")
    idle_until_warm(bench)  # the loop warms only while nothing is drawn, C off
    x.key_in_view("c")
    assert app.options.continuous
    log = FrameLog(app, monkeypatch)
    x.type_into(KS, "0.1")
    x.until(lambda: max(app.scene.objects[0].material.ks) > 0, "k_s typed")
    x.settle()
    status = app.panel.status  # the panel names the sphere's variant, the status bar counts them
    assert status.object_programs["objects[0]"] == "ambient + diffuse + blinn lobe", status.object_programs
    assert status.object_programs["objects[1]"] == "ambient + diffuse, no lobe (k_s = 0)"
    assert status.programs == "blinn/fragment (2 variants)"
    if back:
        x.type_into(KS, "0")
        x.until(lambda: max(app.scene.objects[0].material.ks) == 0, "k_s typed back")
        x.settle()
        assert app.panel.status.object_programs["objects[0]"] == "ambient + diffuse, no lobe (k_s = 0)"
        assert app.panel.status.programs == "none/fragment"
    x.key_in_view("c")
    return app, log


def stalled(log, k: int) -> bool:
    ms, _, compiled = log.rows[k]
    return compiled > 0 or ms > STALL_FACTOR * log.around(k) + STALL_SLACK_MS


def describe(log, k: int) -> str:
    ms, ks, compiled = log.rows[k]
    return f"frame {k}: {ms:.1f} ms, {compiled} programs compiled, k_s {ks}; median around {log.around(k):.1f} ms"


def test_k_s_typed_across_zero_and_back_shows_no_stall(bench, monkeypatch):
    app, log = cross_zero(bench, monkeypatch, objects_warmed=True)
    up, down = log.crossing(True), log.crossing(False)
    print(describe(log, up), "|", describe(log, down))
    assert not stalled(log, up), describe(log, up)
    assert not stalled(log, down), describe(log, down)
    assert app.prewarmer.warm_ups > 0


def test_without_the_objects_pre_warm_the_crossing_stalls(bench, monkeypatch):
    """The same crossing with the objects' neighbours not warmed: the frame compiles and stalls."""
    app, log = cross_zero(bench, monkeypatch, objects_warmed=False, back=False)
    up = log.crossing(True)
    print(describe(log, up))
    assert log.rows[up][2] > 0, describe(log, up)  # the lobe's program compiled in that frame
    assert stalled(log, up) and log.rows[up][0] > STALL_FACTOR * log.around(up) + STALL_SLACK_MS, describe(log, up)


def test_the_error_view_and_the_view_agree_per_object_in_both_modes(bench):
    """The issue's plane and sphere (one diffuse, one shiny: two variants): the view drawn per
    object is the view drawn per scene bit for bit, and the error view's reference shades each
    object with the variant the GPU drew it with, agreeing within the frames tolerance."""
    app = bench.open(plane_and_sphere((640, 480)), panel=False)
    app.errors.settle_s = 0.0
    app.options.error_scale = 4  # the reference at 1/4 of the view: a second, not a minute
    images = {}
    for mode in ("object", "scene"):
        app.renderer.specialise = mode
        bench.pump()
        images[mode] = app.view_image()
        app.options.error_view = True
        assert app.wait_for_error_view(timeout=60)
        assert app.errors.finished.specialise == mode
        assert app.errors.stats().max_off_silhouette <= frame_tolerance(app.scene)
        app.options.error_view = False
    assert len(set(app.renderer.variants.in_use())) == 1  # "scene": one program for both
    np.testing.assert_array_equal(images["object"], images["scene"])
    app.renderer.specialise = "object"
    bench.pump()
    assert len(set(app.renderer.variants.in_use())) == 2
