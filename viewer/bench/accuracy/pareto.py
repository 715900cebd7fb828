"""Which accuracy-study rows compete, and their Pareto fronts (error against time)."""

from __future__ import annotations

from .metrics import pareto_front


def ok_rows(rows):
    return [r for r in rows if r["status"] == "ok"]


STUDY_MODEL = "blinn"  # every sweep but the Phong/Blinn one renders the default Blinn-Phong


def in_front(row: dict, shininess: float) -> bool:
    """Whether a row competes in the Pareto front of Blinn-Phong at this shininess: GPU variants
    (the viewer's choices) that render that picture. Left out: the NumPy renderers, the rows
    judged against Phong (another picture), and emulated half precision (its time is float32's
    plus the rounding, not what real mediump hardware would take)."""
    return (
        row["status"] == "ok"
        and row["renderer"] == "gpu"
        and row["truth_shininess"] == shininess
        and row["truth_specular"] == STUDY_MODEL
        and row["group"] != "precision"
    )


def pareto_rows(rows, error: str, shininess: float, cost: str = "wall_ms") -> list[dict]:
    """The Pareto-optimal rows (see :func:`in_front`) for ``error`` against ``cost``."""
    rows = [r for r in rows if in_front(r, shininess)]
    front = pareto_front([r[cost] for r in rows], [r.get(error, float("nan")) for r in rows])
    return [rows[i] for i in front]
