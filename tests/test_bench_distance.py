"""The eye-distance study runs and writes its table and plot (no timing assertions)."""

from __future__ import annotations

import csv
import subprocess
import sys

from viewer.bench.distance import ORIGINS, QUICK_DISTANCES


def test_distance_quick_writes_the_table_and_plot(tmp_path):
    # A subprocess: the study makes and releases its own GL context.
    r = subprocess.run(
        [sys.executable, "-m", "viewer", "bench", "--study", "distance", "--quick", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    rows = list(csv.DictReader(open(tmp_path / "distance.csv")))
    assert len(rows) == len(QUICK_DISTANCES) * len(ORIGINS) * 2 * 2  # models x shading modes
    assert (tmp_path / "distance.png").stat().st_size > 10_000
    for row in rows:
        assert int(row["pixels"]) > 5000 and 0.0 <= float(row["median"]) <= float(row["p99"]) <= float(row["max"])
    # The axis shows what it is for: far away, view-space lighting is off where object-centred is not.
    far = [r for r in rows if float(r["distance"]) == max(QUICK_DISTANCES)]
    worst = {origin: max(float(r["max"]) for r in far if r["origin"] == origin) for origin in ORIGINS}
    assert worst["eye"] > 1e-2 > 1e-5 > worst["object"]
