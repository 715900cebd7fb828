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


def eject_shaders(target: str) -> list[str]:
    """Copy the shipped shader files into folder ``target`` (made if missing) to start a
    --shader-dir from; returns the names copied. A file already there is never overwritten:
    a ViewerError names it and nothing is copied."""
    import shutil

    from .errors import ViewerError

    source = shader_dir()
    names = sorted(n for n in os.listdir(source) if os.path.isfile(os.path.join(source, n)))
    if os.path.exists(target) and not os.path.isdir(target):
        raise ViewerError(f"shaders --eject {target}: not a directory")
    existing = [n for n in names if os.path.exists(os.path.join(target, n))]
    if existing:
        raise ViewerError(
            f"shaders --eject {target}: {existing[0]} is already there (nothing copied; eject into a new folder)"
        )
    try:
        os.makedirs(target, exist_ok=True)
        for name in names:
            shutil.copyfile(os.path.join(source, name), os.path.join(target, name))
    except OSError as exc:
        raise ViewerError(f"shaders --eject {target}: {exc.strerror or exc}") from None
    return names
