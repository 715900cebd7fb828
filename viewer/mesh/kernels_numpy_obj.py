"""The OBJ text passes of viewer/mesh/_mesh_kernels/obj.c in NumPy (obj_counts, obj_fill), the
same arguments, results and line numbers; viewer/mesh/kernels_numpy.py carries them with the
other passes, viewer/io/mesh_readers.py and viewer/io/stl.py state what they read."""

from __future__ import annotations

import re

import numpy as np

# The C reads numbers with strtod and strtoll (C locale), which skip any leading space
# (" \t\n\v\f\r") and take the longest number they can. A line made only of plain decimal
# numbers takes the fast path here (Python's float() rounds decimals correctly, as glibc's
# strtod does); anything else is read by _strtod and _strtoll, which follow the C functions.
_BLANK = b" \t\r"
_SPACE = b" \t\n\v\f\r"
_DECIMAL = rb"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
_NOT_HEX = rb"(?![xX])"  # "0x1p3" is a hexadecimal number to strtod: the slow path's
_PLAIN_NUMBER = rb"(?>[ \t\r\v\f]*)(?>(" + _DECIMAL + rb"))" + _NOT_HEX
_PLAIN_VERTEX = re.compile(rb"v" + 3 * _PLAIN_NUMBER)
_PLAIN_CORNER = re.compile(rb"[+-]?[0-9]{1,18}(?![0-9])")
_HEX = re.compile(rb"[+-]?0[xX](?:[0-9a-fA-F]+\.?[0-9a-fA-F]*|\.[0-9a-fA-F]+)(?:[pP][+-]?[0-9]+)?")
_SPECIAL = re.compile(rb"([+-]?)(inf(?:inity)?|nan(?:\([0-9A-Za-z_]*\))?)", re.IGNORECASE)
_DECIMAL_AT = re.compile(_DECIMAL)
_INTEGER_AT = re.compile(rb"[+-]?[0-9]+")
_LLONG = 2**63


def _skip_space(text: bytes, at: int) -> int:
    while at < len(text) and text[at] in _SPACE:
        at += 1
    return at


def _strtod(text: bytes, at: int) -> tuple[float, int]:
    """(value, end) as C's strtod(text + at, &end); end == at where no number starts there."""
    start = _skip_space(text, at)
    m = _HEX.match(text, start)
    if m:
        s = m.group().decode()
        try:
            return float.fromhex(s if "p" in s.lower() else s + "p0"), m.end()
        except OverflowError:
            return (float("-inf") if s.startswith("-") else float("inf")), m.end()
    m = _SPECIAL.match(text, start)
    if m:
        return float(m.group(1).decode() + ("nan" if m.group(2)[:1] in b"nN" else "inf")), m.end()
    m = _DECIMAL_AT.match(text, start)
    if m:
        return float(m.group()), m.end()
    return 0.0, at


def _strtoll(text: bytes, at: int) -> tuple[int, int]:
    """(value, end) as C's strtoll(text + at, &end, 10): out of range clamps to LLONG_MIN/MAX."""
    m = _INTEGER_AT.match(text, _skip_space(text, at))
    if not m:
        return 0, at
    return max(-_LLONG, min(_LLONG - 1, int(m.group()))), m.end()


def _statement(line: bytes, kind: int) -> bool:
    return len(line) >= 2 and line[0] == kind and line[1] in _BLANK


class _Lines:
    """An OBJ text's lines as the C walks them (each up to its newline; none after the last),
    with the `v` and `f` statements found by array operations."""

    def __init__(self, text: bytes):
        if not text.endswith(b"\n"):
            text += b"\n"  # the C reads a last line without one the same way
        self.text = text
        self.chars = np.frombuffer(text, dtype=np.uint8)
        self.ends = np.flatnonzero(self.chars == 10)
        self.starts = np.concatenate([[0], self.ends[:-1] + 1])
        padded = np.concatenate([self.chars, np.zeros(2, np.uint8)])
        long_enough = self.ends - self.starts >= 2
        second = padded[self.starts + 1]
        second_blank = (second == 0x20) | (second == 0x09) | (second == 0x0D)
        self.vertex_lines = np.flatnonzero(long_enough & (padded[self.starts] == 0x76) & second_blank)
        self.face_lines = np.flatnonzero(long_enough & (padded[self.starts] == 0x66) & second_blank)

    def joined(self, lines: np.ndarray) -> bytes:
        """These lines, each with its newline."""
        chosen = np.zeros(len(self.starts), dtype=bool)
        chosen[lines] = True
        return self.chars[np.repeat(chosen, self.ends - self.starts + 1)].tobytes()


def _apart(chars: np.ndarray) -> np.ndarray:
    """Where a character ends a word of an f line: a blank or a newline."""
    return (chars == 0x20) | (chars == 0x09) | (chars == 0x0D) | (chars == 0x0A)


def _words_per_line(text: bytes) -> np.ndarray:
    """Blank-separated words (blanks: space, tab, CR) of each line of ``text`` (lines ending in
    newlines), the C's way of counting a face's corners."""
    chars = np.frombuffer(text, dtype=np.uint8)
    newlines = np.flatnonzero(chars == 10)
    apart = _apart(chars)
    starts = np.flatnonzero(~apart & np.concatenate([[True], apart[:-1]]))
    return np.bincount(np.searchsorted(newlines, starts), minlength=len(newlines))


def obj_counts(text):
    """(vertices, triangles) of an OBJ text: `v` statements, and each `f`'s corners less 2."""
    lines = _Lines(bytes(text))
    corners = _words_per_line(lines.joined(lines.face_lines)) - 1  # less the `f`
    return len(lines.vertex_lines), int(np.maximum(corners - 2, 0).sum())


def _plain_vertices(vertex_text: bytes, count: int):
    """The coordinates of ``count`` v lines, each `v` and three numbers that Python's float()
    reads as strtod does (no `_`, no hexadecimal), or None: read them line by line."""
    words = vertex_text.split()  # strtod skips any space between numbers, \v and \f too
    if len(words) != 4 * count or words.count(b"v") != count or words[::4].count(b"v") != count or b"_" in vertex_text:
        return None
    del words[::4]
    try:
        return np.array(list(map(float, words)), dtype=np.float64)
    except ValueError:  # 0x1p3, 1e5x, ...: not a whole number to float()
        return None


def _plain_corners(face_text: bytes, count: int):
    """(ids as written, corners per line) of ``count`` f lines whose corners are plain
    integers, each perhaps followed by `/t/n`, or None: read them line by line."""
    if b"\v" in face_text or b"\f" in face_text:  # not blanks to the C, spaces to split()
        return None
    if b"/" in face_text:  # drop each corner's /t/n: from a slash up to the next blank
        chars = np.frombuffer(face_text, dtype=np.uint8)
        at = np.arange(len(chars))
        apart = np.maximum.accumulate(np.where(_apart(chars), at, -1))
        slash = np.maximum.accumulate(np.where(chars == 0x2F, at, -1))
        face_text = chars[slash <= apart].tobytes()
    words = face_text.split()
    if words.count(b"f") != count or b"_" in face_text:  # int() reads 1_0 as 10, strtoll as 1
        return None
    try:  # int() of [+-]digits is strtoll's value; anything else raises, or overflows int64
        ids = np.array([int(word) for word in words if word != b"f"], dtype=np.int64)
    except (ValueError, OverflowError):
        return None
    return ids, _words_per_line(face_text) - 1


def obj_fill(text, positions, faces):
    """An OBJ text's positions and fanned triangles into the arrays; 0, or the number of the
    first line it cannot read (mk_obj_fill). Files of plain lines are read in bulk; any other
    goes line by line through the C functions' rules (_obj_fill_lines)."""
    text = bytes(text)
    pos = np.asarray(positions).reshape(-1)
    tri = np.asarray(faces).reshape(-1)
    lines = _Lines(text)
    face_lines = lines.face_lines
    xyz = (
        _plain_vertices(lines.joined(lines.vertex_lines), len(lines.vertex_lines))
        if len(lines.vertex_lines) <= pos.size // 3
        else None
    )
    corners = _plain_corners(lines.joined(face_lines), len(face_lines)) if xyz is not None else None
    if corners is None:
        return _obj_fill_lines(text, pos, tri)
    ids, per_line = corners
    if (ids == 0).any() or np.maximum(per_line - 2, 0).sum() > tri.size // 3:
        return _obj_fill_lines(text, pos, tri)  # the line it fails at, found as the C finds it
    # negative ids count back from the vertices before the line
    before = np.searchsorted(lines.vertex_lines, face_lines)
    ids = np.where(ids > 0, ids - 1, np.repeat(before, per_line) + ids)
    if (ids < 0).any():  # the C takes a corner before the first vertex for no corner at all
        return _obj_fill_lines(text, pos, tri)
    offset = np.cumsum(per_line) - per_line
    fans = np.maximum(per_line - 2, 0)
    first = np.repeat(offset, fans)
    step = np.arange(fans.sum()) - np.repeat(np.cumsum(fans) - fans, fans) + 1
    triangles = np.stack([ids[first], ids[first + step], ids[first + step + 1]], axis=1)
    pos[: xyz.size] = xyz
    tri[: triangles.size] = triangles.reshape(-1)
    return 0


def _obj_fill_lines(text: bytes, pos: np.ndarray, tri: np.ndarray) -> int:
    """obj_fill line by line, every number read as strtod and strtoll read it."""
    vertex_room, triangle_room = pos.size // 3, tri.size // 3
    vertices = triangles = 0
    xyz, corners = [], []
    line_start = 0
    end = len(text)
    line_number = 0
    bad = 0
    while line_start < end:
        eol = text.find(b"\n", line_start)
        eol = end if eol < 0 else eol
        line_number += 1
        line = text[line_start:eol]
        if _statement(line, 0x76):
            if vertices >= vertex_room:
                bad = line_number
                break
            m = _PLAIN_VERTEX.match(line)
            if m:
                xyz.extend((float(m.group(1)), float(m.group(2)), float(m.group(3))))
            else:
                at = line_start + 1
                for _ in range(3):
                    x, after = _strtod(text, at)
                    if after == at or after > eol:
                        bad = line_number
                        break
                    xyz.append(x)
                    at = after
                if bad:
                    break
            vertices += 1
        elif _statement(line, 0x66):
            first = previous = -1
            at = line_start + 1
            while True:
                while at < eol and text[at] in _BLANK:
                    at += 1
                if at >= eol:
                    break
                m = _PLAIN_CORNER.match(text, at)
                if m:
                    number, after = int(m.group()), m.end()
                else:
                    number, after = _strtoll(text, at)
                    if after == at:
                        bad = line_number
                        break
                if number == 0:
                    bad = line_number
                    break
                number = number - 1 if number > 0 else vertices + number
                while after < eol and text[after] not in _BLANK:  # the /t/n of this corner
                    after += 1
                at = after
                if first < 0:
                    first = number
                elif previous < 0:
                    previous = number
                else:
                    if triangles >= triangle_room:
                        bad = line_number
                        break
                    corners.extend((first, previous, number))
                    triangles += 1
                    previous = number
            if bad:
                break
        line_start = eol + 1
    pos[: len(xyz)] = xyz
    tri[: len(corners)] = corners
    return bad
