"""The panel's "Shader uniforms" section: a control per user uniform of the program drawn
(viewer/app/playground.py keeps their values; viewer/renderer/user_uniforms.py reflects them).

float: a slider where ``// range A B`` says (``// log``: in ratios), else a drag; int: a
drag of whole numbers; bool: a checkbox; vec2/3/4: drags, a colour picker where the name or
``// color`` says colour; mat: read-only. Built-ins show their live value.
"""

from __future__ import annotations

import numpy as np

from .hud import DIM

DRAG_SPEED = 0.01


def _typed(x) -> float:
    """imgui's float32 as the shortest decimal that is it: a slider left at 0.52 saves 0.52."""
    return float(str(np.float32(x)))


def section(panel) -> None:
    imgui, app = panel.imgui, panel.app
    playground = app.playground
    declared = playground.declared
    if not declared and not playground.notes and not app.scene.uniforms and not playground.own_folder:
        return
    if not imgui.collapsing_header("Shader uniforms", imgui.TreeNodeFlags_.default_open):
        return
    panel._track("header:uniforms")
    editor = panel.editor
    if imgui.button("Close the shader editor" if editor is not None and editor.open else "Edit the shaders here"):
        if editor is not None and editor.open:
            editor.open = False
        else:
            panel.open_editor()
    panel._track("button:editor")
    for note in playground.notes:
        imgui.push_style_color(imgui.Col_.text, DIM)
        imgui.text_wrapped(note)
        imgui.pop_style_color()
    for name, decl in declared.items():
        imgui.push_id(f"uniform:{name}")
        _control(panel, playground, decl)
        panel._track(f"uniforms.{name}")
        imgui.pop_id()
    for name in app.scene.uniforms:
        if name not in declared:
            imgui.text_colored(DIM, f"{name}: not in the shader (kept for the file)")
    if not declared:
        imgui.text_colored(DIM, "the shader declares no uniforms of its own")


def _control(panel, playground, decl) -> None:
    imgui = panel.imgui
    name = decl.name
    value = playground.value(name, panel.app.area.view_size)
    if decl.builtin:
        shown = value if not isinstance(value, (list, tuple)) else ", ".join(f"{x:.4g}" for x in value)
        imgui.text(f"{name} = {shown:.4g}" if isinstance(shown, float) else f"{name} = {shown}")
        imgui.same_line()
        imgui.text_colored(DIM, "(built-in)")
        return
    changed, new = False, value
    if decl.kind == "mat" or decl.array_length > 1:
        flat = value if isinstance(value, list) else [value]
        imgui.text(f"{name} ({decl.type}{'' if decl.array_length == 1 else f'[{decl.array_length}]'})")
        imgui.text_colored(DIM, "  " + ", ".join(f"{x:.3g}" for x in flat[:16]) + "  (read-only: set it in [uniforms])")
        return
    hints = decl.hints
    if decl.kind == "bool" and decl.components == 1:
        changed, new = imgui.checkbox(name, bool(value))
    elif decl.kind == "bool":
        items = [bool(x) for x in value]
        for i in range(len(items)):
            c, items[i] = imgui.checkbox(f"##{i}", items[i])
            changed |= c
            imgui.same_line()
        imgui.text(name)
        new = items
    elif decl.kind in ("int", "uint"):
        low = 0 if decl.kind == "uint" else (int(hints.range[0]) if hints.range else 0)
        high = int(hints.range[1]) if hints.range else 0
        if decl.components == 1:
            if hints.range:
                changed, new = imgui.slider_int(name, int(value), low, high)
            else:
                changed, new = imgui.drag_int(name, int(value), 0.1, low if decl.kind == "uint" else 0, 0)
        else:
            drag = {2: imgui.drag_int2, 3: imgui.drag_int3, 4: imgui.drag_int4}[decl.components]
            changed, items = drag(name, [int(x) for x in value], 0.1, low, high)
            new = [int(x) for x in items]
    elif decl.components == 1:
        if hints.range:
            flags = imgui.SliderFlags_.no_round_to_format
            if hints.log:
                flags |= imgui.SliderFlags_.logarithmic
            changed, new = imgui.slider_float(name, float(value), hints.range[0], hints.range[1], "%.3f", flags)
        else:
            flags = imgui.SliderFlags_.logarithmic if hints.log else 0
            changed, new = imgui.drag_float(name, float(value), DRAG_SPEED, 0.0, 0.0, "%.3f", flags)
        new = _typed(new)
    elif hints.color:
        flags = imgui.ColorEditFlags_.float | imgui.ColorEditFlags_.hdr
        edit = imgui.color_edit3 if decl.components == 3 else imgui.color_edit4
        changed, items = edit(name, [float(x) for x in value], flags)
        new = [_typed(x) for x in items]
    else:
        drag = {2: imgui.drag_float2, 3: imgui.drag_float3, 4: imgui.drag_float4}[decl.components]
        low, high = hints.range or (0.0, 0.0)
        changed, items = drag(name, [float(x) for x in value], DRAG_SPEED, low, high, "%.3f")
        new = [_typed(x) for x in items]
    if changed:
        playground.set_value(name, new)
