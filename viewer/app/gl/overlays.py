"""What is drawn over the 3D view: light markers, the picked point's vectors, the split
divider and their labels. Plain functions of the scene, the view and the options: they
return geometry (world-space line vertices) and text positions; the app draws them
clipped to the 3D view (:mod:`viewer.app.gl.pieces` lines, imgui text).
"""

from __future__ import annotations

import textwrap

import numpy as np

from ..camera import scene_bounds
from ..ui.layout import LINE_HEIGHT, UI_MIN_SIZE, Layout, project

VECTOR_COLOURS = {
    "n": (1.0, 1.0, 1.0),
    "l": (1.0, 0.85, 0.2),
    "v": (0.3, 0.9, 1.0),
    "r": (1.0, 0.35, 0.8),
    "h": (0.4, 1.0, 0.4),
}
MARKER_SIZE = 0.08  # of the scene's bounding radius
VECTOR_LENGTH = 0.35  # of the scene's bounding radius
CHAR_WIDTH = 7  # imgui's default font, window units (label boxes for overlap tests)


def _marker_colour(light) -> tuple:
    if not light.enabled:
        return (0.4, 0.4, 0.4, 0.5)
    rgb = np.clip(np.asarray(light.color) / max(max(light.color), 1e-9), 0, 1)
    return (*rgb, 1.0)


def directional_anchor(light, center, radius) -> np.ndarray:
    """Where a directional light's arrow starts: up-light of the scene, outside it."""
    d = np.asarray(light.direction) / np.linalg.norm(light.direction)
    return center - d * radius * 1.8


def directional_tip(light, center, radius) -> np.ndarray:
    """Where a directional light's arrow ends: its head, just outside the scene."""
    d = np.asarray(light.direction) / np.linalg.norm(light.direction)
    return center - d * radius * 1.1


def marker_segments(scene) -> list[tuple]:
    """A small axis cross at each point light, an arrow towards the scene for each directional one."""
    center, radius = scene_bounds(scene)
    out = []
    for light in scene.lights:
        rgba = _marker_colour(light)
        if light.type == "point":
            p = np.asarray(light.position)
            for axis in np.eye(3):
                out += [(*(p - MARKER_SIZE * radius * axis), *rgba), (*(p + MARKER_SIZE * radius * axis), *rgba)]
        else:
            d = np.asarray(light.direction) / np.linalg.norm(light.direction)
            start, end = directional_anchor(light, center, radius), directional_tip(light, center, radius)
            side = np.cross(d, [0, 1, 0] if abs(d[1]) < 0.9 else [1, 0, 0])
            side = side / np.linalg.norm(side) * radius * MARKER_SIZE
            back = end - d * radius * 0.15
            out += [
                (*start, *rgba),
                (*end, *rgba),
                (*end, *rgba),
                (*(back + side), *rgba),
                (*end, *rgba),
                (*(back - side), *rgba),
            ]
    return out


def report_vectors(report) -> list[tuple[str, np.ndarray, tuple]]:
    """(name, view-space vector, colour) of n, v and each light's l, r and h."""
    c = VECTOR_COLOURS
    vectors = [("n", report.n, c["n"]), ("v", report.v, c["v"])]
    for terms in report.lights:
        k = terms.index + 1
        vectors += [(f"l{k}", terms.l, c["l"]), (f"r{k}", terms.r, c["r"]), (f"h{k}", terms.h, c["h"])]
    return vectors


def vector_segments(scene, report) -> list[tuple]:
    _, radius = scene_bounds(scene)
    p = report.hit.point
    out = []
    for _, vector, rgb in report_vectors(report):
        out += [(*p, *rgb, 1.0), (*(p + VECTOR_LENGTH * radius * report.world(vector)), *rgb, 1.0)]
    return out


def world_segments(scene, options, report=None) -> np.ndarray:
    """(N, 7) line vertices (x y z r g b a) in world space: the markers and the vectors."""
    out = marker_segments(scene) if options.markers and scene.objects else []  # none in a placeholder's view
    if report is not None:
        out += vector_segments(scene, report)
    return np.array(out, dtype=np.float64).reshape(-1, 7)  # LineOverlay rounds them to float32 itself


def divider_segment(options) -> np.ndarray | None:
    """The split view's divider as two vertices in the view's NDC, or None."""
    if not options.split:
        return None
    x = 2.0 * options.divider - 1.0
    return np.array([[x, -1, 0, 1, 1, 1, 0.8], [x, 1, 0, 1, 1, 1, 0.8]], dtype="f4")


def label_box(x: float, y: float, text: str) -> tuple[float, float, float, float]:
    return (x, y, x + CHAR_WIDTH * len(text), y + LINE_HEIGHT - 3)


def _overlaps(a, b) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def separate_labels(labels) -> list[tuple[float, float, tuple, str]]:
    """Move labels down (then right) until no two boxes overlap: first come, first placed."""
    placed, boxes = [], []
    for x, y, rgba, text in labels:
        box = label_box(x, y, text)
        for _ in range(64):
            hit = next((b for b in boxes if _overlaps(box, b)), None)
            if hit is None:
                break
            y = hit[3] + 1
            box = label_box(x, y, text)
        boxes.append(box)
        placed.append((x, y, rgba, text))
    return placed


def labels(scene, camera, layout: Layout, options, report=None) -> list[tuple[float, float, tuple, str]]:
    """(x, y, rgba, text) in window coordinates, no two overlapping, all inside the 3D view
    (labels whose anchor falls outside it are left out)."""
    out = []
    center, radius = scene_bounds(scene)
    x0, y0, x1, y1 = layout.view_window_rect
    if options.markers and scene.objects:
        for j, light in enumerate(scene.lights):
            if light.type == "point":
                anchors = [np.asarray(light.position)]
            else:  # at the arrow's start, or at its head where the start is out of the view
                anchors = [directional_anchor(light, center, radius), directional_tip(light, center, radius)]
            points = [xy for xy in (project(camera, layout, at) for at in anchors) if xy]
            xy = next((p for p in points if x0 <= p[0] < x1 and y0 <= p[1] < y1), points[0] if points else None)
            if xy:
                out.append((xy[0] + 4, xy[1] - 14, (1, 1, 1, 0.9 if light.enabled else 0.5), f"L{j + 1}"))
    if report is not None:
        for name, vector, rgb in report_vectors(report):
            xy = project(camera, layout, report.hit.point + (VECTOR_LENGTH + 0.02) * radius * report.world(vector))
            if xy:
                out.append((xy[0], xy[1], (*rgb, 1.0), name))
    if options.split:
        x, _ = layout.to_window(options.divider * layout.view_size[0], 0)
        out += [(x - 52, 8, (1, 1, 1, 1), "Phong"), (x + 10, 8, (1, 1, 1, 1), "Blinn")]
    # anchored inside, and moved left where the text would run past the view's right edge
    inside = [
        (max(x0, min(x, x1 - CHAR_WIDTH * len(t))), y, c, t)
        for x, y, c, t in out
        if x0 <= x and y0 <= y and x < x1 and y < y1
    ]
    return separate_labels(inside)


def small_window_hint(layout: Layout) -> list[tuple[float, float, tuple, str]]:
    """The line at the view's top-left corner saying why the panel and status bar are hidden
    in a window too small for them (the user did not press Tab), wrapped to the view's width."""
    x0, y0, x1, _ = layout.view_window_rect
    text = f"panel hidden: the window needs {UI_MIN_SIZE[0]}x{UI_MIN_SIZE[1]} for it"
    lines = textwrap.wrap(text, max(8, int((x1 - x0 - 8) // CHAR_WIDTH)))
    return [(x0 + 4, y0 + 4 + k * LINE_HEIGHT, (1.0, 0.85, 0.3, 1.0), line) for k, line in enumerate(lines)]


def error_view_wait(layout: Layout, progress) -> list[tuple[float, float, tuple, str]]:
    """The line at the view's bottom-left corner while the error view waits for its reference
    and the status bar (which shows that progress) is hidden: the view shows the live picture
    meanwhile (after Tab a new view size needs a new reference), so without it the error view
    looks switched off for the seconds the reference takes."""
    x0, _, _, y1 = layout.view_window_rect
    share = "" if progress is None else f" {progress * 100:.0f}%"
    return [(x0 + 4, y1 - LINE_HEIGHT - 4, (1.0, 0.85, 0.3, 1.0), f"error view: computing the reference{share}")]


def centred_lines(layout: Layout, lines, rgba=(1.0, 1.0, 1.0, 0.9)) -> list[tuple[float, float, tuple, str]]:
    """``lines`` one under the other about the 3D view's centre, each centred (from the
    view's left edge where it is wider than the view)."""
    x0, y0, x1, y1 = layout.view_window_rect
    top = (y0 + y1 - LINE_HEIGHT * len(lines)) / 2
    return [
        (max(x0 + 8, (x0 + x1 - CHAR_WIDTH * len(text)) / 2), top + k * LINE_HEIGHT, rgba, text)
        for k, text in enumerate(lines)
    ]
