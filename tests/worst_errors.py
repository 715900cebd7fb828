"""The worst GL-vs-reference errors a run saw, per suite, OpenGL driver and quantity.

Tests record through conftest's ``record_worst`` fixture (or :func:`record` with
:data:`driver`, which conftest sets to the running test's driver); conftest prints the
table after the run and, with ``--worst-errors-json FILE``, writes it for scripts/gpu_check.sh.
"""

from __future__ import annotations

import json

driver = "?"   # the OpenGL driver of the test now running (set by conftest)
# (suite, quantity, driver) -> (worst error, the test or case where it was seen)
WORST: dict[tuple[str, str, str], tuple[float, str]] = {}


def record(suite: str, quantity: str, error: float, where: str, on: str | None = None) -> None:
    """Keep ``error`` if it is the largest yet for (suite, quantity, driver ``on``, default :data:`driver`)."""
    key = (suite, quantity, on or driver)
    if key not in WORST or error > WORST[key][0]:
        WORST[key] = (float(error), where)


def drivers() -> list[str]:
    return sorted({d for _, _, d in WORST})


def lines() -> list[str]:
    """One line per suite and quantity: the worst error on each driver, and where."""
    out, names = [], drivers()
    for suite, quantity in sorted({(s, q) for s, q, _ in WORST}):
        cells = []
        for name in names:
            hit = WORST.get((suite, quantity, name))
            cells.append(f"{name} {hit[0]:.3g} ({hit[1]})" if hit else f"{name} -")
        out.append(f"{suite} / {quantity}: " + "; ".join(cells))
    return out


def write_json(path: str) -> None:
    """The table as a JSON list of {suite, quantity, driver, error, where}, written atomically."""
    from viewer.imageio import _atomic_write

    rows = [{"suite": s, "quantity": q, "driver": d, "error": e, "where": w}
            for (s, q, d), (e, w) in sorted(WORST.items())]
    _atomic_write(path, lambda fh: fh.write(json.dumps(rows, indent=1).encode()))
