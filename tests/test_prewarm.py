"""What the viewer pre-warms for an object (viewer/app/gl/prewarm.py), without a window: the
edits one click away that change an object's variant, made on copies as the panel makes them,
the edited object's first, and no more than MAX_OBJECT_EDITS of them for one scene state.
tests/test_variant_prewarm_window.py shows in a real window that they remove the stall.
"""

from __future__ import annotations

import viewer
from viewer.app import controls as S
from viewer.app.gl.prewarm import LOBE_ON, MAX_OBJECT_EDITS, Prewarmer, object_neighbours
from viewer.bench.mixed_scenes import one_shiny_of
from viewer.features import ObjectPart, derive_features, drawable_features

from conftest import SCENES


def test_a_diffuse_object_s_neighbours_are_its_lobe_on_and_its_ambient_off():
    scene = viewer.load_scene(f"{SCENES}/diffuse_only.toml")
    edits = {e.key: e.value for e in object_neighbours(scene, 0)}
    assert edits == {"objects[0].material.ka": (0.0, 0.0, 0.0), "objects[0].material.ks": (LOBE_ON,) * 3}
    edited, alone = next(e for e in object_neighbours(scene, 0) if e.key.endswith(".ks")).apply(scene)
    assert max(scene.objects[0].material.ks) == 0.0  # the scene itself is not touched
    assert edited.objects[1] is scene.objects[1] and alone.objects == [edited.objects[0]]
    assert edited.objects[0].geometry is scene.objects[0].geometry  # meshes shared, not copied
    own = drawable_features(edited, derive_features(edited))[0]
    assert own.specular == scene.render.specular and own not in drawable_features(scene, derive_features(scene))


def test_an_edit_of_a_mapped_field_is_a_neighbour_and_drops_the_map():
    scene = viewer.load_scene(f"{SCENES}/textured_obj.toml")
    edits = {e.key: e for e in object_neighbours(scene, 0)}
    # bricks: k_d, k_s and shininess maps; plinth: none, so only its k_a and k_s flip
    assert set(edits) == {
        "objects[0].parts.bricks.ka",
        "objects[0].parts.bricks.kd",
        "objects[0].parts.bricks.ks",
        "objects[0].parts.bricks.shininess",
        "objects[0].parts.plinth.ka",
        "objects[0].parts.plinth.ks",
    }
    edited, _ = edits["objects[0].parts.bricks.kd"].apply(scene)
    bricks = edited.objects[0].drawables()[0][1]
    assert "kd" not in ObjectPart.of(bricks).maps and bricks.kd == scene.objects[0].drawables()[0][1].kd
    assert "kd" in ObjectPart.of(scene.objects[0].drawables()[0][1]).maps


def test_the_edited_object_is_warmed_first_and_the_edits_are_bounded():
    scene = one_shiny_of(16)
    count = len(scene.objects)
    assert 2 * count > MAX_OBJECT_EDITS
    prewarmer, options = Prewarmer(None, None, None), S.ViewOptions()
    prewarmer.note_edits(scene)
    first = list(prewarmer.candidates(scene, options))
    assert len(first) == 3 + MAX_OBJECT_EDITS  # the scene's three, then the objects' (2 each), bounded
    last = count - 1
    scene.objects[last].material.kd = (0.1, 0.2, 0.3)  # an edit of the last object, as the panel makes it
    prewarmer.note_edits(scene)
    assert prewarmer.focus(scene)[0] == last
    edits = list(prewarmer.candidates(scene, options))[3:]
    assert len(edits[0][0].objects) == 1 and edits[0][0].objects[0].translate == scene.objects[last].translate
    assert prewarmer.focus(scene, picked=0)[:2] == [last, 0]  # then the picked one
    options.split = True  # both halves' models: each edit twice, the bound the same
    assert len(list(prewarmer.candidates(scene, options))) == 3 + 2 * MAX_OBJECT_EDITS
    prewarmer.objects = False
    assert len(list(prewarmer.candidates(scene, options))) == 3
