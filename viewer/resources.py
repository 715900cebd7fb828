"""Where the shipped shaders and assets are, in a checkout and when installed.

pyproject.toml installs the top-level ``shaders/`` and ``assets/`` folders as
``viewer/shaders`` and ``viewer/assets``; a source checkout has them beside
the package.
"""

from __future__ import annotations

import os

_PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__))


def _locate(name: str) -> str:
    for candidate in (os.path.join(_PACKAGE_DIR, name), os.path.join(os.path.dirname(_PACKAGE_DIR), name)):
        if os.path.isdir(candidate):
            return candidate
    raise FileNotFoundError(f"cannot find the {name}/ folder next to {_PACKAGE_DIR}")


def shader_dir() -> str:
    return _locate("shaders")


def asset_path(*parts: str) -> str:
    return os.path.join(_locate("assets"), *parts)
