"""The viewer_snapshot pytest plugin (viewer/api/snapshot.py), run as a user's project runs it:
pytest's own pytester writes a test file in a scratch folder and runs pytest on it in a
fresh process, the plugin loaded by its entry point (installing the project enables it)."""

from __future__ import annotations

import glob
import importlib.metadata
import os
import re
import shutil
import subprocess

import numpy as np
import pytest

from viewer.api.snapshot import Limits, compare, read_baseline, write_baseline
from viewer.reference.compare import pixel_error

from conftest import CLEAN_INSTALL_EXTRAS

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

class TestShelf:
    def test_look(self, viewer_snapshot):
        viewer_snapshot(scene(), size=(48, 36))
"""
# the same test name in another file: its baselines must not meet test_look.py's
OTHER = """
def test_look(viewer_snapshot):
    viewer_snapshot("builtin:cube", size=(40, 30))
"""


def run(pytester, *args, driver="llvmpipe"):
    """pytest in a fresh process (one OpenGL driver per process) on ``driver`` (--viewer-driver)."""
    return pytester.runpytest_subprocess("-p", "no:cacheprovider", "--viewer-driver", driver, *args, timeout=600)


def test_the_plugin_is_registered_by_entry_point():
    points = importlib.metadata.entry_points(group="pytest11")
    assert any(p.name == "viewer_snapshot" and p.value == "viewer.api.snapshot" for p in points)


def test_missing_baselines_fail_then_update_writes_them_the_next_run_passes_and_a_change_fails(pytester):
    pytester.makepyfile(test_look=LOOK.replace("KD", "[0.8, 0.3, 0.2]"), test_other=OTHER)
    first = run(pytester)
    first.assert_outcomes(failed=3)
    first.stdout.fnmatch_lines(
        ["*no baseline *__snapshots__/test_look/test_look.npz: run pytest --viewer-update to write it*"]
    )
    assert not (pytester.path / "__snapshots__").exists()  # never written without being asked

    update = run(pytester, "--viewer-update")
    update.assert_outcomes(passed=3)
    update.stdout.fnmatch_lines(
        [
            "viewer_snapshot: wrote 4 baseline(s), 0 unchanged:",
            "*/__snapshots__/test_look/test_look.npz",
            "*/__snapshots__/test_look/test_look-2.npz",
            "*/__snapshots__/test_look/TestShelf.test_look.npz",
            "*/__snapshots__/test_other/test_look.npz",
            "viewer_snapshot: rendered on llvmpipe*",
        ]
    )
    snapshots = pytester.path / "__snapshots__"
    image = read_baseline(snapshots / "test_look" / "test_look.npz")
    assert image.dtype == np.float32 and image.shape == (90, 120, 4) and 0.05 < image[..., 3].mean() < 0.95
    assert read_baseline(snapshots / "test_other" / "test_look.npz").shape == (30, 40, 4)
    gone = snapshots / "test_look" / "test_gone.npz"  # a removed test's
    shutil.copy(snapshots / "test_other" / "test_look.npz", gone)

    passing = run(pytester)
    passing.assert_outcomes(passed=3)
    passing.stdout.fnmatch_lines(
        ["viewer_snapshot: 1 unused baseline(s) (no test uses them; pytest --viewer-update removes them):", f"  {gone}"]
    )
    assert gone.exists()  # reported, kept: only --viewer-update removes (test_limits_... shows it)

    pytester.makepyfile(test_look=LOOK.replace("KD", "[0.8, 0.3, 0.25]"))
    results = pytester.path / "out"
    failed = run(pytester, "--viewer-results", str(results))
    failed.assert_outcomes(failed=2, passed=1)
    lines = [line for line in failed.stdout.lines if "viewer_snapshot test_look vs baseline" in line]
    assert lines, failed.stdout.str()
    line = lines[0]
    for part in ("max ", "p99 ", "RMS ", "pixels over", "coverage mismatch 0 pixels", f"see {results}/index.html"):
        assert part in line, line
    failed.stdout.fnmatch_lines([f"viewer_snapshot: 2 failing snapshot(s): {results}/index.html"])
    for folder in ("test_look.test_look", "test_look.TestShelf.test_look"):
        for name in ("expected", "actual", "error"):
            assert (results / folder / f"{name}.png").stat().st_size > 100
    assert not (results / "test_look.test_look-2").exists()  # the first snapshot failed: the second never ran
    page = (results / "index.html").read_text()
    assert "<img src='legend.png'" in page and (results / "legend.png").stat().st_size > 100  # the colour scale
    for nodeid, folder in (
        ("test_look.py::test_look", "test_look.test_look"),
        ("test_look.py::TestShelf::test_look", "test_look.TestShelf.test_look"),
    ):
        assert nodeid in page and f"href='{folder}/error.png'" in page and f"href='#{folder}'" in page


LIMITS = """
import pytest
import viewer
from viewer.api.snapshot import Limits

def scene():
    s = viewer.Scene()
    s.add_mesh("builtin:torus", kd=0.8, shininess=40.0, rotate=[60, 0, 0])
    s.frame()
    return s

def test_ini(viewer_snapshot):
    viewer_snapshot(scene(), size=(40, 30))  # the ini's tolerance

def test_defaults(viewer_snapshot):
    viewer_snapshot(scene(), size=(40, 30), limits=Limits())  # replaces the ini's: the scene's own

@pytest.mark.viewer_snapshot(tolerance=1e-3)
def test_marked(viewer_snapshot):
    viewer_snapshot(scene(), size=(40, 30))  # the marker's, over the ini's

@pytest.mark.viewer_snapshot(tolerance=1e-3)
def test_called(viewer_snapshot):
    viewer_snapshot(scene(), size=(40, 30), tolerance=0.05)  # the call's, over the marker's

def test_resized(viewer_snapshot):
    viewer_snapshot(scene(), size=(40, 30))

def test_same(viewer_snapshot):
    viewer_snapshot(scene(), size=(40, 30))

def test_broken(viewer_snapshot):
    viewer_snapshot(scene(), size=(40, 30))
"""
MISSPELT = """
import pytest

@pytest.mark.viewer_snapshot(tol=0.1)
def test_misspelt(viewer_snapshot):
    viewer_snapshot("builtin:cube", size=(8, 6))
"""


def test_limits_by_ini_marker_and_call_a_resized_frame_and_unused_baselines(pytester):
    """In this process (no rendering but 40x30 frames): baselines 1% brighter than the frames
    (e <= 0.01) fail the scene's own tolerance and pass 0.05 from the ini, the marker or the call."""
    from viewer.reference.tolerance import ABSOLUTE_TOLERANCE, SHININESS_TOLERANCE

    def inprocess(*args):
        return pytester.runpytest_inprocess("-p", "no:cacheprovider", "--viewer-results", str(results), *args)

    pytester.makeini("[pytest]\nviewer_snapshot_tolerance = 0.05\n")
    pytester.makepyfile(test_limits=LIMITS)
    results = pytester.path / "out"
    inprocess("--viewer-update").assert_outcomes(passed=7)
    folder = pytester.path / "__snapshots__" / "test_limits"
    for name in ("test_ini", "test_defaults", "test_marked", "test_called"):
        frame = read_baseline(folder / f"{name}.npz")
        frame[..., :3] *= np.float32(1.01)
        write_baseline(str(folder / f"{name}.npz"), frame)
    write_baseline(str(folder / "test_resized.npz"), read_baseline(folder / "test_resized.npz")[:28])
    write_baseline(str(folder / "test_gone.npz"), np.zeros((2, 2, 4), np.float32))
    (folder / "test_broken.npz").write_bytes(b"not a baseline")
    (results / "old.test_x").mkdir(parents=True)  # a failure of an earlier run: goes
    (results / "old.test_x" / "actual.png").write_bytes(b"png")
    (results / "notes").mkdir()  # not the plugin's: stays
    (results / "notes" / "actual.png").write_bytes(b"png")
    (results / "notes" / "mine.txt").write_text("mine")

    checked = inprocess()
    checked.assert_outcomes(passed=3, failed=4)
    out = checked.stdout.str()
    scene_own = 2 * (ABSOLUTE_TOLERANCE + SHININESS_TOLERANCE * 40.0)  # against a baseline: twice the frame's
    assert "viewer_snapshot test_defaults vs baseline __snapshots__/test_limits/test_defaults.npz" in out
    checked.stdout.fnmatch_lines(
        [
            f"*test_defaults vs baseline*pixels over {scene_own:.3g}*",
            "*test_marked vs baseline*pixels over 0.001*fails pixels over > 0.50%, p99 > 0.001*",
            "viewer_snapshot test_resized: the frame is 40x30, baseline __snapshots__/test_limits/test_resized.npz "
            "is 40x28: run pytest --viewer-update to rewrite it; see *",
            f"viewer_snapshot test_broken: {folder / 'test_broken.npz'}: not a viewer_snapshot baseline "
            "(viewer-snapshot-1): run pytest --viewer-update to rewrite it",
        ]
    )
    assert "unused baseline" not in out  # test_limits.py did not pass whole: nothing can be called unused
    assert sorted(p.name for p in (results / "test_limits.test_resized").iterdir()) == ["actual.png", "expected.png"]
    assert not (results / "old.test_x").exists() and (results / "notes" / "mine.txt").exists()
    assert "test_limits.py::test_resized" in (results / "index.html").read_text()

    update = inprocess("--viewer-update")
    update.assert_outcomes(passed=7)
    update.stdout.fnmatch_lines(
        [
            "viewer_snapshot: wrote 6 baseline(s), 1 unchanged:",
            "viewer_snapshot: removed 1 unused baseline(s):",
            f"  {folder / 'test_gone.npz'}",
        ]
    )
    assert sorted(p.name for p in folder.iterdir()) == [
        f"test_{n}.npz" for n in sorted(("broken", "called", "defaults", "ini", "marked", "resized", "same"))
    ]
    assert not (results / "index.html").exists() and not (results / "legend.png").exists()  # no old page

    pytester.makepyfile(test_limits="", test_misspelt=MISSPELT)
    inprocess().stdout.fnmatch_lines(
        [
            "*@pytest.mark.viewer_snapshot: unknown limit 'tol' (choose tolerance, max_error, p99, rms, pixels_over, coverage)*"
        ]
    )
    pytester.makeini("[pytest]\nviewer_snapshot_coverage = 2\n")
    bad = inprocess()
    assert bad.ret == pytest.ExitCode.USAGE_ERROR
    bad.stderr.fnmatch_lines(
        ["*tox.ini: viewer_snapshot_coverage = '2': a share of the frame's pixels, at most 1, got 2.0"]
    )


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
    assert len(list((pytester.path / "__snapshots__" / "test_shipped").glob("*.npz"))) == len(SCENES)
    other = run(pytester, driver="softpipe")
    other.assert_outcomes(passed=len(SCENES))
    other.stdout.fnmatch_lines(["viewer_snapshot: rendered on softpipe*"])


def test_a_baseline_holds_the_frame_exactly(tmp_path):
    image = np.random.default_rng(3).random((7, 5, 4), dtype=np.float32) * 40.0
    image[2, 3] = [np.inf, 0.0, -0.0, 1e-38]
    write_baseline(str(tmp_path / "a.npz"), image)
    back = read_baseline(str(tmp_path / "a.npz"))
    assert back.dtype == np.float32 and back.tobytes() == image.tobytes()


def _docs_ci_job() -> tuple[str, str]:
    """(docs/snapshots.md's example test file, its CI job's YAML)."""
    with open(os.path.join(ROOT, "docs", "snapshots.md"), encoding="utf-8") as fh:
        text = fh.read()
    example = text.split("```python\n", 1)[1].split("```", 1)[0]
    job = text.split("## In CI", 1)[1].split("```yaml\n", 1)[1].split("```", 1)[0]
    return example, job


def _setup_packages() -> set[str]:
    """The Debian packages scripts/setup.sh installs where they are missing."""
    with open(os.path.join(ROOT, "scripts", "setup.sh"), encoding="utf-8") as fh:
        return {name for names in re.findall(r'need="\$need ([^"]+)"', fh.read()) for name in names.split()}


def test_the_docs_ci_job_runs_here(clean_install, tmp_path):
    """docs/snapshots.md's GitHub Actions job, step by step, on the docs' example test in a fresh
    project: apt-get cannot run here (root, Debian's servers), so its packages must be ones
    scripts/setup.sh installs (which set up this machine); the pip step runs as written with no
    index, on the shared clean install (conftest's clean_install: the project and pytest); the
    test step passes on the baselines `pytest --viewer-update` wrote, and a failing run writes
    the page where the upload step looks."""
    example, job = _docs_ci_job()
    apt, pip, test = re.findall(r"^\s*- run: (.+)$", job, re.M)
    update_lists, install = apt.split(" && ")
    assert update_lists == "sudo apt-get update" and install.startswith("sudo apt-get install -y "), apt
    assert set(install.split()[4:]) <= _setup_packages(), apt
    assert pip.split()[:2] == ["pip", "install"] and set(pip.split()[2:]) == {"phong-viewer", *CLEAN_INSTALL_EXTRAS}
    (artifact,) = re.findall(r"path: ([\w.-]+)\}", job)

    project = tmp_path / "project"
    (project / "tests").mkdir(parents=True)
    (project / "tests" / "test_look.py").write_text(example)
    env = {**clean_install.env, "PATH": clean_install.bin + os.pathsep + clean_install.env["PATH"]}

    def step(command: str, **extra):
        return subprocess.run(
            command, shell=True, cwd=project, env={**env, **extra}, capture_output=True, text=True, timeout=300
        )

    installed = step(pip, PIP_NO_INDEX="1")
    assert installed.returncode == 0 and "Requirement already satisfied: phong-viewer" in installed.stdout, (
        installed.stdout + installed.stderr[-2000:]
    )
    update = step("pytest --viewer-update")
    assert update.returncode == 0, update.stdout[-3000:]
    assert sorted(p.name for p in (project / "tests" / "__snapshots__" / "test_look").iterdir()) == [
        "test_torus-2.npz",
        "test_torus.npz",
    ]
    passing = step(test)
    assert passing.returncode == 0 and "1 passed" in passing.stdout, passing.stdout[-3000:]
    changed = example.replace("kd=(0.8, 0.3, 0.2)", "kd=(0.8, 0.3, 0.25)")
    assert changed != example
    (project / "tests" / "test_look.py").write_text(changed)
    failing = step(test)
    assert failing.returncode == 1 and "1 failed" in failing.stdout, failing.stdout[-3000:]
    assert (project / artifact / "index.html").exists() and (project / artifact / "tests.test_look.test_torus").is_dir()


def test_the_per_pixel_error_is_the_stated_formula():
    """viewer.reference.compare.pixel_error, a channel at a time, is e = max over RGB of
    |L - L_ref| / max(1, |L_ref|) in float64 to the bit (HDR, negative, NaN and inf values too)."""
    rng = np.random.default_rng(7)
    gpu, ref = (rng.normal(0.0, 4.0, (9, 11, 4)).astype(np.float32) for _ in range(2))
    gpu[1, 2, 0], gpu[3, 4, 2], ref[5, 6, 1] = np.nan, np.inf, -np.inf
    with np.errstate(invalid="ignore"):  # inf - inf, inf / inf: NaN, as stated
        stated = (np.abs(gpu[..., :3].astype(np.float64) - ref[..., :3]) / np.maximum(1.0, np.abs(ref[..., :3]))).max(
            -1
        )
        np.testing.assert_array_equal(pixel_error(gpu, ref), stated)


def test_a_frame_against_itself_and_a_frame_with_non_finite_pixels():
    """The shortcut for a frame equal to its baseline gives what the full comparison gives; a NaN or inf fails."""
    rng = np.random.default_rng(5)
    frame = rng.random((12, 16, 4), dtype=np.float32) * 3.0
    frame[..., 3] = rng.random((12, 16)) > 0.3
    quick = compare(frame, frame, Limits(), 1e-4)
    full = compare(frame, frame, Limits(), 1e-4, exclude=np.zeros((12, 16), bool))  # no shortcut with exclude
    assert quick.passed and full.passed
    assert (quick.max, quick.p99, quick.rms, quick.over, quick.coverage_mismatch) == (0.0, 0.0, 0.0, 0, 0)
    assert (full.max, full.p99, full.rms, full.over, full.coverage_mismatch) == (0.0, 0.0, 0.0, 0, 0)
    broken = frame.copy()
    broken[3, 4, 3] = broken[5, 6, 3] = frame[3, 4, 3] = frame[5, 6, 3] = 1.0
    broken[3, 4, 1], broken[5, 6, 0] = np.nan, np.inf
    result = compare(broken, frame, Limits(), 1e-4)
    assert "2 non-finite pixels" in result.failures and result.max == np.inf and result.error[3, 4] == np.inf
