"""The specialise study runs and writes its tables: specialised vs uber, per object vs per
scene (no timing assertions)."""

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
    objects = list(csv.DictReader(open(tmp_path / "specialise_objects.csv")))
    assert [row["scene"] for row in objects] == ["plane_and_sphere", "1 shiny of 4", "1 textured of 4"]
    for row in objects:
        for key in (
            "per_scene_ms",
            "per_object_ms",
            "speedup",
            "first_frame_per_scene_ms",
            "first_frame_per_object_ms",
        ):
            assert math.isfinite(float(row[key])) and float(row[key]) > 0
        # one program for the scene's union; per object one a distinct material need
        assert row["programs_per_scene"] == "1" and int(row["programs_per_object"]) >= 2
    table = (tmp_path / "specialise_objects.md").read_text()
    assert table.count("\n| ") == len(objects) + 1
