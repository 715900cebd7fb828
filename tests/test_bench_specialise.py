"""The specialised-vs-uber study runs and writes its table (no timing assertions)."""

from __future__ import annotations

import csv
import math
import subprocess
import sys

from conftest import shipped_scenes


def test_specialise_quick_writes_csv_and_table(tmp_path):
    # A subprocess: the study makes and releases its own GL context.
    r = subprocess.run(
        [sys.executable, "-m", "viewer", "bench", "--study", "specialise", "--quick", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    rows = list(csv.DictReader(open(tmp_path / "specialise.csv")))
    assert len(rows) == len(shipped_scenes())
    for row in rows:
        for key in ("specialised_ms", "uber_ms", "uber_over_specialised"):
            assert math.isfinite(float(row[key])) and float(row[key]) > 0
    table = (tmp_path / "specialise.md").read_text()
    assert table.count("\n| ") == len(rows) + 1  # header + one row a scene
