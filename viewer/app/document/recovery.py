"""Recovery files: unsaved edits kept on disk while a scene has them, so a viewer that was
killed (a driver crash, an out-of-memory kill, a lost SSH session) loses nothing.

While the document has unsaved changes, :class:`RecoveryKeeper` writes the scene, as the
TOML text Ctrl+S would write (:func:`viewer.io.scene_save.scene_toml`), to a recovery file
in the user's state directory, at most :data:`WRITE_INTERVAL_S` (+ one poll) behind the last
recorded edit, atomically (:func:`viewer.io.atomic.atomic_write_text`). A save, a revert, an
undo back to the file or a clean quit removes it. The next view of the same file reads it
back (:func:`read_recovery`): all of it or nothing; one that does not load, or whose base
file changed on disk since, is set aside as ``*.bad`` (:func:`set_aside`).

The format (docs/reliability.md states it for users): a header of comment lines, each
``# recovery.KEY = TOML value``, closed by ``# recovery.end``, then the scene text. The
whole file is still TOML; its mesh paths are relative to the scene's own folder.
GL-free.
"""

from __future__ import annotations

import hashlib
import os
import time
import tomllib
from dataclasses import dataclass, field

FORMAT = 1
WRITE_INTERVAL_S = 1.0  # at most one write a second: <= 1 s + one poll behind an edit (bound: 2 s)
DIGEST_LIMIT_BYTES = 64 << 20  # bigger base files (a huge mesh: ~0.2 s to hash) are matched by size and mtime
HEADER_PREFIX = "# recovery."
HEADER_END = "# recovery.end"


def state_dir() -> str:
    """$XDG_STATE_HOME/phong-viewer/recovery (default ~/.local/state/phong-viewer/recovery)."""
    base = os.environ.get("XDG_STATE_HOME") or os.path.join(os.path.expanduser("~"), ".local", "state")
    return os.path.join(base, "phong-viewer", "recovery")


def recovery_path(key: str) -> str:
    """The recovery file of the document keyed by file ``key`` (an absolute path): its name and
    a hash of the path, so two scene.toml in different folders do not share one."""
    key = os.path.abspath(key)
    digest = hashlib.sha256(key.encode("utf-8")).hexdigest()[:16]
    stem = os.path.splitext(os.path.basename(key))[0] or "scene"
    return os.path.join(state_dir(), f"{stem}-{digest}.recovery.toml")


def file_facts(path: str) -> dict:
    """What a recovery file was based on: the file's mtime (ns), size and SHA-256 (None for a
    file over DIGEST_LIMIT_BYTES, matched by size and mtime then)."""
    st = os.stat(path)
    digest = None
    if st.st_size <= DIGEST_LIMIT_BYTES:
        h = hashlib.sha256()
        with open(path, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
        digest = h.hexdigest()
    return {"mtime_ns": st.st_mtime_ns, "size": st.st_size, "sha256": digest or ""}


def same_base(recorded: dict, now: dict) -> bool:
    """The base file is the one the edits were made on: same content (size and digest), or,
    past the digest limit, same size and mtime. A touched but unchanged file still matches."""
    if recorded.get("size") != now["size"]:
        return False
    if recorded.get("sha256") and now["sha256"]:
        return recorded["sha256"] == now["sha256"]
    return recorded.get("mtime_ns") == now["mtime_ns"]


def _toml_value(value) -> str:
    import tomlkit

    return tomlkit.item(value).as_string()


def recovery_text(key: str, base: dict, scene_text: str, meshes: list[str], written: float | None = None) -> str:
    """The recovery file's text: the header, then ``scene_text`` unchanged."""
    written = time.time() if written is None else written
    stamp = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(written))
    header = {"format": FORMAT, "scene": os.path.abspath(key), "base": base, "written": stamp, "meshes": list(meshes)}
    lines = ["# Phong viewer recovery file: unsaved edits of the scene below (docs/reliability.md)."]
    for name, value in header.items():
        if isinstance(value, dict):
            value = "{" + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + "}"
        else:
            value = _toml_value(value)
        lines.append(f"{HEADER_PREFIX}{name} = {value}")
    lines.append(HEADER_END)
    return "\n".join(lines) + "\n" + scene_text


@dataclass
class Recovered:
    """A recovery file read back: its header and the scene text after it."""

    path: str
    scene: str
    base: dict
    written: str
    meshes: list[str] = field(default_factory=list)
    scene_text: str = ""


def read_recovery(path: str) -> Recovered:
    """Parse a recovery file; raises ValueError naming what is wrong."""
    with open(path, "rb") as fh:
        text = fh.read().decode("utf-8")
    header, rest = {}, text
    lines = text.split("\n")
    for index, line in enumerate(lines):
        if line == HEADER_END:
            rest = "\n".join(lines[index + 1 :])
            break
        if line.startswith(HEADER_PREFIX):
            name, _, value = line[len(HEADER_PREFIX) :].partition(" = ")
            try:
                header[name] = tomllib.loads(f"v = {value}")["v"]
            except tomllib.TOMLDecodeError as exc:
                raise ValueError(f"header line {index + 1} ({name}): {exc}") from None
    else:
        raise ValueError("no header end (the file was cut short)")
    if header.get("format") != FORMAT:
        raise ValueError(f"format {header.get('format')!r}, this viewer reads {FORMAT}")
    missing = [k for k in ("scene", "base", "written") if k not in header]
    if missing:
        raise ValueError(f"header lacks {', '.join(missing)}")
    return Recovered(
        path, header["scene"], dict(header["base"]), header["written"], list(header.get("meshes", [])), rest
    )


def set_aside(path: str) -> str:
    """Rename a recovery file that cannot be applied to ``path + ".bad"`` (kept for the user)."""
    bad = path + ".bad"
    os.replace(path, bad)
    return bad


def _flat(value, prefix: str, out: dict) -> None:
    if isinstance(value, dict):
        for k, v in value.items():
            _flat(v, f"{prefix}.{k}" if prefix else k, out)
    elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
        for i, v in enumerate(value):
            _flat(v, f"{prefix}[{i}]", out)
        out[f"{prefix}#"] = len(value)
    else:
        out[prefix] = value


def changed_fields(before, after, limit: int = 4) -> str:
    """The scene fields that differ between two scenes, for a status line: ``lights[0].color,
    objects[0].material.shininess`` (the camera is the view, left out)."""
    from ...io.scene_save import scene_document

    a, b = {}, {}
    _flat({k: v for k, v in scene_document(before).items() if k != "camera"}, "", a)
    _flat({k: v for k, v in scene_document(after).items() if k != "camera"}, "", b)
    names = sorted({k.rstrip("#") for k in set(a) | set(b) if a.get(k) != b.get(k)})
    names = [n for n in names if not any(n != m and n.startswith(m + ".") for m in names)]
    shown = ", ".join(names[:limit])
    return shown + (f" and {len(names) - limit} more" if len(names) > limit else "")


class RecoveryKeeper:
    """Keeps one document's recovery file in step with its unsaved state (see the module)."""

    def __init__(self):
        self.written_file: str | None = None  # the recovery file this session wrote last
        self._state = None  # the history state it holds
        self._last_write = -1e9
        self.failure_reported = False

    def due(self, state) -> bool:
        return state is not self._state and time.monotonic() - self._last_write >= WRITE_INTERVAL_S

    def write(self, key: str, base: dict, scene_text: str, meshes: list[str], state) -> str:
        """Write the recovery file of ``key`` (atomically; the folder made if needed)."""
        from ...io.atomic import atomic_write_text

        path = recovery_path(key)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        self._last_write = time.monotonic()
        self._state = state
        atomic_write_text(path, recovery_text(key, base, scene_text, meshes), "a recovery file")
        if self.written_file and self.written_file != path:
            self.remove()
        self.written_file = path
        return path

    def adopt(self, path: str, state) -> None:
        """A recovery file read back and applied: it is this session's now."""
        self.written_file, self._state = path, state

    def remove(self) -> None:
        """The edits are saved, reverted or given up: the recovery file goes."""
        if self.written_file is not None:
            try:
                os.unlink(self.written_file)
            except FileNotFoundError:
                pass
        self.written_file, self._state = None, None

    def forget(self) -> None:
        """Another document opened: the last one's recovery file stays (its edits are not lost)."""
        self.written_file, self._state = None, None
