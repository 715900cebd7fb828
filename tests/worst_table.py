"""The worst GL-vs-reference errors of a run, as conftest keeps them:
{(suite, driver): {quantity: (worst error, where)}}. Printed in the run's terminal summary, and
written as JSON with ``--worst-errors-json FILE`` (scripts/gpu_check.sh reads it)."""

from __future__ import annotations

import json


def keep(table: dict, quantity: str, error: float, where: str) -> None:
    """Record ``error`` in one suite's and driver's ``table`` if it is the largest yet."""
    if quantity not in table or error > table[quantity][0]:
        table[quantity] = (float(error), where)


def rows(store: dict) -> list[dict]:
    """One {suite, quantity, driver, error, where} per entry, sorted."""
    out = [
        {"suite": suite, "quantity": quantity, "driver": driver, "error": error, "where": where}
        for (suite, driver), table in store.items()
        for quantity, (error, where) in table.items()
    ]
    return sorted(out, key=lambda r: (r["suite"], r["quantity"], r["driver"]))


def lines(store: dict) -> list[str]:
    """One line per suite and quantity: the worst error on each driver, and where."""
    drivers = sorted({driver for _, driver in store})
    out = []
    for suite, quantity in sorted({(r["suite"], r["quantity"]) for r in rows(store)}):
        cells = []
        for driver in drivers:
            hit = store.get((suite, driver), {}).get(quantity)
            cells.append(f"{driver} {hit[0]:.3g} ({hit[1]})" if hit else f"{driver} -")
        out.append(f"{suite} / {quantity}: " + "; ".join(cells))
    return out


def write_json(store: dict, path: str) -> None:
    """:func:`rows` as JSON, written atomically."""
    from viewer.io.atomic import atomic_write_text

    atomic_write_text(path, json.dumps(rows(store), indent=1))
