"""A Jupyter widget: ``viewer.notebook.Viewer(scene_or_mesh)``.

The view is a jupyter-rfb remote frame buffer drawn headless (EGL) by the same renderer as
``python -m viewer render``; drag to orbit about the target, wheel to zoom. Below it,
ipywidgets sliders for the objects' shininess and k_s, the specular model and each light's
intensity. Needs the ``notebook`` extra (jupyter-rfb, ipywidgets).

    from viewer.notebook import Viewer
    v = Viewer("assets/scenes/default.toml")
    v                     # shows the widget
    v.image()             # the current (H, W, 4) float32 frame, as viewer.render gives it
"""

from __future__ import annotations

import numpy as np

from .scene import Camera, Scene
from .transforms import orbit as orbit_by

# Radians of orbit per pixel dragged; zoom factor per wheel step (jupyter-rfb's dy ~ 100 a notch).
ORBIT_PER_PIXEL = 0.01
ZOOM_PER_WHEEL_UNIT = 1.001
# The eye stays this far (radians) from the up axis, so the view never flips over the pole.
POLE_MARGIN = 0.05
SHININESS_MAX_EXPONENT = 4  # the shininess slider runs from 10^0 to 10^4


def scene_of(x, size=None) -> Scene:
    """A Scene from anything ``viewer.render`` and ``viewer.show`` take (viewer/inputs.py, the
    one mesh -> scene path: the file's materials, a trimesh.Scene, the framing camera and the
    default light rig); a Scene given is copied, so the widget's edits stay its own. ``size``
    frames a bare mesh for the widget's aspect."""
    from .inputs import as_scene

    if isinstance(x, Scene):
        return as_scene(x.copy())
    return as_scene(x, size=size)


def orbit(camera: Camera, dx: float, dy: float) -> Camera:
    """Drag by (dx, dy) pixels: turn about the up axis (dx) and about the camera's right axis
    (dy), as the window's mouse camera does, keeping the eye off the up axis by POLE_MARGIN."""
    return orbit_by(camera, -dx * ORBIT_PER_PIXEL, dy * ORBIT_PER_PIXEL, POLE_MARGIN)


def zoom(camera: Camera, wheel: float) -> Camera:
    """Wheel by ``wheel`` units: the eye moves along the view ray, the target stays."""
    from dataclasses import replace

    factor = ZOOM_PER_WHEEL_UNIT**wheel
    offset = np.subtract(camera.eye, camera.target) * factor
    return replace(camera, eye=tuple(float(v) for v in np.add(camera.target, offset)))


class Viewer:
    """The widget: a remote frame buffer view of the scene and its sliders (see the module)."""

    def __init__(self, scene_or_mesh, size: tuple[int, int] = (480, 360)):
        import ipywidgets as widgets

        from .renderer import HeadlessRenderer

        self.size = tuple(size)
        self.scene = scene_of(scene_or_mesh, self.size)
        self._renderer = HeadlessRenderer()
        self._drag = None
        self.canvas = _canvas_class()(self)
        self.canvas.css_width, self.canvas.css_height = f"{self.size[0]}px", f"{self.size[1]}px"
        material = self.scene.drawables()[0][2]  # as drawn: the file's own material, for a mesh with one
        self.shininess = widgets.FloatLogSlider(
            value=material.shininess, base=10, min=0, max=SHININESS_MAX_EXPONENT, step=0.01, description="shininess"
        )
        self.ks = widgets.FloatSlider(value=float(max(material.ks)), min=0.0, max=1.0, step=0.01, description="k_s")
        self.specular = widgets.ToggleButtons(
            options=["phong", "blinn"], value=self.scene.render.specular, description="specular"
        )
        self.intensities = [
            widgets.FloatSlider(value=light.intensity, min=0.0, max=4.0, step=0.05, description=f"light {i + 1}")
            for i, light in enumerate(self.scene.lights)
        ]
        for control in [self.shininess, self.ks, self.specular, *self.intensities]:
            control.observe(self._changed, names="value")
        self.widget = widgets.VBox(
            [
                self.canvas,
                widgets.HBox([widgets.VBox([self.shininess, self.ks, self.specular]), widgets.VBox(self.intensities)]),
            ]
        )

    def _repr_mimebundle_(self, **kwargs):
        return self.widget._repr_mimebundle_(**kwargs)

    def _changed(self, _change=None) -> None:
        """Copy the sliders into the scene (every object gets the shininess and a grey k_s; over
        a mesh file's own materials, as [objects.material] overrides)."""
        for obj in self.scene.objects:
            obj.set_material_field("shininess", float(self.shininess.value))
            obj.set_material_field("ks", (float(self.ks.value),) * 3)
        self.scene.render.specular = self.specular.value
        for light, slider in zip(self.scene.lights, self.intensities):
            light.intensity = float(slider.value)
        self.canvas.request_draw()

    def image(self) -> np.ndarray:
        """The current frame: (H, W, 4) float32 linear L_e and coverage, as viewer.render gives it."""
        with self._renderer.ctx:  # its own EGL context, current only while it draws
            return self._renderer.render(self.scene, size=self.size)

    def frame(self) -> np.ndarray:
        """The current frame as the widget shows it: (H, W, 3) uint8 sRGB of clamp(L_e, 0, 1)."""
        from .tonemap import display_pixels

        return display_pixels(self.image()[..., :3])

    def handle_event(self, event: dict) -> None:
        """jupyter-rfb events: resize, drag to orbit, wheel to zoom."""
        kind = event.get("type", event.get("event_type"))  # jupyter-rfb's new and old event names
        if kind == "resize":
            self.size = (max(1, int(event["width"])), max(1, int(event["height"])))
        elif kind == "pointer_down":
            self._drag = (event["x"], event["y"])
            return
        elif kind == "pointer_up":
            self._drag = None
            return
        elif kind == "pointer_move" and self._drag is not None:
            x, y = event["x"], event["y"]
            self.scene.camera = orbit(self.scene.camera, x - self._drag[0], y - self._drag[1])
            self._drag = (x, y)
        elif kind == "wheel":
            self.scene.camera = zoom(self.scene.camera, float(event.get("dy", 0.0)))
        else:
            return
        self.canvas.request_draw()

    def close(self) -> None:
        self.widget.close()
        self._renderer.ctx.__enter__()  # current for the release, which ends it
        self._renderer.release()


def _canvas_class():
    """The RemoteFrameBuffer subclass (imported only when a Viewer is made)."""
    from jupyter_rfb import RemoteFrameBuffer

    class ViewerCanvas(RemoteFrameBuffer):
        def __init__(self, owner: Viewer):
            super().__init__()
            self._owner = owner

        def get_frame(self):
            return self._owner.frame()

        def handle_event(self, event):
            self._owner.handle_event(event)

    return ViewerCanvas
