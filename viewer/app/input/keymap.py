"""The viewer's keys: one table of (keys as shown, help text, what it does).

The key handler (:func:`handle_key`) and the help overlay (:func:`help_rows`) are both
read from :data:`KEYMAP`, so a shortcut cannot exist without its help line or the other
way round. An entry's ``action`` takes the :class:`~viewer.app.app.App` and the key; mouse
and drop entries have no keys and only document.

To add a shortcut, add one :class:`Binding`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

# glfw's codes (the window layer is glfw; the numbers are stable across versions).
PRESS, RELEASE, REPEAT = 1, 0, 2
MOUSE_LEFT, MOUSE_RIGHT, MOUSE_MIDDLE = 0, 1, 2
MOD_SHIFT, MOD_CONTROL = 0x1, 0x2
KEY_ESCAPE, KEY_TAB, KEY_F1, KEY_F5, KEY_F12 = 256, 258, 290, 294, 301
KEY_EQUAL, KEY_MINUS, KEY_KP_ADD, KEY_KP_SUBTRACT = 61, 45, 334, 333
KEY_DIGITS = tuple(range(ord("1"), ord("9") + 1))


@dataclass(frozen=True)
class Binding:
    label: str  # the keys as the help overlay shows them
    help: str
    keys: tuple[int, ...] = ()  # glfw key codes; () = documentation only
    action: Callable | None = None  # action(app, key)
    mods: int = 0  # modifiers that must be held (Ctrl+Q)
    # also while a panel text field has the keyboard (a chord a text field has no use for:
    # type a path into "save as", then Ctrl+Shift+S)
    in_text_field: bool = False


def _toggle(attribute: str):
    def action(app, _key):
        setattr(app.options, attribute, not getattr(app.options, attribute))

    return action


def _toggle_vectors(app, _key):
    app.options.vectors = not app.options.vectors
    if not app.options.vectors:
        app.picking.clear()


def _toggle_shading(app, _key):
    app.controls.set("render.shading", "vertex" if app.scene.render.shading == "fragment" else "fragment")


def _toggle_light(app, key):
    index = key - ord("1")
    count = len(app.scene.lights)
    if index < count:
        app.controls.set(f"lights[{index}].enabled", not app.scene.lights[index].enabled)
    else:  # say why the key did nothing
        app.messages.say(f"no light {index + 1}: the scene has {count} light{'' if count == 1 else 's'}")


def _set_help(value: bool):
    def action(app, _key):
        app.options.help = (not app.options.help) if value is None else value

    return action


def _quit(app, _key):
    app.request_quit()


def _escape(app, _key):
    app.options.help = False
    app.editor.cancel_quit()


KEYMAP: tuple[Binding, ...] = (
    Binding("H / F1", "help: this list", (ord("H"), KEY_F1), _set_help(None)),
    Binding("Tab", "show / hide the panel and the status bar", (KEY_TAB,), _toggle("panel")),
    Binding(
        "P / B",
        "Phong / Blinn-Phong specular",
        (ord("P"), ord("B")),
        lambda app, key: app.controls.set("render.specular", "phong" if key == ord("P") else "blinn"),
    ),
    Binding("G", "Gouraud / per-fragment shading", (ord("G"),), _toggle_shading),
    Binding("V", "split view: Phong | Blinn (drag the divider)", (ord("V"),), _toggle("split")),
    Binding("N", "vector overlay: click a surface point for n, l, v, r, h", (ord("N"),), _toggle_vectors),
    Binding("E", "error vs reference heat map", (ord("E"),), _toggle("error_view")),
    Binding("U", "uber shader (all features)", (ord("U"),), _toggle("uber")),
    Binding("M", "light markers", (ord("M"),), _toggle("markers")),
    Binding("1 .. 9", "light 1..9 on / off", KEY_DIGITS, _toggle_light),
    Binding(
        "R / F",
        "reset view / fit to objects",
        (ord("R"), ord("F")),
        lambda app, key: app.orbit.reset() if key == ord("R") else app.fit_view(),
    ),
    Binding(
        "+ / -",
        "zoom",
        (KEY_EQUAL, KEY_KP_ADD, KEY_MINUS, KEY_KP_SUBTRACT),
        lambda app, key: app.orbit.zoom(1.0 if key in (KEY_EQUAL, KEY_KP_ADD) else -1.0),
    ),
    Binding("S / F12", "screenshot: PNG + float .npy", (ord("S"), KEY_F12), lambda app, _key: app.screenshots.take()),
    Binding("F5", "reload shaders now", (KEY_F5,), lambda app, _key: app.reloader.reload(["(F5)"])),
    Binding("C", "continuous redraw (for FPS)", (ord("C"),), _toggle("continuous")),
    Binding("Esc", "close help (or the quit question)", (KEY_ESCAPE,), _escape),
    Binding(
        "Ctrl+Q",
        "quit (asks first if there are unsaved changes)",
        (ord("Q"),),
        _quit,
        mods=MOD_CONTROL,
        in_text_field=True,
    ),
    # with Shift before without: find_binding takes the first entry whose modifiers are held
    Binding(
        "Ctrl+Shift+S",
        "save as (the path in the panel's Scene file section)",
        (ord("S"),),
        lambda app, _key: app.editor.save_as(),
        mods=MOD_CONTROL | MOD_SHIFT,
        in_text_field=True,
    ),
    Binding(
        "Ctrl+S",
        "save the scene, with the current view, to its file",
        (ord("S"),),
        lambda app, _key: app.editor.save(),
        mods=MOD_CONTROL,
        in_text_field=True,
    ),
    Binding("Ctrl+Shift+Z", "redo", (ord("Z"),), lambda app, _key: app.editor.redo(), mods=MOD_CONTROL | MOD_SHIFT),
    Binding(
        "Ctrl+Z",
        "undo the last edit (panel, keys, lights moved)",
        (ord("Z"),),
        lambda app, _key: app.editor.undo(),
        mods=MOD_CONTROL,
    ),
    Binding("Ctrl+Y", "redo", (ord("Y"),), lambda app, _key: app.editor.redo(), mods=MOD_CONTROL),
    Binding("left drag", "orbit the camera about the target (speed: View section)"),
    Binding("right drag", "pan (also middle drag, Shift+left drag)"),
    Binding("wheel", "zoom"),
    Binding("Ctrl+click", "pick a surface point for the vector overlay"),
    Binding("drop a file", "a .toml loads as the scene, a mesh replaces the objects"),
)


def find_binding(key: int, mods: int = 0, keymap=KEYMAP) -> Binding | None:
    """The entry ``key`` with ``mods`` triggers: one whose modifiers are all held; an entry
    that asks for modifiers wins over a plain one (Ctrl+Q is not Q)."""
    plain = None
    for binding in keymap:
        if key not in binding.keys or binding.action is None:
            continue
        if binding.mods and mods & binding.mods == binding.mods:
            return binding
        if not binding.mods and not mods & MOD_CONTROL and plain is None:
            plain = binding
    return plain


def handle_key(app, key: int, mods: int = 0, keymap=KEYMAP, in_text_field: bool = False) -> bool:
    """Run the action bound to ``key``; True if one was. ``in_text_field``: a panel text
    field has the keyboard, and only the bindings marked ``in_text_field`` run."""
    binding = find_binding(key, mods, keymap)
    if binding is None or (in_text_field and not binding.in_text_field):
        return False
    binding.action(app, key)
    return True


def help_rows(keymap=KEYMAP) -> list[tuple[str, str]]:
    """(keys, what they do) for the help overlay, in the table's order; bindings that do the
    same thing share a row ("Ctrl+Shift+Z / Ctrl+Y  redo"), so the list fits a small window."""
    rows: dict[str, list[str]] = {}
    for b in keymap:
        rows.setdefault(b.help, []).append(b.label)
    return [(" / ".join(labels), what) for what, labels in rows.items()]
