"""The quick loop (`pytest -m "not window and not slow"`, README) keeps enough of the suite to be
worth running and leaves out enough to be quick: between 30 % and 85 % of the tests."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from conftest import ROOT

pytestmark = pytest.mark.slow  # two collections of the whole suite in processes of their own


def collected(*args) -> int:
    r = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    found = re.search(r"(\d+)(?:/(\d+))? tests? collected", r.stdout)
    assert found, r.stdout[-2000:]
    return int(found.group(1))


def test_the_quick_loop_keeps_between_30_and_85_percent_of_the_tests():
    total = collected()
    quick = collected("-m", "not window and not slow")
    window = collected("-m", "window")
    assert window >= 50, window  # the real-window modules are found (the harness's helpers)
    assert 0.30 <= quick / total <= 0.85, (quick, total)
