"""The status view-model: everything the panel and the status bar show about the app's
state, gathered from the App's parts in one place (:func:`build_status`, once a frame), so
the UI never reaches into the timer, the reloader or the error view.

To show something new, add a field here and fill it in :func:`build_status`.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

from ...renderer.variants import variant_label

TITLE = "Phong viewer"
FPS_WINDOW_S = 1.0


@dataclass
class Message:
    at: float
    level: str  # "info" | "error"
    text: str


@dataclass
class StatusView:
    view_size: tuple[int, int] = (0, 0)
    gpu_ms: float | None = None  # the last valid GPU time of the 3D view
    frame_ms: float | None = None  # CPU time of the last frame
    fps: float | None = None  # frames drawn in the last second, per second; None: idle
    continuous: bool = False
    programs: str = ""  # the variants that drew the last frame
    # "objects[N]" (one material) or "objects[N].parts.KEY" -> the variant drawing it (variant_label)
    object_programs: dict[str, str] = field(default_factory=dict)
    shader_errors: list[str] = field(default_factory=list)  # "FILE:LINE: message"
    reload_line: str = ""  # "shaders reloaded: ..." or "watching N shader files"
    messages: list[Message] = field(default_factory=list)  # newest last
    last_screenshot: str | None = None  # absolute path of the PNG
    scene_name: str = "(none)"  # the scene file, or the mesh loaded
    renderer: str = ""  # the GL renderer and the render policy in force
    loading: str | None = None  # the file being read in the background
    loading_stage: str = ""  # its stage: reading, normals, upload, drawing
    loading_fraction: float = 0.0  # 0..1 of that stage
    simplified: str | None = None  # what was drawn simplified while moving, or None
    shader_note: str | None = None  # what a custom shader turns off (viewer/app/playground.py)
    custom_shader: bool = False  # the lighting drawn is the user's: the error view says so
    error_progress: float | None = None  # 0..1 while the reference renders
    error_stats: object = None  # ErrorStats of the current view, or None

    @property
    def figures(self) -> str:
        w, h = self.view_size
        gpu = f"{self.gpu_ms:.2f} ms" if self.gpu_ms is not None else "-"
        frame = f"{self.frame_ms:.1f} ms" if self.frame_ms is not None else "-"
        fps = "idle" if self.fps is None else f"{self.fps:.0f} FPS" + (" (continuous)" if self.continuous else "")
        text = f"{w}x{h} | GPU {gpu} | frame {frame} | {fps} | "
        # the error view's figures before the variants: on a narrow window the line's end is cut off
        if self.error_stats is not None:
            text += f"{'your shader vs the reference' if self.custom_shader else 'vs reference'}: {self.error_stats.summary} | "
        elif self.error_progress is not None:
            text += f"reference {self.error_progress * 100:.0f}% | "
        text += self.programs or "no program"
        if self.simplified:
            text += f" | {self.simplified}"
        if self.shader_note:
            text += f" | {self.shader_note}"
        if self.error_stats is not None and self.error_stats.edge_note:
            text += f" | {self.error_stats.edge_note}"
        return text

    @property
    def latest(self) -> Message | None:
        """What the status bar's second line shows: a shader error first, else the newest message."""
        if self.shader_errors:
            more = f"  (+{len(self.shader_errors) - 1} more in the panel)" if len(self.shader_errors) > 1 else ""
            return Message(0.0, "error", self.shader_errors[0] + more)
        return self.messages[-1] if self.messages else None


def loading_text(path: str, stage: str, fraction: float) -> str:
    """A background load's progress line: "loading NAME: STAGE NN%" (reading has no share)."""
    share = f" {fraction:.0%}" if fraction > 0 else ""
    return f"loading {os.path.basename(path)}: {stage}{share}"


def mesh_label(obj, with_faces: bool = False) -> str:
    """An object's mesh for the UI: its file's name, or for one only in memory (viewer.show(mesh):
    ``<Trimesh>``) what it is, ``Trimesh in memory`` (and its triangles)."""
    if not (obj.mesh.startswith("<") and obj.mesh.endswith(">")):
        return os.path.basename(obj.mesh)
    faces = f", {obj.geometry.face_count:,} triangles" if with_faces and obj.geometry is not None else ""
    return f"{obj.mesh[1:-1]} in memory{faces}"


def scene_label(scene_path: str | None, scene) -> str:
    """The scene's name for the title and the panel: its file, else its (single) mesh."""
    if scene_path:
        return os.path.basename(scene_path)
    meshes = [mesh_label(o, with_faces=True) for o in scene.objects]
    if meshes:
        return meshes[0] + (f" (+{len(meshes) - 1} objects)" if len(meshes) > 1 else "")
    return "(none)"


def window_title(document, unsaved: bool) -> str:
    """The window's title: the viewer, the document's name (its file, the file its placeholder
    stands for, else its mesh) and `` *`` while there are unsaved changes."""
    return f"{TITLE}: {scene_label(document.path or document.placeholder, document.scene)}{' *' if unsaved else ''}"


def renderer_label(ctx, policy) -> str:
    """The status bar's name of the OpenGL in use and the render policy: "llvmpipe | policy: software"."""
    from ...context import driver_name

    return f"{driver_name(ctx)} | policy: {policy.name}"


def _variants(app) -> tuple[str, dict[str, str]]:
    """The status bar's programs ("blinn/fragment (2 variants)": the objects' variants counted
    where there are more than the frame's programs named) and the variant of each object,
    or of each part of an object of several (keyed as the panel's controls of it are)."""
    from ...features import drawable_features
    from ...surface import part_keys

    drawn, mode, scene = app.view.drawn_features, app.renderer.specialise, app.scene
    # in the view's order, left to right: "phong/fragment, blinn/fragment" in split view
    models = ", ".join(dict.fromkeys("uber" if f.uber else f"{f.specular}/{f.shading}" for f in drawn))
    if not drawn or not scene.objects:
        return models, {}
    count = len({own for f in drawn for own in drawable_features(scene, f, mode)})
    # one per drawable, in scene.drawables() order; in split view each half's, left to right
    halves = [iter(drawable_features(scene, f, mode)) for f in dict.fromkeys(drawn)]
    labels = {}
    for i, obj in enumerate(scene.objects):
        parts = [" | ".join(dict.fromkeys(variant_label(next(own)) for own in halves)) for _ in obj.drawables()]
        if len(parts) == 1:
            labels[f"objects[{i}]"] = parts[0]
        else:
            labels.update({f"objects[{i}].parts.{key}": label for key, label in zip(part_keys(obj.parts), parts)})
    more = count > len(set(drawn))  # objects drawn with variants of their own, beyond the frame's programs
    return models + (f" ({count} variants)" if more else ""), labels


def _shader_errors(app) -> list[str]:
    """The reloader's errors, then those of the variants the view drew with the scene's program
    instead (viewer/renderer/variants.py), each said once and named as such."""
    fell_back = {}
    for own, exc in app.view.drawn_fallbacks:
        for error in exc.errors or [(exc.stage, 0, str(exc).splitlines()[0] if str(exc) else exc.stage)]:
            fell_back.setdefault(tuple(error), own)
    errors = [*map(tuple, app.reloader.errors), *(e for e in fell_back if e not in app.reloader.errors)]
    out = []
    for path, line, text in dict.fromkeys(errors):
        own = fell_back.get((path, line, text))
        why = f" (the '{variant_label(own)}' variant: the scene's program draws it)" if own is not None else ""
        out.append(f"{os.path.basename(path)}:{line}: {text}{why}")
    return out


def build_status(app) -> StatusView:
    """What the panel and the status bar show, gathered once a frame."""
    # the rate over the last second only: the viewer draws on change, so older gaps are idleness
    recent = [t for t in app.clock.frame_times if t > time.perf_counter() - FPS_WINDOW_S]
    fps = (len(recent) - 1) / (recent[-1] - recent[0]) if len(recent) > 2 and recent[-1] > recent[0] else None
    reloader = app.reloader
    if reloader.history and not reloader.errors:
        event = reloader.history[-1]
        reload_line = f"shaders reloaded: {', '.join(event.files)} ({event.seconds * 1e3:.1f} ms)"
    else:
        reload_line = f"watching {len(reloader.watcher.paths)} shader files for edits"
    job = app.errors.job
    programs, object_programs = _variants(app)
    return StatusView(
        view_size=app.area.view_size,
        gpu_ms=app.clock.gpu_ms,
        frame_ms=app.clock.cpu_ms,
        fps=fps,
        continuous=app.options.continuous,
        programs=programs,
        object_programs=object_programs,
        shader_errors=_shader_errors(app),
        reload_line=reload_line,
        messages=list(app.messages),
        last_screenshot=app.screenshots.last[0] if app.screenshots.last else None,
        scene_name=scene_label(app.document.path or app.document.placeholder, app.scene),
        renderer=renderer_label(app.ctx, app.renderer.policy),
        loading=app.loader.job.path if app.loader.job is not None else None,
        loading_stage=app.loader.job.stage if app.loader.job is not None else "",
        loading_fraction=app.loader.job.fraction if app.loader.job is not None else 0.0,
        simplified=app.view.drawn_simplified,
        shader_note=app.playground.refresh().short_note,
        custom_shader=app.playground.custom,
        error_progress=job.progress if job is not None and not job.done else None,
        error_stats=app.errors.stats() if app.errors.shows(app.signature) else None,
    )
