"""Saving a scene as TOML that loads back equal, keeping the user's file as they wrote it.

A scene loaded from a file remembers its text (``Scene.source_text``). Saving edits that
text with tomlkit instead of writing a new one: a value the edit did not change stays as
written (comments, key order, blank lines, ``0.8`` for a grey colour, a key left out for
its default); a changed value replaces the old one in place, keeping its comment; keys a
light's type no longer uses are removed; lights or objects added or removed become tables
added or removed, matched to the old ones by content so each keeps its comments. A scene
with no text (built in code, or from a dropped mesh) is written in full.

Before anything is written the new text is read back by the loader and must give a scene
equal to the one saved; the write is atomic (viewer/io/images.py), so a failure leaves the
old file as it was.
"""

from __future__ import annotations

import difflib
import json
import os
import tomllib
from dataclasses import fields

import numpy as np
import tomlkit
import tomlkit.items

from ..errors import OutputError, SceneError
from ..mesh.meshes import resolve_mesh_path
from ..scene import MATERIAL_FIELDS, Scene
from .atomic import atomic_write_text
from .scene_load import scene_from_dict


def _plain(value):
    """Tuples, NumPy arrays and scalars as the lists, floats and ints TOML writes."""
    if isinstance(value, (tuple, list, np.ndarray)):
        return [_plain(x) for x in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    return value


def _table(obj, skip=()) -> dict:
    """A dataclass whose fields are its TOML keys (render, camera, material) as a dict."""
    return {f.name: _plain(getattr(obj, f.name)) for f in fields(obj) if f.name not in skip}


def _mesh_file(obj) -> str | None:
    if obj.mesh.startswith("builtin:"):
        return None
    return obj.mesh_file or os.path.abspath(obj.mesh)  # built in code: relative to the working folder


def _mesh_spec(obj, base_dir: str | None, keep_absolute: bool) -> str:
    """How the scene file in ``base_dir`` names the object's mesh: a relative path as
    written while it still names the same file from there, an absolute one as written if
    ``keep_absolute`` (the user wrote it so), else the file's path relative to
    ``base_dir``. ``base_dir`` None: as written."""
    file = _mesh_file(obj)
    if base_dir is None or file is None:
        return obj.mesh
    if os.path.isabs(obj.mesh) and keep_absolute:
        return obj.mesh
    if not os.path.isabs(obj.mesh) and os.path.abspath(resolve_mesh_path(obj.mesh, base_dir)) == file:
        return obj.mesh
    return os.path.relpath(file, base_dir)


def _light(light) -> dict:
    out = {"type": light.type}
    if light.type == "point":
        out["position"] = _plain(light.position)
    else:
        out["direction"] = _plain(light.direction)
    out.update(color=_plain(light.color), intensity=float(light.intensity))
    if light.type == "point":
        out.update(attenuation=light.attenuation.model, coefficients=_plain(light.attenuation.coefficients))
    out["enabled"] = bool(light.enabled)
    return out


def scene_document(scene: Scene, base_dir: str | None = None) -> dict:
    """Every value of ``scene`` as the plain dict a scene file holds (``tomllib.loads`` of
    the saved text gives the same values); mesh paths as seen from ``base_dir``, relative
    ones except those the scene's own text wrote absolute."""
    att = scene.eye_attenuation
    keep_absolute = scene.source_text is not None
    document = {
        "render": _table(scene.render),
        "camera": _table(scene.camera),
        "ambient": {"color": _plain(scene.ambient)},
        "eye_attenuation": {"model": att.model, "coefficients": _plain(att.coefficients)},
        "lights": [_light(light) for light in scene.lights],
        "objects": [_object(o, base_dir, keep_absolute) for o in scene.objects],
    }
    if scene.uniforms:  # [uniforms] only where the scene has some (viewer/renderer/user_uniforms.py)
        document["uniforms"] = {name: _plain(value) for name, value in scene.uniforms.items()}
    return document


def _object(obj, base_dir: str | None, keep_absolute: bool) -> dict:
    """One [[objects]] table. With ``materials = "file"`` its [objects.material] holds only the
    fields that override the file's (the loader reads every field given there as one)."""
    out = {
        "mesh": _mesh_spec(obj, base_dir, keep_absolute),
        **_table(
            obj,
            (
                "mesh",
                "geometry",
                "mesh_file",
                "material",
                "materials",
                "material_overrides",
                "parts",
                "part_materials",
                "rebuild",
            ),
        ),
    }
    material = {name: _plain(getattr(obj.material, name)) for name in MATERIAL_FIELDS}
    if obj.materials == "file":
        out["materials"] = "file"
        material = {name: material[name] for name in obj.material_overrides or ()}
    out["material"] = material
    if obj.materials == "file" and obj.part_materials:
        out["parts"] = {
            key: {name: _plain(given[name]) for name in MATERIAL_FIELDS if name in given}
            for key, given in obj.part_materials.items()
        }
    return out


# --- editing the user's text ------------------------------------------------------------


def _is_number(item) -> bool:
    return isinstance(item, (int, float)) and not isinstance(item, bool)


def _number_item(value, existing):
    """A number as a TOML item in the file's form: a whole number where the file wrote an integer
    stays one (``32`` -> ``64``); floats as Python's shortest repr (``0.9``)."""
    if isinstance(existing, int) and not isinstance(existing, bool) and float(value).is_integer():
        return tomlkit.item(int(value))
    return tomlkit.item(value)


def _set_value(table, key: str, value) -> None:
    """Put ``value`` at ``table[key]``, changing no character of the file that need not change:
    in an array of numbers only the elements whose value changed are rewritten (the others keep
    their text); a triple of equal numbers stays one number where the file wrote one there (a
    grey colour, a uniform scale); a number keeps its form (:func:`_number_item`)."""
    existing = table.get(key)
    numbers = isinstance(value, list) and all(_is_number(x) for x in value)
    if (
        numbers
        and isinstance(existing, tomlkit.items.Array)
        and len(existing) == len(value)
        and all(_is_number(x) for x in existing)
    ):
        for i, (was, now) in enumerate(zip(list(existing), value)):
            if was != now:
                existing[i] = _number_item(now, was)
        return
    if numbers and len(value) == 3 and _is_number(existing) and value[0] == value[1] == value[2]:
        if existing != value[0]:
            table[key] = _number_item(value[0], existing)
        return
    table[key] = _number_item(value, existing) if _is_number(value) else tomlkit.item(value)


def _fresh_table(values: dict, inline: bool = False, spaced: bool = False):
    """A new table of ``values``; ``spaced``: a blank line after it (one inserted among a
    file's tables, which tomlkit does not space as it spaces a new document)."""
    table = tomlkit.inline_table() if inline else tomlkit.table()
    for key, value in values.items():
        table[key] = _fresh_table(value, inline) if isinstance(value, dict) else tomlkit.item(value)
    if spaced:
        table.add(tomlkit.nl())
    return table


def _merge_table(table, new: dict, old: dict) -> None:
    """Make ``table`` (a tomlkit table) hold ``new``, touching only what differs from ``old``
    (the values its text gives)."""
    for key, value in new.items():
        if isinstance(value, dict):
            if key not in table and value == old.get(key):
                continue  # a table left out for its defaults, still all defaults
            if key not in table:
                table[key] = tomlkit.inline_table() if isinstance(table, tomlkit.items.InlineTable) else tomlkit.table()
            _merge_table(table[key], value, old.get(key, {}))
        elif key in ("lights", "objects"):
            _merge_list(table, key, value, old.get(key, []))
        elif key not in old or old[key] != value:
            _set_value(table, key, value)
    for key in [k for k in table if k not in new]:
        del table[key]  # a key the value no longer uses (a light that changed type)


def _fingerprint(values: dict) -> str:
    return json.dumps(values, sort_keys=True)


def _merge_list(table, key: str, new: list, old: list) -> None:
    """The [[lights]] or [[objects]] tables: kept where unchanged, edited where changed,
    removed or added where the list lost or gained entries (matched by content)."""
    array = table.get(key)
    if new == old:
        return
    if not isinstance(array, (tomlkit.items.AoT, tomlkit.items.Array)) or len(array) != len(old):
        aot = tomlkit.aot()
        for values in new:
            aot.append(_fresh_table(values))
        table[key] = aot
        return
    inline = isinstance(array, tomlkit.items.Array)
    pairs = []  # (old index, new index) kept, in order
    matcher = difflib.SequenceMatcher(
        None, [_fingerprint(x) for x in old], [_fingerprint(x) for x in new], autojunk=False
    )
    for tag, i1, i2, j1, j2 in matcher.get_opcodes():
        if tag in ("equal", "replace"):
            pairs += list(zip(range(i1, i2), range(j1, j2)))
    kept = {i for i, _ in pairs}
    for i in sorted(set(range(len(old))) - kept, reverse=True):
        del array[i]
    for position, (i, j) in enumerate(pairs):
        _merge_table(array[position], new[j], old[i])
    matched_new = {j for _, j in pairs}
    for j in range(len(new)):
        if j not in matched_new:
            array.insert(j, _fresh_table(new[j], inline, spaced=not inline))


def _old_values(scene: Scene) -> tuple[tomlkit.TOMLDocument, dict] | None:
    """The tomlkit document of the scene's source text and the values the loader reads
    from it (defaults filled in), or None when there is no usable text."""
    if not scene.source_text:
        return None
    base = os.path.dirname(os.path.abspath(scene.path)) if scene.path else "."
    try:
        document = tomlkit.parse(scene.source_text)
        old = scene_from_dict(tomllib.loads(scene.source_text), base, scene.path, load_meshes=False)
    except (tomllib.TOMLDecodeError, tomlkit.exceptions.ParseError, SceneError):
        return None
    return document, scene_document(old)


def scene_toml(scene: Scene, path) -> str:
    """The text :func:`save_scene` writes to ``path``: the scene's own text edited where
    values changed, or a full document for a scene that has none."""
    path = os.fspath(path)
    base_dir = os.path.dirname(os.path.abspath(path))
    new = scene_document(scene, base_dir)
    previous = _old_values(scene)
    if previous is None:
        document = tomlkit.document()
        document.add(tomlkit.comment("Scene saved by the Phong viewer (python -m viewer view)."))
        for key, value in new.items():
            if isinstance(value, dict):
                document[key] = _fresh_table(value)
        for key in ("lights", "objects"):
            _merge_list(document, key, new[key], [])
    else:
        document, old = previous
        _merge_table(document, new, old)
    return tomlkit.dumps(document)


def write_scene(scene: Scene, path) -> str:
    """Write ``scene`` to ``path`` atomically and return the text written.

    Raises :class:`OutputError` (the path cannot be written: the old file is intact) or
    :class:`SceneError` (a value no scene file may hold), each one line naming the file."""
    path = os.fspath(path)
    if os.path.isdir(path):
        raise OutputError(f"{path}: is a directory, cannot save the scene there")
    text = scene_toml(scene, path)
    base_dir = os.path.dirname(os.path.abspath(path))
    reread = scene_from_dict(tomllib.loads(text), base_dir, path, load_meshes=False)
    expected = scene.copy()
    for obj in expected.objects:
        obj.mesh_file = _mesh_file(obj)
    if reread != expected:  # a bug here, never the user's: refuse rather than lose values
        raise OutputError(f"{path}: not saved: the text would not load back as the same scene")
    atomic_write_text(path, text, "the scene")
    return text


def save_scene(scene: Scene, path) -> str:
    """Save ``scene`` as TOML at ``path`` (see :func:`write_scene`); returns the path, so
    ``load_scene(save_scene(scene, path)) == scene``."""
    write_scene(scene, path)
    return os.fspath(path)
