"""Drawing the 3D view: the scene (both halves in split view) into a float32 target with
:class:`~viewer.renderer.Renderer`, exactly as the headless renderer draws, so a
screenshot of the window is the headless render bit for bit. A broken shader falls back
to the uber shader's last good program (:meth:`ShaderReloader.resolve`). While the camera
moves, big meshes are drawn as their stand-ins (:mod:`viewer.mesh.standins`).
"""

from __future__ import annotations

from ...errors import ShaderError
from ...features import derive_features
from ...mesh.standins import StandInGate, StandIns
from .pieces import ViewTarget

MAX_VIEW_BYTES = 1 << 30  # the window target (plus MSAA) stays under 1 GiB: fewer samples if needed


def halves(scene, options, width: int) -> list[tuple[str, int, int]]:
    """(specular model, first column, columns) of each part of the view."""
    if options.split:
        left = int(round(options.divider * width))
        return [("phong", 0, left), ("blinn", left, width - left)]
    return [(scene.render.specular, 0, width)]


class ViewDrawer:
    """A part of :class:`~viewer.app.app.App` (``app.view``): the window's view target, what the
    last draw used (its programs, its stand-ins, its camera) and the stand-ins of big meshes.
    Given the GL context, the renderer and the shader reloader (the programs to draw with)."""

    def __init__(self, ctx, renderer, reloader):
        self.ctx, self.renderer, self.reloader = ctx, renderer, reloader
        self.stand_ins, self.stand_in_gate = StandIns(renderer.policy), StandInGate(renderer.policy)
        self.drawn_simplified: str | None = None  # the stand-ins the last window draw showed, if any
        self.drawn_camera = None  # the camera of the last window draw
        self.max_samples = int(ctx.info.get("GL_MAX_SAMPLES", 1))
        self.target: ViewTarget | None = None
        self.renders = 0  # how often the window's view was drawn
        self.drawn_features = []  # features of the last draw
        self.drawn_generation = -1  # reloader generation of the last draw
        self.drawn_fallbacks: list = []  # (variant, ShaderError) the last draw drew with the frame's program

    def samples_for(self, scene, size) -> int:
        samples = max(1, min(scene.render.samples, self.max_samples))
        while samples > 1 and size[0] * size[1] * 16 * (samples + 1) > MAX_VIEW_BYTES:
            samples //= 2
        return samples

    def draw(self, target: ViewTarget, scene, camera, options, report, record: bool = True) -> None:
        """Draw the scene into ``target`` as :class:`~viewer.app.view_camera.ViewCamera` ``camera``
        shows it (at its size); ``report(text, level)`` hears why a part could not draw."""
        size = tuple(camera.size)
        if tuple(target.size) != size:
            raise ValueError(f"a {size[0]}x{size[1]} view camera drawn into a {target.size[0]}x{target.size[1]} target")
        target.begin(scene.render.background)
        width, height = size
        parts = halves(scene, options, width) if scene.objects else []  # a placeholder: its background
        requested, drawn, fell_back = [], [], []
        for specular, x, w in parts:
            if w <= 0:
                continue
            want = derive_features(scene, specular=specular, uber=options.uber, term=options.term)
            requested.append(want)
            use = self.reloader.resolve(want, derive_features(scene, specular=specular, uber=True, term=options.term))
            if use is None:
                continue  # nothing compiles: the panel shows why
            drawn.append(use)
            if len(parts) > 1:
                self.ctx.scissor = (x, 0, w, height)
            try:
                self.renderer.draw(scene, size, use, camera, flip_y=True)
                if use == want:  # each object's own variant (viewer/renderer/variants.py): reloaded too
                    requested += [f for f in self.renderer.variants.in_use() if f != want]
                    fell_back += self.renderer.variants.fell_back  # drawn with ``use``'s program instead
            except (ShaderError, ValueError, KeyError) as exc:
                report(f"cannot draw with this program: {exc}", "error")
            except Exception as exc:  # moderngl.Error (e.g. a shader with no inputs left)
                report(f"cannot draw with this program: {type(exc).__name__}: {exc}", "error")
            finally:
                self.ctx.scissor = None
        target.finish()
        if record:
            self.reloader.set_in_use(requested)
            self.drawn_features = drawn
            self.drawn_fallbacks = fell_back

    def stale(self, size) -> bool:
        """The window's view must be drawn again whatever changed: no target yet, or another
        size, or the last draw showed stand-ins (the exact meshes follow once still)."""
        return self.target is None or self.target.size != tuple(size) or self.drawn_simplified is not None

    def forget(self, keep) -> None:
        """A new scene: the stand-ins of meshes not in ``keep`` go."""
        self.stand_ins.forget(keep=keep)
        self.stand_in_gate.forget()

    def render_window_view(self, scene, camera, options, timer, report, exact=False, dragging=False) -> None:
        """Draw the window's view into its own target (made or remade for the camera's size);
        while the camera moves (``dragging``, or a camera other than the last draw's) big
        meshes are drawn as their stand-ins, unless ``exact``."""
        moving = not exact and (dragging or camera != self.drawn_camera)
        scene, self.drawn_simplified = self.stand_in_gate.scene_to_draw(
            scene, moving, self.stand_ins, timer, tuple(camera.size)
        )
        self.drawn_camera = camera
        size = tuple(camera.size)
        samples = self.samples_for(scene, size)
        if self.target is None or self.target.size != size or self.target.samples != samples:
            self.release()
            self.target = ViewTarget(self.ctx, size, samples)
        with timer:
            self.draw(self.target, scene, camera, options, report)
        self.renders += 1
        self.drawn_generation = self.reloader.generation

    def window_image(self, scene, camera, options, timer, report):
        """The window's view as ``camera`` shows it, with the exact meshes (drawn again if the
        last draw showed stand-ins, or another size): (H, W, 4) float32, row 0 = top."""
        if self.target is None or self.target.size != tuple(camera.size) or self.drawn_simplified:
            self.render_window_view(scene, camera, options, timer, report, exact=True)
        return self.target.read()

    def render_image(self, scene, camera, options, report):
        """The view of ``camera`` rendered off screen at its size: (H, W, 4) float32, row 0 = top."""
        size = tuple(camera.size)
        target = ViewTarget(self.ctx, size, self.samples_for(scene, size))
        try:
            self.draw(target, scene, camera, options, report, record=False)
            return target.read()
        finally:
            target.release()

    def release(self) -> None:
        if self.target is not None:
            self.target.release()
            self.target = None
