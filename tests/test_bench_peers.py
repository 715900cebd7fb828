"""The speed studies (viewer/bench/speed/studies.py: the peers table and the five others) run end to
end at tiny sizes and write their tables.

Nothing here is timed: speed is measured by running the studies, and written down in
docs/speed.md. The peers (pyrender, polyscope) are not needed: without their virtual environment
the table says why they are missing and still holds our renderer's rows.
"""

from __future__ import annotations

import csv
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_benchmark_runs_and_writes_its_tables(tmp_path):
    # A subprocess: the studies make their own GL contexts, which must not disturb the suite's.
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "viewer.bench.speed.studies",
            "--tiny",
            "--quick",
            "--sizes",
            "16",
            "--rounds",
            "1",
            "--frames",
            "1",
            "--out",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        env=dict(os.environ, PYTHONPATH=ROOT),
        cwd=str(tmp_path),
        timeout=300,
    )
    assert result.returncode == 0, result.stderr[-2000:]

    table = (tmp_path / "peers.md").read_text()
    assert "GL_RENDERER" in table and "| mesh (faces) | lights | size | ours ms" in table
    rows = [line for line in table.splitlines() if line.startswith("| icosphere2")]
    assert [row.split("|")[2].strip() for row in rows] == ["1", "16"]
    for row in rows:
        assert float(row.split("|")[4]) > 0.0  # ours: a median in ms
    header = table.splitlines()[table.splitlines().index(next(l for l in table.splitlines() if l.startswith("| mesh")))]
    for peer in ("pyrender", "polyscope"):
        # either measured (a column and a ratio) or a line saying why not
        assert f"{peer} ms" in header and f"{peer} / ours" in header or f"\n{peer}: " in table

    with open(tmp_path / "peers.csv") as fh:
        records = list(csv.DictReader(fh))
    ours = [r for r in records if r["renderer"] == "ours"]
    assert len(ours) == 2 and all(float(r["median_ms"]) > 0 for r in ours)
    # every renderer framed the same picture: the covered share agrees to within a few pixels of 256
    by_lights = {}
    for r in records:
        by_lights.setdefault(r["lights"], []).append(float(r["coverage"]))
    for shares in by_lights.values():
        assert max(shares) - min(shares) < 0.1, shares

    studies = (tmp_path / "studies.md").read_text()
    for section in ("## overhead", "## startup", "## ablation", "## scaling", "floor ms", "python -m viewer render"):
        assert section in studies
    assert (tmp_path / "speed.json").exists()
    assert not (tmp_path / "imgui.ini").exists()  # the polyscope worker writes in a scratch folder
