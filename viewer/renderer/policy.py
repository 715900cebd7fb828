"""The render policy: every speed decision of the renderer and the viewer, in one frozen object.

A :class:`RenderPolicy` is chosen once per context from the GL renderer string
(:func:`choose_policy`): a CPU rasteriser (llvmpipe, softpipe, swrast, SwiftShader, Microsoft's
Basic Render Driver) gets :data:`SOFTWARE`, the figures measured on llvmpipe (docs/speed.md);
anything else :data:`HARDWARE`, which draws exact meshes and switches a fast path on only where a
measurement of the first exact draws says it pays (viewer/renderer/trials.py, viewer/mesh/standins.py's
StandInGate). ``VIEWER_POLICY=auto|software|hardware`` overrides the choice. Every decision
here gives the same pixels (docs/drivers.md, "Render policies"): the covering pass is exact by
construction, stand-ins are drawn only while the camera moves, and upload steps move the same
bytes. A variant is made with :func:`dataclasses.replace` (or :meth:`Renderer.using` for a while);
nothing mutates a policy or a module constant.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, replace

from ..errors import ViewerError

POLICY_ENV = "VIEWER_POLICY"
POLICY_NAMES = ("auto", "software", "hardware")
# GL_RENDERER strings of CPU rasterisers: Mesa's llvmpipe, softpipe and swrast ("Software Rasterizer"), Google's
# SwiftShader (Chromium's WebGL without a GPU), Windows' WARP ("Microsoft Basic Render Driver").
SOFTWARE_RENDERERS = re.compile(
    r"llvmpipe|softpipe|swrast|software rasterizer|swiftshader|microsoft basic render", re.IGNORECASE
)


@dataclass(frozen=True)
class RenderPolicy:
    """What the renderer and the viewer do for speed; no field changes a pixel of an exact frame.

    The figures are llvmpipe's (:data:`SOFTWARE`, each named where it is measured);
    :data:`HARDWARE` differs where a GPU makes them wrong (see docs/drivers.md's table)."""

    name: str = "software"

    # -- the covering pass (viewer/renderer/coverage.py) ------------------------------------------
    # True: frames of a big mesh dense in the frame draw only the triangles that can cover a
    # sample; False: never; "measure": where timing its first exact draws both ways says the
    # pass pays (viewer/renderer/trials.py), decided again for each frame size.
    filter_triangles: bool | str = True
    # Filtered (or tried) from covering_min_density faces a pixel and covering_min_faces faces:
    # below it the pass and the buffer write cost about what llvmpipe saves with the camera moving
    # (scripts/measure_coverage.py, docs/speed.md "Big meshes").
    covering_min_faces: int = 65_536
    covering_min_density: float = 2.0

    # -- the upload analyses (viewer/mesh/analysis.py: coherent order, closed-mesh test) -------------
    # "auto": as the rules below say; True: always reordered and culled when closed; False: the mesh
    # as read, unculled (to measure the gain).
    analyse_meshes: bool | str = "auto"
    reorder_meshes: bool = True  # False: the mesh's own order everywhere (to measure the gain)
    cull_closed_back_faces: bool = True  # back faces of closed meshes wholly beyond the near plane
    # Meshes up to this many faces are always analysed (their sort is cheap; docs/speed.md, "Big meshes").
    analyse_always_faces: int = 200_000
    # The coherent order costs about as many llvmpipe frames of the mesh as this: a bigger mesh is
    # reordered only where that many frames are expected (None: never, it does not repay).
    analysis_payback_frames: int | None = 16
    # A big mesh in its own order is culled (after its closed-mesh test) up to this many faces a
    # pixel: fresh one-shot renders with and without culling, docs/speed.md ("Big meshes").
    one_shot_cull_density: float = 4.0

    # -- deferred shading (viewer/renderer/draw.py) ---------------------------------------------------
    # "auto": by deferred_rules; True / False: forced (the benchmarks compare both).
    deferred: bool | str = "auto"
    # (lights, faces a pixel) from which deferred shading pays: llvmpipe shades 4x4 blocks, so
    # forward shading wastes lanes with small triangles (`bench --study scaling`, docs/speed.md).
    deferred_rules: tuple = ((8, 1.0 / 256.0), (4, 1.0 / 64.0), (2, 1.0 / 8.0))
    # Where lighting coordinates have their origin (frame.glsl): "object" (each object's centre,
    # exact for far cameras) or "eye" (plain view space, `bench --study distance` measures it).
    shading_origin: str = "object"

    # -- stand-ins while the camera moves (viewer/mesh/standins.py) ---------------------------------
    # Meshes above this many faces get a stand-in (None: none).
    stand_in_above_faces: int | None = 1_000_000
    # Faces of a stand-in: drawn at interactive rates on llvmpipe at the window's size (docs/speed.md).
    stand_in_faces: int = 50_000
    # True: a big mesh is always drawn as its stand-in while moving; "measure": only while a
    # measured exact frame of the view exceeds frame_budget_ms (off again below
    # stand_in_off_share of it; measured again after a resize).
    stand_ins: bool | str = True
    frame_budget_ms: float = 1000.0 / 30.0
    stand_in_off_share: float = 0.5

    # -- uploads (viewer/renderer/gpu_mesh.py) --------------------------------------------------------
    # Bytes a stepped upload fills a frame: a few ms of interleaving and buffer writes on llvmpipe
    # (docs/viewer.md; scripts/measure_policy.py measures the steps on any GL).
    upload_step_bytes: int = 8 << 20

    # -- how this renderer is used (set by whoever makes it, not by the GL) ---------------------
    # Frames expected of each mesh (None: many, an interactive session; 1: a one-shot render).
    expected_frames: int | None = None
    # The viewer: a big mesh's analyses run in a thread, the analysed upload swaps in when done
    # (and, stepped_uploads, is filled upload_step_bytes a frame).
    background_analyses: bool = False
    stepped_uploads: bool = False

    # -- rules --------------------------------------------------------------------------------------------

    def reorder_pays(self, face_count: int) -> bool:
        """Whether a mesh is uploaded in the coherent order: always when ``analyse_meshes`` is
        True, never when False; under "auto" when it is small (analyse_always_faces) or the
        frames expected (None: many) reach analysis_payback_frames."""
        if self.analyse_meshes != "auto":
            return bool(self.analyse_meshes)
        if face_count <= self.analyse_always_faces:
            return True
        return self.analysis_payback_frames is not None and (
            self.expected_frames is None or self.expected_frames >= self.analysis_payback_frames
        )

    def culling_pays(self, face_count: int, pixels: int | None) -> bool:
        """Whether a mesh kept in its own order is worth its closed-mesh test in frames of
        ``pixels`` pixels (None: any): a small mesh always, a big one while it has at most
        one_shot_cull_density faces a pixel."""
        return (
            pixels is None
            or face_count <= self.analyse_always_faces
            or face_count <= self.one_shot_cull_density * pixels
        )

    def analysed_in_background(self, face_count: int) -> bool:
        """Whether a reordered mesh's analyses are worth a thread of their own in the viewer
        (it is drawn at once as it is meanwhile): above analyse_always_faces."""
        return face_count > self.analyse_always_faces

    def may_filter(self, faces: int, samples: int, size, max_frame: int) -> bool:
        """Whether frames of a mesh of ``faces`` triangles into a ``size`` target of ``samples``
        samples a pixel may be filtered (or tried, under "measure"): big meshes, dense in the
        frame, single-sampled targets (a multisampled one's sample positions are the GL's own)."""
        return (
            bool(self.filter_triangles)
            and samples <= 1
            and faces >= self.covering_min_faces
            and faces >= self.covering_min_density * size[0] * size[1]
            and max(size) <= max_frame
        )

    def deferred_pays(self, lights: int, faces_per_pixel: float) -> bool:
        """Under ``deferred = "auto"``: whether this many lights at this density shade deferred."""
        return any(lights >= n and faces_per_pixel >= d for n, d in self.deferred_rules)

    def needs_stand_in(self, face_count: int) -> bool:
        """Whether a mesh this big is one a stand-in may replace while the camera moves."""
        return bool(self.stand_ins) and self.stand_in_above_faces is not None and face_count > self.stand_in_above_faces

    # -- variants ------------------------------------------------------------------------------------

    def interactive(self) -> RenderPolicy:
        """This policy for the viewer: analyses in the background, uploads in steps."""
        return replace(self, expected_frames=None, background_analyses=True, stepped_uploads=True)

    def one_shot(self) -> RenderPolicy:
        """This policy for a render of one frame (big meshes keep their own order)."""
        return replace(self, expected_frames=1)


SOFTWARE = RenderPolicy()
# A GPU draws big meshes whole at interactive rates: no stand-ins and no covering pass unless a
# measured frame says otherwise, no coherent order for big meshes (the sort costs the CPU what
# it saves the GPU many times over), uploads in large steps. The deferred rules are
# llvmpipe's until a GPU run measures them (scripts/gpu_check.sh writes the figures).
HARDWARE = replace(
    SOFTWARE,
    name="hardware",
    filter_triangles="measure",
    stand_ins="measure",
    analysis_payback_frames=None,
    upload_step_bytes=256 << 20,
)
POLICIES = {"software": SOFTWARE, "hardware": HARDWARE}


def is_software_renderer(renderer: str) -> bool:
    """Whether a GL_RENDERER string names a CPU rasteriser."""
    return bool(SOFTWARE_RENDERERS.search(renderer or ""))


def requested_policy(name: str | None = None) -> str:
    """``name``, else $VIEWER_POLICY, else ``auto``; one of :data:`POLICY_NAMES`."""
    value = (name or os.environ.get(POLICY_ENV) or "auto").strip().lower()
    if value not in POLICY_NAMES:
        where = "policy" if name else POLICY_ENV
        raise ViewerError(f"{where}: unknown render policy {value!r} (choose {', '.join(POLICY_NAMES)})")
    return value


def policy_for_renderer(renderer: str, name: str | None = None) -> RenderPolicy:
    """The policy for a GL_RENDERER string: :func:`requested_policy`, ``auto`` choosing
    :data:`SOFTWARE` for a CPU rasteriser and :data:`HARDWARE` otherwise."""
    value = requested_policy(name)
    if value == "auto":
        value = "software" if is_software_renderer(renderer) else "hardware"
    return POLICIES[value]


def choose_policy(ctx, name: str | None = None) -> RenderPolicy:
    """The policy for ``ctx``'s renderer (:func:`policy_for_renderer`)."""
    return policy_for_renderer(ctx.info.get("GL_RENDERER", ""), name)
