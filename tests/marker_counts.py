"""A pytest plugin for tests/test_markers.py's one collection: prints how many of the collected
tests (those the -m expression kept and those it deselected) carry the ``window`` marker."""

from __future__ import annotations

_deselected = []


def pytest_deselected(items):
    _deselected.extend(items)


def pytest_collection_finish(session):
    every = list(session.items) + _deselected
    print(f"window-marked: {sum(1 for item in every if item.get_closest_marker('window'))}")
