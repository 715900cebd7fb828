"""What the viewer shows, as plain data (no GL, no imgui): the view options, the
:class:`Control` type, the checks a control's setter makes (the rules of viewer/rules.py,
the control named in the message) and the render signature (what of a scene changes its
picture).

Every panel widget is a :class:`Control`: a getter and a validating setter on the live
:class:`~viewer.scene.Scene`; the table of them for a scene is
:mod:`viewer.app.control_table`. The panel draws them; the tests set them the same way and
check the frame against the reference.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from .. import rules
from ..scene import (
    Scene,
)
from ..surface import Material


@dataclass
class ViewOptions:
    split: bool = False  # Phong on the left, Blinn on the right
    divider: float = 0.5  # share of the width on the Phong side
    vectors: bool = False  # vector overlay: a click picks a surface point
    error_view: bool = False  # heat map of |GPU - reference|
    error_scale: int = 2  # the reference renders at 1/error_scale of the view size
    uber: bool = False  # draw with the all-features uber shader
    markers: bool = True  # light markers in the scene
    help: bool = False
    panel: bool = True
    continuous: bool = False  # redraw every frame (for FPS); else only on change
    screenshot_at_window_size: bool = True
    screenshot_size: tuple[int, int] = (1920, 1080)
    screenshot_dir: str = "."
    monochrome: set = field(default_factory=set)  # control keys edited as one grey value
    orbit_speed: float = 1.0  # times camera.ORBIT_RADIANS_PER_PIXEL
    panel_share: float | None = None  # the panel's share of the window's width, once the user dragged its edge
    term: str = "all"  # term view: all | ambient | diffuse | specular | light:N
    exposure: float = 0.0  # display and screenshot PNGs: stops (viewer/tonemap.py)
    tonemap: str = "clamp"  # clamp | reinhard | aces
    plots: bool = False  # the Plots section starts open


@dataclass
class Control:
    key: str  # stable id, e.g. "objects[0].material.kd"
    label: str
    kind: str  # "choice" | "bool" | "color" | "float" | "vec3"
    get: Callable[[], Any]
    set: Callable[[Any], None]
    group: str = ""
    options: tuple = ()  # choice: the values; labels in option_labels
    option_labels: tuple = ()
    minimum: float = 0.0
    maximum: float = 0.0  # 0 = unbounded
    logarithmic: bool = False
    speed: float = 0.01
    section: str = ""  # a heading the panel draws before the first control of a section


# Fields that never change the picture (every other dataclass field does, new ones included).
SIGNATURE_IGNORES = {("Scene", "path")}


# The modules whose dataclasses make up a scene (Material and Part live in viewer/surface.py).
SCENE_MODULES = (Scene.__module__, Material.__module__)


def _signature_of(value):
    if dataclasses.is_dataclass(value) and type(value).__module__ in SCENE_MODULES:
        name = type(value).__name__
        return (name,) + tuple(
            _signature_of(getattr(value, f.name))
            for f in dataclasses.fields(value)
            if (name, f.name) not in SIGNATURE_IGNORES
        )
    if isinstance(value, (list, tuple)):
        return tuple(_signature_of(v) for v in value)
    if isinstance(value, dict):  # an object's part_materials, the scene's [uniforms]
        return tuple(sorted((k, _signature_of(v)) for k, v in value.items()))
    if isinstance(value, (str, int, float, bool, type(None))):
        return value
    return ("id", id(value))  # a mesh: read-only once loaded, so its identity says it all


def scene_signature(scene: Scene) -> tuple:
    """Everything about ``scene`` that changes its picture, as a hashable tuple: every field
    of the scene's dataclasses, walked recursively (meshes by identity), but SIGNATURE_IGNORES."""
    return _signature_of(scene)


# --- validation: viewer/rules.py's rules, the control's label in front of the message -----


def ruled(rule, what: str, *args):
    """A converter that applies ``rule`` and says which control refused what."""

    def convert(value):
        try:
            return rule(value, *args)
        except rules.RuleError as exc:
            raise ValueError(f"{what}: {exc}") from None

    return convert


def clamped(rule, what: str, low: float, high: float = math.inf):
    """``rule`` after clamping into [low, high]: a drag past a limit stops at it (a typed
    NaN or a non-number is still refused by the rule)."""
    check = ruled(rule, what)

    def convert(value):
        if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
            value = min(max(float(value), low), high)
        return check(value)

    return convert


def coefficients(value, model: str, what: str) -> tuple[float, float, float]:
    return ruled(rules.coefficients, what, model)(value)


def setter(obj, attribute: str, convert: Callable[[Any], Any]):
    def set_value(value):
        setattr(obj, attribute, convert(value))

    return set_value
