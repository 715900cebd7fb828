"""The specialised-vs-uber study runs and writes its table (no timing assertions)."""

from __future__ import annotations

import csv
import math

from conftest import shipped_scenes

from viewer.bench import run_bench


def test_specialise_quick_writes_csv_and_table(tmp_path, gl_ctx):
    assert run_bench("specialise", quick=True, out_dir=str(tmp_path)) == 0
    rows = list(csv.DictReader(open(tmp_path / "specialise.csv")))
    assert len(rows) == len(shipped_scenes())
    for row in rows:
        for key in ("specialised_ms", "uber_ms", "uber_over_specialised"):
            assert math.isfinite(float(row[key])) and float(row[key]) > 0
    table = (tmp_path / "specialise.md").read_text()
    assert table.count("\n| ") == len(rows) + 1  # header + one row a scene
