"""Shared fixtures: the one place that creates the GL context (as moderngl's own tests do).

GL tests never skip: a missing EGL is a broken set-up, and the fixture fails loudly.
Every test that used the context is checked for a clean ``ctx.error`` afterwards.
The GL-vs-reference suites (DRIVER_SUITES, and the single tests of DRIVER_TESTS) run once per
OpenGL driver in ``--gl-drivers``.
"""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENES = os.path.join(ROOT, "assets", "scenes")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import worst_table  # noqa: E402  (tests/ is on the path from here on)

# -- OpenGL drivers ------------------------------------------------------------------------------
# These suites compare OpenGL with the reference (frames, hard cases, the GLSL twin): each of their
# GL tests runs once per driver in --gl-drivers, default Mesa's llvmpipe (an LLVM JIT) and
# softpipe (an interpreter: independent arithmetic, ~2x slower). Other GL tests use the first.
DRIVER_SUITES = frozenset(
    {
        "test_frames",
        "test_features",
        "test_render_paths",
        "test_lighting",
        "test_stability_frames",
        "test_stability_lighting",
    }
)
# Single tests of other modules that run per driver too ("module::test"): the cheap, meaningful part
# of a suite whose rest stays on the first driver.
DRIVER_TESTS = frozenset(
    {
        "test_variants::test_mixed_scenes_bit_equal_and_agree_with_the_reference",  # per-object variants, <1 s
        "test_variants::test_shipped_scenes_are_bit_equal_per_object_and_per_scene",  # ~2 s on softpipe
    }
)
DEFAULT_DRIVERS = "llvmpipe,softpipe"


def pytest_addoption(parser):
    parser.addoption(
        "--gl-drivers",
        default=os.environ.get("VIEWER_TEST_GL_DRIVERS", DEFAULT_DRIVERS),
        help="comma-separated OpenGL drivers (viewer.context.DRIVERS) for the "
        f"GL-vs-reference suites; default {DEFAULT_DRIVERS}",
    )
    parser.addoption(
        "--worst-errors-json", metavar="FILE", help="also write the worst errors per suite and driver to FILE (JSON)"
    )


def gl_drivers(config) -> list[str]:
    from viewer.context import requested_driver

    return [requested_driver(d) for d in config.getoption("--gl-drivers").split(",") if d.strip()]


def pytest_generate_tests(metafunc):
    per_driver = metafunc.module.__name__ in DRIVER_SUITES
    per_driver = per_driver or f"{metafunc.module.__name__}::{metafunc.function.__name__}" in DRIVER_TESTS
    if "gl_driver" in metafunc.fixturenames and per_driver:
        # Session scope: pytest groups the tests by driver, so each driver's context is made once.
        metafunc.parametrize("gl_driver", gl_drivers(metafunc.config), indirect=True, scope="session")


@pytest.fixture(scope="session")
def gl_driver(request):
    """The OpenGL driver the test's context runs on: a --gl-drivers entry."""
    return getattr(request, "param", gl_drivers(request.config)[0])


WORST_ERRORS = pytest.StashKey[dict]()  # {(suite, driver): {quantity: (worst error, where)}}


@pytest.fixture
def worst_errors(request, gl_driver):
    """{quantity: (worst error, where)} of this test's suite on its driver, that tests fill in;
    printed in the run's terminal summary, whatever order the tests ran in."""
    store = request.config.stash.setdefault(WORST_ERRORS, {})
    return store.setdefault((request.module.__name__.removeprefix("test_"), gl_driver), {})


@pytest.fixture
def record_worst(request, gl_driver, worst_errors):
    """record_worst(quantity, error): keep the worst error per suite, quantity and driver."""
    where = request.node.name.replace(f"[{gl_driver}-", "[").replace(f"[{gl_driver}]", "")
    return lambda quantity, error: worst_table.keep(worst_errors, quantity, error, where)


def pytest_terminal_summary(terminalreporter, config):
    store = config.stash.get(WORST_ERRORS, {})
    if store:
        terminalreporter.section(
            "worst GL-vs-reference errors per suite and driver (relative as named; "
            "stability_lighting: / max(1, |ref|), over the hypothesis examples)"
        )
        for line in worst_table.lines(store):
            terminalreporter.write_line(line)
    if config.getoption("--worst-errors-json"):
        worst_table.write_json(store, config.getoption("--worst-errors-json"))


# -- end of OpenGL drivers -----------------------------------------------------------------------


# -- markers: `window` and `slow` (pyproject.toml registers them) --------------------------------
# The quick loop, `pytest -m "not window and not slow"` (README), leaves out the tests that open a
# real window (every test of a module that opens one through app_harness) and the slow ones: the
# GL-vs-reference suites on their second driver (the first one runs in the loop), and the tests
# below, each seconds long (a wheel built, a big mesh, a notebook or a study run in a process),
# chosen from the quick loop's own `--durations` (docs/architecture.md, "Working on it").
SLOW_MODULES = frozenset(
    {
        "test_packaging",
        "test_bigmesh",
        "test_bench_accuracy",
        "test_bench_peers",
        "test_bench_distance",
        "test_bench_specialise",
        "test_notebook",
        "test_sweep",
        "test_turntable",
        "test_exr",
        "test_drivers",
        "test_stepped_upload",
        "test_cli",
        "test_no_compiler",  # a clean venv, pip install without a compiler, a 600k-face render twice
        "test_webfig_browser",  # a real browser: ~5 s a page on SwiftShader
        "test_snapshot_plugin",  # pytest runs in processes of their own, both drivers
    }
)
SLOW_TESTS = frozenset(
    {
        "test_reliability.py::test_two_million_face_mesh_loads_within_bounded_memory",
        "test_features.py::test_every_variant_compiles_under_glslang_and_mesa[llvmpipe]",
        "test_webfig.py::test_glslang_accepts_every_program_as_es",
        "test_policy.py::test_every_policy_draws_the_same_pixels_of_a_million_faces",
        "test_policy.py::test_render_info_names_the_policy_and_the_pixels_are_the_same",
        "test_user_uniforms.py::test_uniform_option_halves_and_the_table_quarters_the_image",
        "test_tonemap.py::test_render_exposure_and_tonemap_change_the_png_only",
        "test_snapshot_plugin.py::test_the_docs_ci_job_runs_here",
        "test_snapshot_plugin.py::test_shipped_scenes_pass_against_the_reference_and_their_baselines_on_both_drivers",
    }
)
WINDOW_HELPERS = ("session", "window_fixtures", "private_display", "viewer_process")


def opens_a_window(module) -> bool:
    import app_harness

    return any(getattr(module, name, None) is getattr(app_harness, name) for name in WINDOW_HELPERS)


def is_slow(item) -> bool:
    driver = getattr(item, "callspec", None) and item.callspec.params.get("gl_driver")
    return (
        item.module.__name__ in SLOW_MODULES
        or item.nodeid.rpartition("/")[2] in SLOW_TESTS
        or (driver is not None and driver != gl_drivers(item.config)[0])
    )


def pytest_collection_modifyitems(config, items):
    for item in items:
        if opens_a_window(item.module):
            item.add_marker(pytest.mark.window)
        if is_slow(item):
            item.add_marker(pytest.mark.slow)


@pytest.fixture(scope="session")
def gl_ctx(gl_driver):
    from viewer.context import create_headless_context

    ctx = create_headless_context(gl_driver)  # raises ContextError (test error, not skip) without EGL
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
    """The lighting.glsl harness (viewer/renderer/glsl_twin.py), compiled once for the session."""
    from viewer.renderer.glsl_twin import GlslTwin

    with gl_ctx:
        twin = GlslTwin(gl_ctx, str(tmp_path_factory.mktemp("twin")))
    yield twin
    with gl_ctx:
        twin.release()


# what a copy of the source tree leaves out: a build here (a compiled module among it) must not
# reach the install
NOT_SOURCE = (".venv", ".git", "build", "*.egg-info", "__pycache__", "*.so", "*.pyd")
CLEAN_INSTALL_EXTRAS = ("pytest",)  # besides the project: what the docs' CI job installs with it


@pytest.fixture(scope="session")
def clean_install(tmp_path_factory):
    """A fresh virtual environment (``.python``, ``.bin``, ``.env`` to run it with) holding the
    project, installed by pip from a copy of the source where no C compiler is (CC=/nonexistent),
    and CLEAN_INSTALL_EXTRAS: the one install (about a minute) the tests that need one share
    (test_no_compiler.py: the NumPy passes; test_snapshot_plugin.py: the docs' CI job)."""
    import shutil
    import subprocess
    import types

    root = tmp_path_factory.mktemp("clean_install")
    source = root / "source"
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(*NOT_SOURCE))
    subprocess.run([sys.executable, "-m", "venv", str(root / "venv")], check=True, timeout=120)
    python = str(root / "venv" / "bin" / "python")
    env = {k: v for k, v in os.environ.items() if k not in ("VIEWER_KERNELS", "VIRTUAL_ENV", "PYTHONPATH")}
    r = subprocess.run(
        [python, "-m", "pip", "install", "-q", str(source), *CLEAN_INSTALL_EXTRAS],
        capture_output=True,
        text=True,
        timeout=600,
        env={**env, "CC": "/nonexistent", "PIP_NO_INPUT": "1"},
    )
    assert r.returncode == 0, r.stderr[-3000:]
    return types.SimpleNamespace(python=python, bin=os.path.dirname(python), env=env)


@pytest.fixture(autouse=True)
def _private_state_dir(monkeypatch, tmp_path_factory):
    """Recovery files (viewer/app/document/recovery.py) go to a folder of the test's own, never
    the user's ~/.local/state, nor another test's."""
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path_factory.mktemp("state")))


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

    return scene_from_dict(
        {
            "render": {"size": [64, 48]},
            "lights": [{"type": "point", "position": [2.0, 2.0, 3.0]}],
            "objects": [{"mesh": "builtin:sphere_coarse", "material": {"kd": [0.8, 0.4, 0.2], "ks": 0.5}}],
        }
    )


def assert_finite(image: np.ndarray, what: str = "image") -> None:
    bad = ~np.isfinite(image)
    assert not bad.any(), f"{what}: {bad.sum()} non-finite values"


def mutated_bytes(raw: bytes, data, body: int, alphabet=None) -> bytes:
    """``raw`` with 1-6 bytes at or after ``body`` replaced (any byte, or one of ``alphabet``)
    and cut anywhere after ``body``: the fuzz tests' damaged files (``data``: hypothesis's)."""
    from hypothesis import strategies as st

    raw = bytearray(raw)
    for _ in range(data.draw(st.integers(1, 6))):
        at = data.draw(st.integers(body, len(raw) - 1))
        raw[at] = data.draw(st.sampled_from(alphabet) if alphabet else st.integers(0, 255))
    return bytes(raw[: data.draw(st.integers(body, len(raw)))])
