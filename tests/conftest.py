"""Shared fixtures: the one place that creates the GL context (as moderngl's own tests do).

GL tests never skip: a missing EGL is a broken set-up, and the fixture fails loudly.
Every test that used the context is checked for a clean ``ctx.error`` afterwards.
"""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENES = os.path.join(ROOT, "assets", "scenes")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope="session")
def gl_ctx():
    from viewer.context import create_headless_context

    ctx = create_headless_context()  # raises ContextError (test error, not skip) without EGL
    yield ctx
    ctx.release()


@pytest.fixture(scope="session")
def headless(gl_ctx):
    from viewer.renderer import HeadlessRenderer

    with gl_ctx:  # session fixtures are made before a test's autouse fixture makes gl_ctx current
        renderer = HeadlessRenderer(ctx=gl_ctx)
    yield renderer
    with gl_ctx:
        renderer.release()


@pytest.fixture(scope="session")
def glsl_twin(gl_ctx, tmp_path_factory):
    """The lighting.glsl harness (viewer/glsl_twin.py), compiled once for the session."""
    from viewer.glsl_twin import GlslTwin

    with gl_ctx:
        twin = GlslTwin(gl_ctx, str(tmp_path_factory.mktemp("twin")))
    yield twin
    with gl_ctx:
        twin.release()


WORST_ERRORS = pytest.StashKey[dict]()


@pytest.fixture(scope="session")
def worst_errors(pytestconfig):
    """{what: (worst error, where)} that tests fill in; printed in the run's terminal summary,
    whatever order the tests ran in."""
    return pytestconfig.stash.setdefault(WORST_ERRORS, {})


def pytest_terminal_summary(terminalreporter, config):
    worst = config.stash.get(WORST_ERRORS, {})
    if worst:
        terminalreporter.section("worst GLSL-vs-float64 error / max(1, |ref|), over the hypothesis examples")
        for name, (error, where) in sorted(worst.items()):
            terminalreporter.write_line(f"  {name:22s} {error:.3g}  ({where})")


@pytest.fixture(autouse=True)
def _gl_error_check(request):
    if not {"gl_ctx", "headless", "glsl_twin"} & set(request.fixturenames):
        yield
        return
    # Make the session context current for the test (an earlier test may have made and
    # released contexts of its own), and restore whatever was current afterwards.
    ctx = request.getfixturevalue("gl_ctx")
    with ctx:
        yield
        assert ctx.error == "GL_NO_ERROR", f"GL error after {request.node.name}: {ctx.error}"


def shipped_scenes() -> list[str]:
    return sorted(os.path.join(SCENES, f) for f in os.listdir(SCENES) if f.endswith(".toml"))


def scene_id(path: str) -> str:
    return os.path.splitext(os.path.basename(path))[0]


@pytest.fixture
def tiny_scene():
    """A one-sphere scene built in code (fast), with one point light."""
    from viewer import scene_from_dict

    return scene_from_dict({
        "render": {"size": [64, 48]},
        "lights": [{"type": "point", "position": [2.0, 2.0, 3.0]}],
        "objects": [{"mesh": "builtin:sphere_coarse", "material": {"kd": [0.8, 0.4, 0.2], "ks": 0.5}}],
    })


def assert_finite(image: np.ndarray, what: str = "image") -> None:
    bad = ~np.isfinite(image)
    assert not bad.any(), f"{what}: {bad.sum()} non-finite values"
