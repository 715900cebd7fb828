"""The effects a scene actually uses, and the shader defines that compile exactly those.

Both renderers take a :class:`Features`: the GPU as preprocessor defines
(injected after ``#version``), the NumPy reference as plain flags, so neither
computes an effect the scene does not call for.

A feature set has a frame part (:data:`FRAME_FIELDS`: the lights, attenuation, the eye,
the shading model, the term view, the approximations, uber) and an object part
(:data:`OBJECT_FIELDS`: the specular lobe, ambient, maps, vertex colours), which one
drawable's material decides (:class:`ObjectPart`). Under ``specialise="object"`` each
drawable is drawn with the frame's features narrowed to its own part
(:func:`drawable_features`); under ``"scene"`` with their union (:func:`derive_features`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from functools import lru_cache

from .errors import ViewerError
from .io.textures import MAP_NAMES
from .scene import MAX_LIGHTS, Scene

SPECULAR_CODES = {"none": 0, "phong": 1, "blinn": 2}
# Term views: one term of L_o drawn alone (TERM_VIEW in shaders/lighting.glsl, whose TERM_* codes
# are these names' places; test_terms keeps the GLSL, the reference's twins and this in step).
# "all" is the full image and adds no define, so the default shaders stay exactly as they were.
TERM_NAMES = ("all", "ambient", "diffuse", "specular", "light")
TERM_CODES = {name: code for code, name in enumerate(TERM_NAMES)}
TERM_CHOICES = "|".join(TERM_NAMES[1:-1] + ("light:N",))  # what --term takes besides "all"
# What each drawable is compiled for: its own effects ("object") or the scene's union ("scene").
SPECIALISE_MODES = ("object", "scene")
DEFAULT_SPECIALISE = "object"


@dataclass(frozen=True)
class Features:
    point_lights: int = 1
    directional_lights: int = 0
    light_attenuation: bool = False
    attenuation_models: tuple[str, ...] = ()  # models among enabled point lights, sorted
    eye_attenuation: bool = False
    specular: str = "blinn"  # "none" (no material shiny) | "phong" | "blinn"
    shading: str = "fragment"  # "fragment" | "vertex" (Gouraud)
    ambient: bool = True
    renormalize_normal: bool = True
    maps: tuple[str, ...] = ()  # material maps some part uses: of "kd", "ks", "shininess" (textures.MAP_NAMES)
    vertex_colors: bool = False  # some part's k_d is times its vertex colours
    # Cheaper approximations, compiled in only when asked for (`python -m viewer bench` measures them):
    precision: str = "float32"  # "float32" | "half": lighting inputs rounded to binary16 (mediump-like)
    specular_power: str = "pow"  # "pow" | "schlick": c/(s - s c + c) instead of pow(c, s)
    uber: bool = False  # every effect compiled in, uniforms switch them
    # Term view (TERM_CODES): "light" draws one light, the term_*_light-th point or directional one.
    term: str = "all"
    term_point_light: int = -1
    term_directional_light: int = -1

    def defines(self) -> dict[str, str]:
        """Preprocessor defines, in a fixed order (part of the program cache key)."""
        return {**self._effect_defines(), **self._term_defines()}

    def _term_defines(self) -> dict[str, str]:
        if self.term == "all":
            return {}
        return {
            "TERM_VIEW": str(TERM_CODES[self.term]),
            "TERM_POINT_LIGHT": str(self.term_point_light),
            "TERM_DIRECTIONAL_LIGHT": str(self.term_directional_light),
        }

    def _effect_defines(self) -> dict[str, str]:
        if self.uber:
            return {
                "UBER_SHADER": "1",
                "NUM_POINT_LIGHTS": str(MAX_LIGHTS),
                "NUM_DIRECTIONAL_LIGHTS": str(MAX_LIGHTS),
                "SPECULAR_MODEL": "2",
                "LIGHT_ATTENUATION": "1",
                "EYE_ATTENUATION": "1",
                "AMBIENT": "1",
                "SHADING_GOURAUD": "0",
                "RENORMALIZE_NORMAL": "1",
                "PRECISION_HALF": "0",
                "SPECULAR_POW_SCHLICK": "0",
                **self._material_defines(),
            }
        return {
            "UBER_SHADER": "0",
            "NUM_POINT_LIGHTS": str(self.point_lights),
            "NUM_DIRECTIONAL_LIGHTS": str(self.directional_lights),
            "SPECULAR_MODEL": str(SPECULAR_CODES[self.specular]),
            "LIGHT_ATTENUATION": str(int(self.light_attenuation)),
            "EYE_ATTENUATION": str(int(self.eye_attenuation)),
            "AMBIENT": str(int(self.ambient)),
            "SHADING_GOURAUD": str(int(self.shading == "vertex")),
            "RENORMALIZE_NORMAL": str(int(self.renormalize_normal)),
            "PRECISION_HALF": str(int(self.precision == "half")),
            "SPECULAR_POW_SCHLICK": str(int(self.specular_power == "schlick")),
            **self._material_defines(),
        }

    def _material_defines(self) -> dict[str, str]:
        # The material's inputs follow the scene in the uber shader too: they are data, not switches.
        return {
            "KD_MAP": str(int("kd" in self.maps)),
            "KS_MAP": str(int("ks" in self.maps)),
            "SHININESS_MAP": str(int("shininess" in self.maps)),
            "VERTEX_COLOR": str(int(self.vertex_colors)),
        }

    @property
    def material_inputs(self) -> bool:
        """Whether the shader reads texture coordinates or vertex colours (material.glsl)."""
        return bool(self.maps) or self.vertex_colors

    def describe(self) -> str:
        """Human-readable feature set (``python -m viewer shaders SCENE --features``)."""
        rows = asdict(self)
        rows["attenuation_models"] = ", ".join(self.attenuation_models) or "-"
        point, directional = rows.pop("term_point_light"), rows.pop("term_directional_light")
        if self.term == "light":
            rows["term"] = f"light (point light {point})" if point >= 0 else f"light (directional light {directional})"
        width = max(map(len, rows))
        return "\n".join(f"{k.ljust(width)}  {v}" for k, v in rows.items())

    def with_(self, **changes) -> Features:
        return replace(self, **changes)

    def object_part(self) -> ObjectPart:
        """The effects of :data:`OBJECT_FIELDS` this feature set compiles in."""
        return ObjectPart(self.specular != "none", self.ambient, self.maps, self.vertex_colors)

    def frame_part(self) -> dict:
        """The fields of :data:`FRAME_FIELDS`, name -> value."""
        return {name: getattr(self, name) for name in FRAME_FIELDS}


# The fields an object's (or a file part's) material decides; every other field is the frame's.
OBJECT_FIELDS = ("specular", "ambient", "maps", "vertex_colors")
FRAME_FIELDS = tuple(f.name for f in fields(Features) if f.name not in OBJECT_FIELDS)


@dataclass(frozen=True)
class ObjectPart:
    """What one drawable's material calls for: the specular lobe (k_s > 0), ambient (k_a > 0),
    its maps (of MAP_NAMES, in that order) and vertex colours. Frame features narrowed to it
    (:func:`specialise_features`) draw the same pixels: a dropped effect multiplied by zero."""

    specular: bool = True
    ambient: bool = True
    maps: tuple[str, ...] = ()
    vertex_colors: bool = False

    @staticmethod
    def of(material) -> ObjectPart:
        """The part ``material`` (a :class:`~viewer.surface.Material`) calls for (one per kind,
        shared: a frame asks this of every drawable)."""
        key = (
            max(material.ks) > 0.0,
            max(material.ka) > 0.0,
            bool(material.vertex_colors),
            *(getattr(material, attr) is not None for attr in _MAP_ATTRIBUTES),
        )
        part = _PARTS.get(key)
        if part is None:
            maps = tuple(name for name, has in zip(MAP_NAMES, key[3:]) if has)
            part = _PARTS[key] = ObjectPart(key[0], key[1], maps, key[2])
        return part

    @staticmethod
    def union(parts) -> ObjectPart:
        """The effects any of ``parts`` calls for (no parts: none)."""
        parts = list(parts)
        used = {name for p in parts for name in p.maps}
        return ObjectPart(
            specular=any(p.specular for p in parts),
            ambient=any(p.ambient for p in parts),
            maps=tuple(name for name in MAP_NAMES if name in used),
            vertex_colors=any(p.vertex_colors for p in parts),
        )


_MAP_ATTRIBUTES = tuple(f"{name}_map" for name in MAP_NAMES)  # Material's fields of the maps
_PARTS: dict[tuple, ObjectPart] = {}  # ObjectPart.of's, by what it reads (at most 2^6)
_NARROWED: dict[Features, dict] = {}  # frame features -> {ObjectPart: narrowed features}


@lru_cache(maxsize=4096)
def specialise_features(features: Features, part: ObjectPart) -> Features:
    """``features`` (a frame's, e.g. the scene union) narrowed to ``part``: an effect stays
    compiled in where both have it. Without the lobe the k_s and shininess maps are not read.
    The uber shader is one program for every object: returned as it is."""
    if features.uber:
        return features
    specular = features.specular if part.specular else "none"
    maps = tuple(name for name in features.maps if name in part.maps and (specular != "none" or name == "kd"))
    return replace(
        features,
        specular=specular,
        ambient=features.ambient and part.ambient,
        maps=maps,
        vertex_colors=features.vertex_colors and part.vertex_colors,
    )


def check_specialise(mode: str) -> str:
    """``mode`` if it is one of SPECIALISE_MODES, else a one-line ViewerError."""
    if mode not in SPECIALISE_MODES:
        raise ViewerError(f"specialise {mode!r}: expected {' or '.join(SPECIALISE_MODES)}")
    return mode


def drawable_features(scene: Scene, features: Features | None = None, specialise: str = DEFAULT_SPECIALISE) -> list:
    """The Features each of ``scene.drawables()`` is drawn with: ``features`` (default: the
    scene's, :func:`derive_features`) narrowed to the drawable's material under "object",
    ``features`` itself for every drawable under "scene"."""
    features = features or derive_features(scene)
    drawables = scene.drawables()
    if check_specialise(specialise) == "scene":
        return [features] * len(drawables)
    narrowed = _NARROWED.get(features)
    if narrowed is None:
        if len(_NARROWED) > 1024:  # feature sets come and go with edits: keep memory bounded
            _NARROWED.clear()
        narrowed = _NARROWED[features] = {}
    out = []
    for _, _, material in drawables:
        part = ObjectPart.of(material)
        own = narrowed.get(part)
        if own is None:
            own = narrowed[part] = specialise_features(features, part)
        out.append(own)
    return out


def object_features(
    scene: Scene, index: int, features: Features | None = None, specialise: str = DEFAULT_SPECIALISE
) -> Features:
    """Object ``index``'s feature set: ``features`` (default: the scene's) narrowed to the
    union of its parts' materials (one part: that drawable's features; see drawable_features)."""
    if not 0 <= index < len(scene.objects):
        raise ViewerError(f"object {index}: the scene has {len(scene.objects)} objects (0 to {len(scene.objects) - 1})")
    features = features or derive_features(scene)
    if check_specialise(specialise) == "scene":
        return features
    part = ObjectPart.union(ObjectPart.of(m) for _, m in scene.objects[index].drawables())
    return specialise_features(features, part)


def derive_features(
    scene: Scene,
    specular: str | None = None,
    shading: str | None = None,
    uber: bool = False,
    renormalize_normal: bool = True,
    term: str | None = None,
) -> Features:
    """The feature set of ``scene`` (its render settings overridden by the arguments): the
    union of every drawable's effects, what ``specialise="scene"`` draws every object with.

    ``term``: draw one term of L_o alone (see :func:`term_fields`); None or "all" the full image.
    """
    lights = scene.active_lights
    point = [light for light in lights if light.type == "point"]
    directional = [light for light in lights if light.type == "directional"]
    models = sorted({light.attenuation.model for light in point} - {"none"})
    part = ObjectPart.union(ObjectPart.of(material) for _, _, material in scene.drawables())
    shiny = part.specular and bool(lights)
    ambient = max(scene.ambient) > 0.0 and part.ambient
    return Features(
        point_lights=len(point),
        directional_lights=len(directional),
        light_attenuation=bool(models),
        attenuation_models=tuple(models),
        eye_attenuation=scene.eye_attenuation.model != "none",
        specular=(specular or scene.render.specular) if shiny else "none",
        shading=shading or scene.render.shading,
        ambient=ambient,
        renormalize_normal=renormalize_normal,
        maps=part.maps,
        vertex_colors=part.vertex_colors,
        uber=uber,
        **term_fields(scene, term or "all"),
    )


def term_fields(scene: Scene, term: str) -> dict:
    """Features fields of a term view: ``ambient`` (k_a L_a), ``diffuse`` or ``specular``
    (summed over lights), ``light:N`` (the scene's N-th light, 1-based, diffuse + specular).
    Eye attenuation applies to each, so ambient + diffuse + specular = the full image.
    Raises ViewerError (one line) for an unknown term or a light the scene does not have."""
    name, _, number = term.partition(":")
    if name not in TERM_CODES or (name == "light") != bool(number):
        raise ViewerError(f"--term {term}: expected all|{TERM_CHOICES}")
    fields = {"term": name}
    if name != "light":
        return fields
    count = len(scene.lights)
    if not number.isdigit() or not 1 <= int(number) <= count:
        raise ViewerError(f"--term {term}: the scene has {count} light{'s' * (count != 1)} (light:1 to light:{count})")
    light = scene.lights[int(number) - 1]
    if not light.enabled:
        raise ViewerError(f"--term {term}: lights[{int(number) - 1}] is disabled (enabled = false)")
    same_type = [x for x in scene.active_lights if x.type == light.type]
    index = next(i for i, x in enumerate(same_type) if x is light)
    fields["term_point_light" if light.type == "point" else "term_directional_light"] = index
    return fields
