"""When a big mesh's upload analyses pay (viewer/mesh/analysis.py): the coherent triangle order
and the closed-mesh test behind back-face culling, chosen per mesh from its size, the frames a
renderer expects to draw of it and the pixels of its frames. The figures are llvmpipe's on this
machine (docs/speed.md); :class:`viewer.renderer.draw.Renderer` asks.
"""

from __future__ import annotations

# The coherent triangle order costs about as much as this many frames of the mesh it speeds
# up, so a big mesh is reordered only where that many frames are expected; below
# ANALYSE_ALWAYS_FACES it costs about 0.1 s.
ANALYSIS_PAYBACK_FRAMES = 16
ANALYSE_ALWAYS_FACES = 200_000
# A mesh drawn once in its own order is culled (after the closed-mesh test, Mesh.closed, ~40 ns
# a face here) up to this many faces a pixel. Its frames are filtered (coverage.py, from
# COVERING_MIN_DENSITY faces a pixel), and culling then saves only the back faces that cover a
# sample: fresh renders at
# 512^2 came out even at 4 faces a pixel (1 M faces), 0.1 s slower culled at 16 (4 M) and 0.6 s
# at 64 (16 M).
ONE_SHOT_CULL_DENSITY = 4


def reorder_pays(face_count: int, analyse, expected_frames: int | None) -> bool:
    """Whether a mesh is uploaded in the coherent order: always when ``analyse`` is True, never
    when False; under "auto" when the mesh is small (ANALYSE_ALWAYS_FACES: the sort costs
    milliseconds) or the frames expected (None: many, an interactive session) reach
    ANALYSIS_PAYBACK_FRAMES."""
    if analyse != "auto":
        return bool(analyse)
    return face_count <= ANALYSE_ALWAYS_FACES or expected_frames is None \
        or expected_frames >= ANALYSIS_PAYBACK_FRAMES


def culling_pays(face_count: int, pixels: int | None) -> bool:
    """Whether a mesh kept in its own order is worth its closed-mesh test in frames of ``pixels``
    pixels (None: any): a small mesh always, a big one while it has at most
    ONE_SHOT_CULL_DENSITY faces a pixel."""
    return pixels is None or face_count <= ANALYSE_ALWAYS_FACES or face_count <= ONE_SHOT_CULL_DENSITY * pixels


def analysed_in_background(face_count: int) -> bool:
    """Whether a reordered mesh's analyses are worth a thread of their own in the viewer (it is
    drawn at once as it is meanwhile): above ANALYSE_ALWAYS_FACES."""
    return face_count > ANALYSE_ALWAYS_FACES
