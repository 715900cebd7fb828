"""The quick loop (`pytest -m "not window and not slow"`, README) keeps enough of the suite to be
worth running and leaves out enough to be quick: between 30 % and 85 % of the tests."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest

from conftest import ROOT

TESTS = os.path.dirname(os.path.abspath(__file__))

pytestmark = pytest.mark.slow  # a collection of the whole suite in a process of its own


def collected(expression: str) -> tuple[int, int, int]:
    """(tests ``-m expression`` keeps, tests collected, tests marked window) from one collection
    of the whole suite (tests/marker_counts.py counts the window-marked among kept and deselected)."""
    r = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider", "-p", "marker_counts"]
        + ["-m", expression],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [TESTS, os.environ.get("PYTHONPATH")]))},
    )
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    found = re.search(r"^(\d+)/(\d+) tests collected", r.stdout, re.M)
    window = re.search(r"^window-marked: (\d+)$", r.stdout, re.M)
    assert found and window, r.stdout[-2000:]
    return int(found.group(1)), int(found.group(2)), int(window.group(1))


def test_the_quick_loop_keeps_between_30_and_85_percent_of_the_tests():
    quick, total, window = collected("not window and not slow")
    assert window >= 50, window  # the real-window modules are found (the harness's helpers)
    assert 0.30 <= quick / total <= 0.85, (quick, total)
