"""Which program draws each part of a frame: its own variant, or the scene's.

Under ``specialise="object"`` (the default, :data:`viewer.features.DEFAULT_SPECIALISE`) every
drawable (an object, or a part of a file's materials) is drawn with the frame's features
narrowed to its material (:func:`viewer.features.drawable_features`): a diffuse plane's
fragments skip the specular lobe a shiny sphere beside it needs. Under ``"scene"`` every
drawable is drawn with the frame's features (the scene union). Only the lighting program
("mesh") is specialised per object; the flat floor, the G-buffer and the deferred lighting
pass (one full-screen pass for every object) are compiled for the frame's features.

A variant that fails to compile is drawn with the frame's program (the same pixels) and said
once: one warning line (stderr headless; the viewer's log) and, for the view's frames,
:attr:`VariantChooser.fell_back`, which the status bar shows as a shader error.
"""

from __future__ import annotations

import sys

from ..errors import ShaderError
from ..features import DEFAULT_SPECIALISE, Features, check_specialise, drawable_features

PER_OBJECT_PROGRAMS = ("mesh",)  # the programs compiled per drawable under "object"


class VariantChooser:
    """Picks each drawable's program from a :class:`~viewer.renderer.programs.ProgramCache`.

    A variant that does not compile (a broken edit in a --shader-dir) is drawn with the
    frame's program instead, which draws the same pixels; it is not tried again until the
    cache reads its files again (:attr:`ProgramCache.generation`). Each failure is said once
    a generation through ``warn`` (None: one line on stderr).
    """

    def __init__(self, programs, specialise: str = DEFAULT_SPECIALISE):
        self.programs = programs
        self.specialise = specialise
        self.drawn: list[Features] = []  # the features each drawable of the last frame was drawn with
        self.fell_back: list[tuple[Features, ShaderError]] = []  # the last frame's variants drawn with its program
        self.warn = None  # warn(message): a variant fell back (once a generation); None: stderr
        # (features, name) -> (the cache generation it failed in, its error)
        self._failed: dict[tuple, tuple[int, ShaderError]] = {}

    @property
    def specialise(self) -> str:
        return self._specialise

    @specialise.setter
    def specialise(self, mode: str) -> None:
        self._specialise = check_specialise(mode)

    def features_for(self, scene, features: Features, name: str = "mesh") -> list[Features]:
        """The Features each of ``scene.drawables()`` is drawn with by program ``name``."""
        mode = self._specialise if name in PER_OBJECT_PROGRAMS else "scene"
        return drawable_features(scene, features, mode)

    def programs_for(self, draw_features: list[Features], features: Features, name: str = "mesh") -> list:
        """The compiled program of each of ``draw_features`` (``features``: the frame's, whose
        program stands in for a variant that fails to compile)."""
        programs, by_features = [], {}
        self.fell_back = []
        for own in draw_features:
            program = by_features.get(own)
            if program is None:
                program = by_features[own] = self.program(own, features, name)
            programs.append(program)
        self.drawn = draw_features
        return programs

    def program(self, own: Features, features: Features, name: str = "mesh"):
        """The program of variant ``own``, else (it fails to compile) the frame's ``features``'."""
        cache = self.programs
        if own == features:
            return cache.get(features, name)
        key = (own, name)
        failed = self._failed.get(key)
        if failed is None or failed[0] != cache.generation:
            try:
                return cache.get(own, name)
            except ShaderError as exc:
                failed = self._failed[key] = (cache.generation, exc)
                self._say(fallback_message(own, name, exc))
        self.fell_back.append((own, failed[1]))
        return cache.get(features, name)

    def _say(self, message: str) -> None:
        if self.warn is not None:
            self.warn(message)
        else:
            print(message, file=sys.stderr)

    def in_use(self) -> list[Features]:
        """The distinct variants the last frame drew with (to keep through a hot reload)."""
        return list(dict.fromkeys(self.drawn))


def variant_label(features: Features) -> str:
    """What a program computes, in a few words: "ambient + diffuse + blinn lobe", "diffuse,
    no lobe (k_s = 0)", with its maps and vertex colours (the panel's line, the warnings)."""
    if features.uber:
        return "uber shader (every effect, switched by uniforms)"
    terms = (["ambient"] if features.ambient else []) + ["diffuse"]
    terms += [f"{name} map" for name in features.maps] + (["vertex colours"] if features.vertex_colors else [])
    text = " + ".join(terms)
    return text + (f" + {features.specular} lobe" if features.specular != "none" else ", no lobe (k_s = 0)")


def fallback_message(own: Features, name: str, exc: ShaderError) -> str:
    """The one line saying a variant did not compile and the frame's program drew it instead."""
    first = str(exc).splitlines()[0] if str(exc) else exc.stage
    more = len(str(exc).splitlines()) - 1
    extra = f" (+{more} more)" if more > 0 else ""
    return (
        f"warning: the {name} variant '{variant_label(own)}' does not compile, drawn with the scene's program: "
        f"{first}{extra}"
    )
