"""Nothing lost in a crash (issue 28): the viewer as a user starts it (``python -m viewer view``
in a private Xvfb, input from xdotool) is edited, killed with SIGKILL and started again; its
recovery file (viewer/app/document/recovery.py) brings the edit back.
"""

from __future__ import annotations

import glob
import os
import shutil
import signal
import subprocess
import time

from viewer.app.document import recovery as R

from app_harness import viewer_process, xdotool
from conftest import SCENES

SIZE = ["--size", "640x480"]
IN_VIEW = ("500", "200")  # a point of the 3D view of a 640x480 window (the panel is on the left)


def window_title(env) -> str:
    ids = subprocess.run(
        ["xdotool", "search", "--name", "Phong viewer"], env=env, capture_output=True, text=True, timeout=20
    ).stdout.split()
    assert ids, "no viewer window"
    return subprocess.run(
        ["xdotool", "getwindowname", ids[0]], env=env, capture_output=True, text=True, timeout=20
    ).stdout.strip()


def wait_for(condition, what: str, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for: {what}")


def recovery_files() -> list[str]:
    return sorted(glob.glob(os.path.join(R.state_dir(), "*")))


def test_a_killed_viewer_gets_its_unsaved_edit_back(tmp_path):
    path = tmp_path / "phong.toml"
    shutil.copy(os.path.join(SCENES, "phong.toml"), path)
    original = path.read_bytes()
    assert os.environ["XDG_STATE_HOME"].startswith(str(tmp_path.parent.parent))  # the test's own (conftest)

    with viewer_process(["view", str(path), *SIZE], tmp_path) as (env, process):
        xdotool(env, "mousemove", "--sync", *IN_VIEW)
        wait_for(lambda: "phong.toml" in window_title(env), "the file's title")
        xdotool(env, "key", "b")  # Phong -> Blinn: an unsaved edit
        wait_for(lambda: window_title(env).endswith(" *"), "the unsaved mark")
        time.sleep(3.0)  # the recovery file is <= 2 s behind
        process.send_signal(signal.SIGKILL)
        process.wait(timeout=30)
    assert process.returncode == -signal.SIGKILL
    assert path.read_bytes() == original  # the user's file: untouched
    files = recovery_files()
    assert files == [R.recovery_path(str(path))] and not os.path.dirname(files[0]).startswith(str(tmp_path))
    kept = R.read_recovery(files[0])
    assert kept.scene == str(path) and 'specular = "blinn"' in kept.scene_text
    assert kept.base["sha256"] == R.file_facts(str(path))["sha256"]

    with viewer_process(["view", str(path), *SIZE], tmp_path) as (env, process):
        wait_for(lambda: window_title(env) == "Phong viewer: phong.toml *", "the recovered edit's mark")
        assert path.read_bytes() == original  # restoring writes nothing there
        xdotool(env, "mousemove", "--sync", *IN_VIEW)
        xdotool(env, "key", "ctrl+s")
        wait_for(lambda: path.read_bytes() != original, "Ctrl+S saves")
        wait_for(lambda: window_title(env) == "Phong viewer: phong.toml", "no mark once saved")
        wait_for(lambda: not recovery_files(), "the save removes the recovery file", timeout=10)
        xdotool(env, "key", "ctrl+q")  # a clean quit
        out, err = process.communicate(timeout=60)
    assert process.returncode == 0 and "Traceback" not in err, err
    assert "phong.toml: recovered unsaved edits from " in err and "render.specular" in err, err
    saved = path.read_text()
    assert 'specular = "blinn"' in saved and saved.replace('"blinn"', '"phong"').encode() == original

    with viewer_process(["view", str(path), *SIZE], tmp_path) as (env, process):
        xdotool(env, "mousemove", "--sync", *IN_VIEW)
        time.sleep(3.0)  # time for a wrong restore to show
        assert window_title(env) == "Phong viewer: phong.toml"  # clean: nothing to recover
        xdotool(env, "key", "ctrl+q")
        out, err = process.communicate(timeout=60)
    assert process.returncode == 0 and "recovered" not in err, err
    assert not recovery_files() and path.read_text() == saved
