"""OBJ and MTL files read as written: the ``usemtl`` groups of an OBJ and the materials of
its MTL libraries, as plain numbers and image paths (viewer/io/materials.py makes Materials of them).

trimesh is not used for these: it drops every material name when one MTL value is malformed,
and keeps colours as 8-bit. Bad MTL input is one warning line (naming the file and line) and
the default; a broken OBJ is a MeshError naming the file and line.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from ..errors import MeshError
from ..rules import MAX_SHININESS
from .textures import warn

MTL_COLOURS = {"ka": "ka", "kd": "kd", "ks": "ks"}
MTL_MAPS = {"map_kd": "kd", "map_ks": "ks", "map_ns": "shininess"}
# Statements of the MTL format this viewer has no use for: skipped without a warning.
MTL_IGNORED = {
    "newmtl",
    "ke",
    "ni",
    "d",
    "tr",
    "tf",
    "illum",
    "map_ka",
    "map_d",
    "map_bump",
    "bump",
    "disp",
    "decal",
    "refl",
    "map_ke",
    "pr",
    "pm",
    "ps",
    "pc",
    "pcr",
    "aniso",
    "anisor",
    "norm",
    "map_pr",
    "map_pm",
    "map_refl",
    "sharpness",
}


@dataclass
class MtlMaterial:
    values: dict = field(default_factory=dict)  # ka/kd/ks -> rgb, shininess -> float
    maps: dict = field(default_factory=dict)  # kd/ks/shininess -> image path


def parse_mtl(path: str) -> dict[str, MtlMaterial]:
    """The materials of an MTL file by name; unknown statements and bad values: one warning
    line each (naming the file and line) and the default."""
    try:
        with open(path, "rb") as fh:
            text = fh.read().decode("utf-8", errors="replace")
    except OSError as exc:
        warn(path, f"material library cannot be read ({exc.strerror or exc}); default materials are used")
        return {}
    materials: dict[str, MtlMaterial] = {}
    current = None
    unknown: dict[str, int] = {}
    for number, line in enumerate(text.splitlines(), 1):
        words = line.split("#", 1)[0].split()
        if not words:
            continue
        key = words[0].lower()
        if key == "newmtl":
            current = materials.setdefault(" ".join(words[1:]) or f"unnamed{number}", MtlMaterial())
            continue
        if current is None or key in MTL_IGNORED:
            continue
        where = f"{path}:{number}"
        if key in MTL_COLOURS:
            rgb = _mtl_numbers(words[1:], where, key)
            if rgb is not None:
                if len(rgb) == 1:
                    rgb = rgb * 3
                if len(rgb) != 3:
                    warn(where, f"{words[0]} needs 1 or 3 numbers, got {len(rgb)}; the default is used")
                    continue
                if min(rgb) < 0.0:
                    warn(where, f"{words[0]} {' '.join(words[1:])}: negative values are set to 0")
                    rgb = [max(x, 0.0) for x in rgb]
                current.values[MTL_COLOURS[key]] = tuple(rgb)
        elif key == "ns":
            value = _mtl_numbers(words[1:2], where, key)
            if value is not None:
                s = value[0]
                if not 0.0 <= s <= MAX_SHININESS:
                    clamped = min(max(s, 0.0), MAX_SHININESS)
                    warn(where, f"Ns {s:g} is outside [0, {MAX_SHININESS:g}]; {clamped:g} is used")
                    s = clamped
                current.values["shininess"] = s
        elif key in MTL_MAPS:
            if len(words) < 2:
                warn(where, f"{words[0]} names no image; ignored")
                continue
            current.maps[MTL_MAPS[key]] = os.path.join(os.path.dirname(path), words[-1])  # options skipped
        else:
            unknown.setdefault(words[0], number)
    if unknown:
        listed = ", ".join(f"{k} (line {n})" for k, n in unknown.items())
        warn(path, f"unknown statements ignored: {listed}")
    return materials


def _mtl_numbers(words, where, key):
    try:
        values = [float(w) for w in words]
    except ValueError:
        warn(where, f"{key}: {' '.join(words)!r} is not a number; the default is used")
        return None
    if not values or not all(np.isfinite(values)):
        warn(where, f"{key}: needs finite numbers; the default is used")
        return None
    return values


def read_obj(path: str) -> tuple[list[str], list[tuple[str, np.ndarray, np.ndarray | None, np.ndarray]]]:
    """(material libraries, groups): each ``usemtl`` name in order of first use with its
    triangles as (name, positions, uvs or None, faces). Read here rather than by trimesh, which
    drops every material name when one MTL value is malformed. Polygons are fans."""
    with open(path, "rb") as fh:
        text = fh.read().decode("utf-8", errors="replace")
    positions, uvs, libraries = [], [], []
    corners: dict[str, list] = {}
    current = corners.setdefault("", [])
    try:
        for number, line in enumerate(text.splitlines(), 1):
            if line.startswith("v "):
                positions.append(line.split()[1:4])
            elif line.startswith("vt"):
                uvs.append((line.split()[1:3] + ["0"])[:2])
            elif line.startswith("f "):
                refs = [c.split("/") for c in line.split()[1:]]
                vi = [int(c[0]) for c in refs]
                ti = [int(c[1]) if len(c) > 1 and c[1] else 0 for c in refs]
                for k in range(1, len(refs) - 1):
                    current.append((vi[0], vi[k], vi[k + 1], ti[0], ti[k], ti[k + 1], number))
            elif line.startswith("usemtl"):
                current = corners.setdefault(line[6:].strip(), [])
            elif line.startswith("mtllib"):
                libraries += [os.path.join(os.path.dirname(path), w) for w in line.split()[1:]]
        positions = np.array(positions, dtype=np.float64).reshape(-1, 3)
        uvs = np.array(uvs, dtype=np.float64).reshape(-1, 2)
    except ValueError as exc:
        raise MeshError(path, None, f"cannot read mesh (line {_first_bad_line(text, number)}): {exc}") from None
    groups = []
    for name, rows in corners.items():
        if not rows:
            continue
        rows = np.array(rows, dtype=np.int64)
        vi = _resolve(rows[:, 0:3], len(positions), path, rows[:, 6], "vertex")
        has_uv = bool(len(uvs)) and (rows[:, 3:6] != 0).all()
        ti = _resolve(rows[:, 3:6], len(uvs), path, rows[:, 6], "texture coordinate") if has_uv else np.zeros_like(vi)
        keys = vi * (len(uvs) + 1) + ti
        unique, inverse = np.unique(keys.ravel(), return_inverse=True)
        groups.append(
            (
                name,
                positions[unique // (len(uvs) + 1)],
                uvs[unique % (len(uvs) + 1)] if has_uv else None,
                inverse.reshape(-1, 3),
            )
        )
    return libraries, groups


def _first_bad_line(text: str, default: int) -> int:
    """The first v or vt line whose numbers do not parse (the arrays are converted at the end)."""
    for number, line in enumerate(text.splitlines(), 1):
        if line.startswith(("v ", "vt")):
            try:
                [float(w) for w in line.split()[1:]]
            except ValueError:
                return number
    return default


def _resolve(indices: np.ndarray, count: int, path: str, lines: np.ndarray, what: str) -> np.ndarray:
    """OBJ's 1-based (negative: relative to the end) indices as 0-based; MeshError when out of range."""
    out = np.where(indices < 0, indices + count, indices - 1)
    bad = (out < 0) | (out >= count)
    if bad.any():
        line = int(lines[np.argmax(bad.any(axis=1))])
        raise MeshError(path, None, f"line {line}: {what} index out of range (the file has {count})")
    return out
