"""A private X display: Xvfb on a free display number, for a real window without a screen
(the viewer's tests, viewer/bench/reload.py).

Xvfb is started with ``-displayfd``, so the X server itself picks a free display number
(no race with other runs on the machine) and reports it once it accepts clients.
GLFW reads DISPLAY in glfw.init, so DISPLAY is set before a window opens and restored
after. A missing Xvfb is a set-up failure (an error, never a skip).
"""

from __future__ import annotations

import contextlib
import os
import select
import shutil
import subprocess
import time

XVFB_SCREEN = "1280x1024x24"


@contextlib.contextmanager
def private_display():
    """Start ``Xvfb :N -screen 0 1280x1024x24`` on a free N; yield ":N"; stop it."""
    if shutil.which("Xvfb") is None:
        raise RuntimeError("Xvfb is not installed (Debian: apt-get install xvfb; scripts/setup.sh --test does it)")
    read_end, write_end = os.pipe()
    process = subprocess.Popen(
        ["Xvfb", "-displayfd", str(write_end), "-screen", "0", XVFB_SCREEN, "-nolisten", "tcp", "-noreset"],
        pass_fds=(write_end,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(write_end)
    try:
        number = b""
        deadline = time.monotonic() + 20.0
        while not number.endswith(b"\n"):
            ready, _, _ = select.select([read_end], [], [], max(0.0, deadline - time.monotonic()))
            if not ready:
                raise RuntimeError("Xvfb did not report a display within 20 s")
            chunk = os.read(read_end, 16)
            if not chunk:
                raise RuntimeError(f"Xvfb exited (status {process.poll()}) before reporting a display")
            number += chunk
        display = ":" + number.decode().strip()
        previous = os.environ.get("DISPLAY")
        os.environ["DISPLAY"] = display
        try:
            yield display
        finally:
            if previous is None:
                os.environ.pop("DISPLAY", None)
            else:
                os.environ["DISPLAY"] = previous
    finally:
        os.close(read_end)
        process.terminate()
        try:
            process.wait(5)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(5)
