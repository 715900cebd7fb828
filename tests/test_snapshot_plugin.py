"""The viewer_snapshot pytest plugin (viewer/api/snapshot.py), run as a user's project runs it:
pytest's own pytester writes a test file in a scratch folder and runs pytest on it in a
fresh process, the plugin loaded by its entry point (installing the project enables it)."""

from __future__ import annotations

import glob
import importlib.metadata
import os

import numpy as np

from viewer.api.snapshot import read_baseline, write_baseline

pytest_plugins = "pytester"

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENES = sorted(glob.glob(os.path.join(ROOT, "assets", "scenes", "*.toml")))

LOOK = """
import viewer

def scene():
    s = viewer.Scene()
    s.add_mesh("builtin:torus", kd=KD, shininess=40.0, rotate=[60, 0, 0])
    s.add_mesh("builtin:cube", translate=[1.6, 0, 0], scale=0.5, kd=0.5)
    s.frame()
    return s

def test_look(viewer_snapshot):
    viewer_snapshot(scene(), size=(120, 90))
    viewer_snapshot(scene(), size=(120, 90), specular="phong")
"""


def run(pytester, *args, driver="llvmpipe"):
    """pytest in a fresh process (one OpenGL driver per process) on ``driver``."""
    previous = os.environ.get("VIEWER_GL_DRIVER")
    os.environ["VIEWER_GL_DRIVER"] = driver
    try:
        return pytester.runpytest_subprocess("-p", "no:cacheprovider", *args, timeout=600)
    finally:
        if previous is None:
            os.environ.pop("VIEWER_GL_DRIVER")
        else:
            os.environ["VIEWER_GL_DRIVER"] = previous


def test_the_plugin_is_registered_by_entry_point():
    points = importlib.metadata.entry_points(group="pytest11")
    assert any(p.name == "viewer_snapshot" and p.value == "viewer.api.snapshot" for p in points)


def test_no_baseline_fails_naming_the_option_then_update_writes_them_and_the_next_run_passes(pytester):
    pytester.makepyfile(test_look=LOOK.replace("KD", "[0.8, 0.3, 0.2]"))
    first = run(pytester)
    first.assert_outcomes(failed=1)
    first.stdout.fnmatch_lines(["*no baseline *__snapshots__/test_look.npz: run pytest --viewer-update to write it*"])
    assert not (pytester.path / "__snapshots__").exists()  # never written without being asked

    update = run(pytester, "--viewer-update")
    update.assert_outcomes(passed=1)
    update.stdout.fnmatch_lines(
        ["viewer_snapshot: wrote 2 baseline(s):", "*__snapshots__/test_look.npz", "*__snapshots__/test_look-2.npz"]
    )
    image = read_baseline(pytester.path / "__snapshots__" / "test_look.npz")
    assert image.dtype == np.float32 and image.shape == (90, 120, 4) and 0.05 < image[..., 3].mean() < 0.95
    run(pytester).assert_outcomes(passed=1)


def test_a_changed_material_fails_in_one_line_and_writes_the_pictures_and_the_page(pytester):
    pytester.makepyfile(test_look=LOOK.replace("KD", "[0.8, 0.3, 0.2]"))
    run(pytester, "--viewer-update").assert_outcomes(passed=1)
    pytester.makepyfile(test_look=LOOK.replace("KD", "[0.8, 0.3, 0.25]"))
    results = pytester.path / "out"
    failed = run(pytester, "--viewer-results", str(results))
    failed.assert_outcomes(failed=1)
    lines = [line for line in failed.stdout.lines if "viewer_snapshot test_look vs baseline" in line]
    assert lines, failed.stdout.str()
    line = lines[0]
    for part in ("max ", "p99 ", "RMS ", "pixels over", "coverage mismatch 0 pixels", f"see {results}/index.html"):
        assert part in line, line
    for name in ("expected", "actual", "error"):
        assert (results / "test_look" / f"{name}.png").stat().st_size > 100
    page = (results / "index.html").read_text()
    assert "test_look.py::test_look" in page and "test_look/error.png" in page
    assert not (results / "test_look-2").exists()  # the first snapshot failed: the second never ran


SHIPPED = """
import glob, os, pytest

SCENES = {scenes!r}

@pytest.mark.parametrize("path", SCENES, ids=[os.path.basename(p) for p in SCENES])
def test_shipped(viewer_snapshot, path):
    viewer_snapshot(path, size=(96, 72))
    viewer_snapshot(path, size=(96, 72), against="reference")
"""


def test_shipped_scenes_pass_against_the_reference_and_their_baselines_on_both_drivers(pytester):
    """No baseline needed against the reference; baselines written on llvmpipe pass on softpipe."""
    pytester.makepyfile(test_shipped=SHIPPED.format(scenes=SCENES))
    run(pytester, "--viewer-update", driver="llvmpipe").assert_outcomes(passed=len(SCENES))
    assert len(list((pytester.path / "__snapshots__").glob("*.npz"))) == len(SCENES)
    other = run(pytester, driver="softpipe")
    other.assert_outcomes(passed=len(SCENES))


def test_a_baseline_holds_the_frame_exactly(tmp_path):
    image = np.random.default_rng(3).random((7, 5, 4), dtype=np.float32) * 40.0
    image[2, 3] = [np.inf, 0.0, -0.0, 1e-38]
    write_baseline(str(tmp_path / "a.npz"), image)
    back = read_baseline(str(tmp_path / "a.npz"))
    assert back.dtype == np.float32 and back.tobytes() == image.tobytes()


def test_the_documented_example_runs(pytester):
    """docs/snapshots.md's test file, as written: --viewer-update writes its two baselines, then it passes."""
    with open(os.path.join(ROOT, "docs", "snapshots.md"), encoding="utf-8") as fh:
        text = fh.read()
    code = text.split("```python\n", 1)[1].split("```", 1)[0]
    tests = pytester.mkdir("tests")
    (tests / "test_look.py").write_text(code)
    run(pytester, "--viewer-update").assert_outcomes(passed=1)
    assert sorted(p.name for p in (tests / "__snapshots__").iterdir()) == ["test_torus-2.npz", "test_torus.npz"]
    run(pytester).assert_outcomes(passed=1)
