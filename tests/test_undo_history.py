"""Undo / redo of scene edits (viewer/app/document/history.py), GL-free."""

from __future__ import annotations

import os
from dataclasses import replace

import viewer
from viewer.app.document.history import History, same_edits
from viewer.scene import Light

from conftest import SCENES


def scene():
    return viewer.load_scene(os.path.join(SCENES, "default.toml"))


def test_each_recorded_change_is_one_step_and_undo_redo_walk_them():
    live = scene()
    history = History(live)
    assert not history.dirty and history.undo() is None and history.redo() is None
    assert not history.record(live)  # nothing changed: no step
    live.render.specular = "phong"
    assert history.record(live)
    live.objects[0].material.shininess = 10.0
    live.objects[0].material.shininess = 12.0  # many changes between records: one step
    assert history.record(live) and history.undo_steps == 2 and history.dirty
    back = history.undo()
    assert back.objects[0].material.shininess == 48.0 and back.render.specular == "phong"
    back = history.undo()
    assert back == scene() and not history.dirty  # back where the file is: clean again
    assert history.undo() is None
    forward = history.redo()
    assert forward.render.specular == "phong" and forward.objects[0].material.shininess == 48.0
    assert history.redo().objects[0].material.shininess == 12.0 and history.redo() is None


def test_a_new_edit_after_undo_drops_the_redo_steps():
    live = scene()
    history = History(live)
    live.ambient = (0.2, 0.2, 0.2)
    history.record(live)
    live = history.undo()
    live.lights.append(Light())
    assert history.record(live) and history.redo_steps == 0 and history.redo() is None


def test_snapshots_are_copies_the_live_scene_cannot_change():
    live = scene()
    history = History(live)
    live.lights[0].color = (0.1, 0.2, 0.3)
    history.record(live)
    live.lights[0].color = (0.9, 0.9, 0.9)  # edits the live scene only
    assert history.undo().lights[0].color == (1.0, 0.92, 0.8)
    assert history.redo().lights[0].color == (0.1, 0.2, 0.3)


def test_the_camera_is_not_an_edit():
    live = scene()
    history = History(live)
    live.camera = replace(live.camera, eye=(5.0, 5.0, 5.0))
    assert not history.record(live) and not history.dirty
    assert same_edits(live, scene()) and not same_edits(replace(live, ambient=(1.0, 1.0, 1.0)), scene())


def test_the_history_is_bounded():
    live = scene()
    history = History(live, limit=5)
    for k in range(12):
        live.objects[0].material.shininess = float(k + 1)
        history.record(live)
    assert history.undo_steps == 5
    for _ in range(5):
        last = history.undo()
    assert last.objects[0].material.shininess == 7.0 and history.undo() is None


def test_saving_moves_the_clean_point():
    live = scene()
    history = History(live)
    live.render.shading = "vertex"
    history.mark_saved(live)
    assert not history.dirty and history.undo_steps == 1
    history.undo()
    assert history.dirty  # the file holds the vertex-shaded scene
    history.redo()
    assert not history.dirty
    history.reset(scene())
    assert not history.dirty and history.undo_steps == 0
