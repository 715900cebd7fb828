"""Warming shader variants beside hot reload: compile the variants one click away and
draw each once off screen while the user is idle, so switching to one does not wait.

Two kinds are one click away: the scene's (the other specular model, the other shading
mode, the uber shader: :func:`likely_variants`) and an object's (:func:`object_neighbours`):
its k_s or k_a crossing zero turns its specular lobe or its ambient term on or off, and
an edit of a field a map multiplies drops that map, each a program of its own when objects
are drawn with their own variants (and the scene's union when they are not).

Warming blocks the loop for the driver's first-draw compile (a fraction of a second on
llvmpipe: ``bench --study reload``, docs/viewer.md), so
it waits for a still user and for a pause in shader edits.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass, replace

from ...features import derive_features
from ...surface import part_keys
from ..control_table import object_controls
from .pieces import ViewTarget

PREWARM_AFTER_INPUT_S = 1.0
PREWARM_AFTER_RELOAD_S = 5.0
# The object edits warmed for one state of the scene, the edited object's first: each new
# variant is ~0.1-0.3 s of llvmpipe's compile and first draw while idle (docs/speed.md). A
# flip touches two bits of one object's variant (lobe, ambient), so the edited object has at
# most 2 neighbours plus one per map it has; 8 covers it and the next objects of a small
# scene, and a scene of many objects does not queue one warm-up per object.
MAX_OBJECT_EDITS = 8
LOBE_ON = 0.1  # k_s or k_a given to a zero one: any positive value compiles the same variant


def likely_variants(scene, uber: bool, term: str | None = None):
    """The variants one click away: the other specular model, the other shading mode, the
    uber shader. Switching to one of them from the panel should not wait for a compile."""
    r = scene.render
    other_specular = "phong" if r.specular == "blinn" else "blinn"
    other_shading = "vertex" if r.shading == "fragment" else "fragment"
    return [
        derive_features(scene, specular=other_specular, uber=uber, term=term),
        derive_features(scene, shading=other_shading, uber=uber, term=term),
        derive_features(scene, uber=True, term=term),
    ]


@dataclass(frozen=True)
class ObjectEdit:
    """One panel edit of object ``index``'s material: control ``key`` set to ``value``."""

    index: int
    key: str
    value: tuple

    def apply(self, scene):
        """(the scene with the edit made as the panel makes it, the edited object alone in it):
        shallow copies of ``scene`` around a copy of the object (meshes and maps shared)."""
        obj = _copy_object(scene.objects[self.index])
        control = next(c for c in object_controls(self.index, obj) if c.key == self.key)
        control.set(self.value)
        edited, alone = copy.copy(scene), copy.copy(scene)
        edited.objects = [obj if k == self.index else o for k, o in enumerate(scene.objects)]
        alone.objects = [obj]
        return edited, alone


def _copy_object(obj):
    """A deep copy of scene object ``obj`` that shares its (read-only) meshes and maps."""
    memo = {id(obj.geometry): obj.geometry}
    for part in obj.parts:
        memo[id(part.geometry)] = part.geometry
    for material in [obj.material] + [p.material for p in obj.parts]:
        memo.update({id(t): t for t in material.maps().values()})
    return copy.deepcopy(obj, memo)


def object_neighbours(scene, index: int) -> list[ObjectEdit]:
    """The edits of object ``index`` that change what its program compiles: k_s and k_a of each
    of its materials crossing zero (lobe and ambient on or off), and an edit of k_d or shininess
    where a map (k_d: or vertex colours) multiplies it, which replaces the map (the value drawn is kept)."""
    obj = scene.objects[index]
    edits = []
    for control in object_controls(index, obj):
        name, value = control.key.rpartition(".")[2], control.get()
        if name in ("ks", "ka"):
            edits.append(ObjectEdit(index, control.key, (0.0,) * 3 if max(value) > 0.0 else (LOBE_ON,) * 3))
        elif name in ("kd", "shininess") and any(_multiplied(m, name) for m in _edited_materials(obj, control.key)):
            edits.append(ObjectEdit(index, control.key, value))
    return edits


def _multiplied(material, name: str) -> bool:
    return name in material.maps() or (name == "kd" and material.vertex_colors)


def _edited_materials(obj, key: str) -> list:
    """The materials drawn that control ``key`` edits: one part's, or the whole object's."""
    materials = [m for _, m in obj.drawables()]
    if ".parts." not in key:
        return materials
    part = key.split(".parts.", 1)[1].rpartition(".")[0]
    return [m for k, m in zip(part_keys(obj.parts), materials) if k == part]


class Prewarmer:
    """Warms, one variant a step while the user is idle, the scene's likely variants and the
    neighbours of the objects most recently edited (then picked, then the rest in order).

    ``objects``: warm objects' neighbours at all (a switch, so a test can show the stall
    it prevents)."""

    def __init__(self, ctx, renderer, reloader):
        self.ctx, self.renderer, self.reloader = ctx, renderer, reloader
        self.objects = True
        self._target: ViewTarget | None = None
        self._warmed: dict = {}  # defines -> (features, program) drawn once off screen
        self._materials: list = []  # each object's materials at the last step: what an edit changed
        self._recent: list[int] = []  # object indices, most recently edited first
        self._done_for = None  # the state whose warm-ups are all done: nothing to do until it changes
        self.warm_ups = 0  # variants drawn off screen so far

    def may_run(self, last_input: float) -> bool:
        now = time.perf_counter()
        history = self.reloader.history
        last_reload = history[-1].at if history else 0.0
        return now - last_input > PREWARM_AFTER_INPUT_S and now - last_reload > PREWARM_AFTER_RELOAD_S

    def note_edits(self, scene) -> None:
        """Move the objects whose materials changed since the last call to the front of the focus."""
        materials = [tuple(m for _, m in obj.drawables()) for obj in scene.objects]
        if len(materials) != len(self._materials):
            self._recent = []
        else:
            edited = [i for i, (a, b) in enumerate(zip(materials, self._materials)) if a != b]
            self._recent = edited + [i for i in self._recent if i not in edited]
        self._materials = [tuple(_copied(m) for m in ms) for ms in materials]

    def focus(self, scene, picked: int | None = None) -> list[int]:
        """Objects in the order their neighbours are warmed: edited (latest first), picked, the rest."""
        order = [i for i in self._recent if i < len(scene.objects)]
        if picked is not None and picked < len(scene.objects) and picked not in order:
            order.append(picked)
        return order + [i for i in range(len(scene.objects)) if i not in order]

    def candidates(self, scene, options, picked: int | None = None):
        """(scene to draw, features) of every warm-up, in order: the scene's likely variants, then
        the object edits (MAX_OBJECT_EDITS at most), each drawing the edited object alone."""
        term = options.term
        specular = ("phong", "blinn") if options.split else (None,)
        for features in likely_variants(scene, options.uber, term):
            yield scene, features
        if not self.objects:
            return
        edits = [e for i in self.focus(scene, picked) for e in object_neighbours(scene, i)][:MAX_OBJECT_EDITS]
        for edit in edits:
            try:
                edited, alone = edit.apply(scene)
            except ValueError:
                continue
            for model in specular:
                yield alone, derive_features(edited, specular=model, uber=options.uber, term=term)

    def step(self, scene, camera, options, samples: int, picked: int | None = None, state=None) -> bool:
        """Compile one likely next variant and draw it once into a 1x1 target of the view's
        formats, so the driver's own first-draw work (llvmpipe JIT-compiles a program at its
        first draw) is done before the user asks for it. True if it did work. ``state``: a key
        of what the view shows (the app's render signature); an unchanged one with every
        warm-up done returns at once."""
        if self.reloader.errors:
            return False
        state = None if state is None else (state, picked, self.objects)
        if state is not None and state == self._done_for:
            return False  # nothing edited since (the state holds the materials): nothing new to warm
        self.note_edits(scene)
        cache = self.renderer.programs
        # forget warm-ups of programs since replaced (hot reload) or released
        self._warmed = {k: (f, p) for k, (f, p) in self._warmed.items() if cache.cached(f) is p}
        warm_ups = [(d, f, self.programs_drawn(d, f)) for d, f in self.candidates(scene, options, picked)]
        # the cache keeps them while they are one click away, the likeliest first, in half its room
        pinned = list(dict.fromkeys(f for _, _, used in warm_ups for f in used))
        cache.pin("prewarm", pinned[: max(1, cache.capacity // 2)])
        for drawn, features, used in warm_ups:
            used = [f for f in used if _key(f) not in self._warmed]
            if not used:
                continue
            if self._target is None or self._target.samples != samples:
                self.release()
                self._target = ViewTarget(self.ctx, (1, 1), samples)
            self._target.begin(drawn.render.background)
            try:
                cache.get(features)  # compiled, not drawn, if no object draws with it (as the view does)
                self.renderer.draw(drawn, (1, 1), features, camera, flip_y=True)
            except Exception:  # a variant that cannot draw is simply not warmed (nor tried again)
                pass
            self._target.finish()
            for f in used:
                self._warmed[_key(f)] = (f, cache.cached(f))
            self.warm_ups += 1
            return True
        self._done_for = state
        return False

    def programs_drawn(self, scene, features) -> list:
        """The distinct feature sets whose programs a frame of ``scene`` with frame ``features``
        needs: the frame's own (the view compiles it to check the shaders and to fall back to)
        and each object's variant (viewer/renderer/variants.py; the frame's under "scene")."""
        return list(dict.fromkeys([features, *self.renderer.variants.features_for(scene, features)]))

    def release(self) -> None:
        if self._target is not None:
            self._target.release()
            self._target = None


def _key(features) -> tuple:
    return tuple(features.defines().items())


def _copied(material):
    """A snapshot of ``material`` (the panel edits materials in place)."""
    return replace(material)
